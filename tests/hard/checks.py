"""What every hard case asserts about a run, in one place.

- :func:`assert_finished`: the run reached its end, with no NaN or inf anywhere.
- :func:`step_segments`: the accepted step sizes of a run that wrote every
  step (``solve(..., t_eval=None)``), split at the events (each event restarts
  the integration at order 1 with a small step); the zero-length output pairs
  an event writes (the state before and after its action) left out.
- :func:`assert_steps_sound`: the step size never collapses: after the
  start-up (DASSL's first step, often far smaller than needed, then kept or
  doubled while the order rises; at most 40 steps) no step below a stated
  floor [s]; no step anywhere
  below a tenth of the first one; and no step below ``max_drop`` = 1e-4
  times the step before it. A DASSL-type step is cut to at most 0.9, then
  0.25 per error-test failure, with the order dropped to 1 from the third
  failure on, so six failures in one step legitimately give 0.9 * 0.25**5
  = 9e-4 (seen when an algebraic current crosses zero under a tight atol);
  below 1e-4 the solver is in trouble.
"""

from __future__ import annotations

import numpy as np

from bondflow.solver import Results


def assert_finished(res: Results) -> None:
    assert res.status == "success", f"run did not finish: {res.status}: {res.message}"
    assert np.all(np.isfinite(res.y)), "NaN or inf in the solution"
    assert np.all(np.isfinite(res.yp)), "NaN or inf in the derivatives"


def step_segments(res: Results) -> list[np.ndarray]:
    """Accepted step sizes [s] between events: one array per stretch of the run
    from the start or an event restart to the next event (zero-length output
    pairs at an event left out)."""
    t = np.asarray(res.t)
    cuts = sorted({ev.t for ev in res.events})
    segs, lo = [], t[0]
    for c in cuts + [np.inf]:
        inside = t[(t >= lo) & (t <= c)]
        h = np.diff(inside)
        h = h[h > 0]
        if len(h):
            segs.append(h)
        lo = c
    return segs


def step_sizes(res: Results) -> np.ndarray:
    """All accepted step sizes [s], shape (m,), events excluded."""
    segs = step_segments(res)
    return np.concatenate(segs) if segs else np.zeros(0)


def assert_steps_sound(res: Results, floor: float, *, max_drop: float = 1e-4) -> np.ndarray:
    """The step never falls below ``floor`` [s] (after each start-up), nor below a
    tenth of the stretch's first step, nor to ``max_drop`` of the one before."""
    segs = step_segments(res)
    assert segs, "no steps recorded (solve with t_eval=None)"
    for h in segs:
        ratios = h[1:] / h[:-1]
        start = 0
        # start-up: the first step kept or doubled while the order rises (at most 40 steps)
        while start < min(len(ratios), 40) and (0.99 <= ratios[start] <= 1.01 or 1.9 <= ratios[start] <= 2.1):
            start += 1
        rest = h[start + 1:] if start + 1 < len(h) else h[-1:]
        if len(h) > 2:  # a stretch of one or two steps is cut short by the next event
            rest = rest[:-1] if len(rest) > 1 else rest  # the step that lands on an event is cut to it
            assert rest.min() >= floor, (f"smallest step after a start-up {rest.min():.3g} s is below the floor "
                                         f"{floor:.3g} s")
        assert h[:-1].min(initial=np.inf) >= 0.1 * h[0], (
            f"a step {h[:-1].min():.3g} s fell below a tenth of its stretch's first one {h[0]:.3g} s")
        if len(ratios) > 1:
            r = ratios[:-1]  # the last step of a stretch may be cut to land on the event
            k = int(np.argmin(r))
            assert r[k] >= max_drop, (f"step collapsed from {h[k]:.3g} s to {h[k + 1]:.3g} s "
                                      f"(ratio {r[k]:.3g} < {max_drop:g})")
    return np.concatenate(segs)
