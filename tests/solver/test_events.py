"""Events: a bouncing ball with restitution against its analytic impact times,
and the chattering guard on its Zeno limit."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bondflow.dae import EventAction
from bondflow.solver import solve
from bondflow.solver.events import any_crossing, crossings

from .problems import Ball


def test_bounce_times_and_reset():
    ball = Ball(h0=1.0, e=0.8)
    r = solve(ball, 3.0, rtol=1e-8, atol=1e-10)
    assert r.status == "success", r.message
    exact = ball.impact_times(6)
    exact = exact[exact < 3.0]
    got = np.array([ev.t for ev in r.events])
    assert len(got) == len(exact)
    assert np.max(np.abs(got - exact)) < 1e-7
    assert r.stats["events"] == len(exact)
    assert all(ev.names == ["ground contact"] and ev.which == [0] for ev in r.events)
    # each event writes the point before and after the reset at the same t
    i = int(np.flatnonzero(r.t == got[0])[0])
    assert r.t[i + 1] == got[0]
    assert r["ball.v"][i] == pytest.approx(-np.sqrt(2 * 9.81), rel=1e-7)
    assert r["ball.v"][i + 1] == pytest.approx(0.8 * np.sqrt(2 * 9.81), rel=1e-7)
    # the algebraic kinetic energy was re-initialised consistently after the reset
    assert r["ball.k"][i + 1] == pytest.approx(0.5 * r["ball.v"][i + 1] ** 2, rel=1e-12)
    # one consistent initialisation at the start and one per event
    assert len(r.initial) == 1 + len(exact)
    changed = {(c.name, c.what) for c in r.initial[1].changes}
    assert ("ball.k", "y") in changed and ("ball.h", "y'") in changed
    # the height never goes (noticeably) below the ground
    assert r["ball.h"].min() > -1e-8


def test_bounce_with_t_eval_interpolates():
    ball = Ball(h0=1.0, e=0.8)
    te = np.linspace(0.0, 0.4, 9)  # before the first impact: h = 1 - g t^2 / 2
    r = solve(ball, 0.4, rtol=1e-8, atol=1e-10, t_eval=te)
    assert np.array_equal(r.t, te)
    assert np.max(np.abs(r["ball.h"] - (1 - 0.5 * 9.81 * te ** 2))) < 1e-8


def test_event_stop():
    class StopBall(Ball):
        def on_event(self, t, y, yp, fired):
            return EventAction(stop=True, message="landed")

    r = solve(StopBall(), 3.0)
    assert r.status == "stopped"
    assert "landed" in r.message
    assert r.t[-1] == pytest.approx(np.sqrt(2 / 9.81), rel=1e-8)


def test_chattering_guard_stops_zeno_ball():
    """With e = 0.8 the impacts accumulate at t = 9 t1 = 4.066 s: the run
    must stop there with a clear error, after a bounded amount of work, not crawl
    (1,328 steps and 78 events when written; a crawl takes the default max_steps)."""
    ball = Ball(h0=1.0, e=0.8)
    t_zeno = 9 * np.sqrt(2 / 9.81)
    r = solve(ball, 10.0, rtol=1e-6, atol=1e-8)
    assert r.status == "failed"
    assert "chattering" in r.message
    assert r.stats["steps"] < 5_000 and r.stats["events"] < 200
    assert abs(r.t[-1] - t_zeno) < 1e-3
    assert len(r.t) > 10  # results up to the failure are kept


def test_chattering_guard_same_time():
    """An event whose action leaves the function crossing again at once."""

    class Stuck(Ball):
        def on_event(self, t, y, yp, fired):
            y = y.copy()
            y[1] = -1.0  # keep falling: the next crossing comes at once
            y[0] = 1e-300
            return EventAction(y=y)

    r = solve(Stuck(), 2.0, chatter_count=5)
    assert r.status == "failed" and "chattering" in r.message
    assert len(r.events) == 5


def test_dense_output_respects_resets():
    ball = Ball(h0=1.0, e=0.8)
    r = solve(ball, 2.0, rtol=1e-9, atol=1e-11, dense_output=True)
    ti = ball.impact_times(3)
    v1 = 9.81 * ti[0]
    # between the first and second impact: h = v (t - t1) - g (t - t1)^2 / 2 with v = e v1
    ts = np.linspace(ti[0] + 1e-3, ti[1] - 1e-3, 25)
    exact = 0.8 * v1 * (ts - ti[0]) - 0.5 * 9.81 * (ts - ti[0]) ** 2
    assert np.max(np.abs(r.sol(ts)[:, 0] - exact)) < 1e-6
    before = np.linspace(0.0, ti[0], 9)
    assert np.max(np.abs(r.sol(before)[:, 0] - (1 - 0.5 * 9.81 * before ** 2))) < 1e-6


def test_event_directions_are_honoured():
    """The same height function with direction +1 (rising only) never
    fires for a falling ball; with 0 it fires at the first impact."""

    class Rising(Ball):
        def __init__(self):
            super().__init__()
            self.event_directions = np.array([1], dtype=np.int8)

    class Both(Ball):
        def __init__(self):
            super().__init__()
            self.event_directions = np.array([0], dtype=np.int8)

    r = solve(Rising(), 0.6)
    assert r.success and r.events == []
    assert r["ball.h"][-1] < 0  # fell through: no event was asked for
    b = solve(Both(), 0.6)
    assert [round(ev.t, 8) for ev in b.events] == [round(float(np.sqrt(2 / 9.81)), 8)]


@given(st.lists(st.tuples(st.sampled_from([-1.0, -0.0, 0.0, 1e-300, -2.5, 3.0, float("nan"), float("inf")]),
                          st.sampled_from([-1.0, -0.0, 0.0, 1e-300, -2.5, 3.0, float("nan"), float("-inf")]),
                          st.sampled_from([-1, 0, 1])), min_size=0, max_size=6))
def test_the_per_step_screen_on_lists_agrees_with_crossings(cases):
    """any_crossing (lists, the per-step test) is crossings(...).any() (arrays) for every sign,
    zero, NaN and infinity and every direction."""
    glo = [c[0] for c in cases]
    ghi = [c[1] for c in cases]
    dirs = [c[2] for c in cases]
    expected = bool(crossings(np.array(glo, dtype=float), np.array(ghi, dtype=float),
                              np.array(dirs, dtype=int)).any()) if cases else False
    assert any_crossing(glo, ghi, dirs) is expected

