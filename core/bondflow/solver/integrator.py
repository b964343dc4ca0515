"""The run of a DAE from t0 to t_end: :class:`Integrator` and :func:`solve`.

An integrator initialises consistently, steps the BDF stepper (:mod:`bondflow.solver.bdf`),
writes output at the requested times (or at every step), hits stop times exactly, locates events
on the dense output (:mod:`bondflow.solver.events`) and applies their actions
(:mod:`bondflow.solver.actions`), and turns every way a run can end (success, an event's stop, a
failure, Ctrl-C, an exception from the model) into :class:`~bondflow.solver.results.Results` that
keep what was computed. Its shape is scipy's ``OdeSolver`` with its event helpers: ``step()``
advances by one accepted step, ``run()`` to the end.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from bondflow.dae import DAE, fast_paths

from . import bdf as _bdf
from .actions import Ended, EventActions
from .differences import complete, jacobian_stats
from .events import (ChatterGuard, any_crossing, departing_zero, functions_at_restart, locate_root, root_tolerance,
                     simultaneous)
from .initial import InitError, InitRecord, consistent_values, index_diagnosis
from .linear import DENSE_MAX_N
from .options import check_stepper_options, check_tolerances, per_variable, seconds
from .output import OutputBuffer
from .results import EventRecord, Results
from .specialise import SPECIALISE_MAX_N, specialised_stepper
from .threads import single_threaded_blas

#: The chattering guard stops a run after CHATTER_COUNT events ...
CHATTER_COUNT = 10
#: ... within this fraction of the span (bondflow's choice: a run that needs ten events in 1e-7 of its
#: span would need ~1e8 events to finish).
CHATTER_WINDOW = 1e-7


def solve(dae: DAE, t_end: float, **options: Any) -> Results:
    """Integrate the DAE from ``dae.t0`` to ``t_end`` [s]; the options are :class:`Integrator`'s.

    Raises ValueError or TypeError for options it cannot use; never raises for a failing
    integration: the status and message of the returned :class:`Results` say what happened.
    """
    return Integrator(dae, t_end, **options).run()


class Integrator:
    """The run of a DAE from ``dae.t0`` to ``t_end`` [s].

    ``rtol``/``atol``: scalars or arrays (n,) (atol in the variables' units). ``t_eval``: output times
    (ascending, within [t0, t_end]); None writes every step. ``tstops``: times [s] the solver must hit
    exactly and not step across (the corners of a piecewise-linear input; as IDA's stop time and
    DASSL's TSTOP): the run ends a step on each, re-initialises there and starts again at order 1.
    ``max_order`` 1..5, ``max_step`` [s], ``h0`` first step [s] (None: chosen). ``index2``: "exclude"
    the INDEX2 variables from the error test, or "scale" their error by h. ``linear_solver``: "auto"
    (dense LU up to 150 unknowns, sparse above), "dense" or "sparse". ``max_steps``: the run fails
    after this many steps, naming the variables that hold the step. ``progress(t, fraction)`` is
    called after every step; ``on_step(t, y)`` for every output point (t, y (n,)), e.g. to stream to
    disk. ``dense_output``: keep the interpolants for ``Results.sol``. ``chatter_count`` events within
    ``chatter_window`` [s] (default 1e-7 of the span) end the run as "failed". ``initialize``: compute
    consistent values first (and after every event and stop time). ``error_filter``: filter the local
    error estimate by the iteration matrix (Shampine 1980; :meth:`ArrayVectors._filtered`), so that
    stiff components the step damps do not shrink it: True, False, or "auto" (off until more than one
    step in two fails its error test, then on: :data:`bondflow.solver.bdf.AUTO_FILTER_RATE`;
    ``stats["error_filter_from"]`` says when); None (the default): True where the model asks
    (``dae.error_filter``), else "auto" for a model without event functions and False for one with
    (filtered, the stiff components an event function reads would leave the error control).

    ``run()`` integrates to the end; ``step()`` takes one accepted step (with its events and output)
    and returns False once the run has ended; ``results()`` gives what was computed so far. A run's
    small dense linear algebra holds BLAS to one thread (:mod:`bondflow.solver.threads`) within
    ``run()``; a caller of ``step()`` may do the same with ``single_threaded_blas()``. numpy's
    floating-point warnings are off during the run, callbacks included: a non-finite value is the
    solver's to handle. The DAE's modes (``mode_state``), which events switch, are put back as they
    were before the run when it ends, so that solving again gives the same run.
    """

    def __init__(self, dae: DAE, t_end: float, *, rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8,
                 t_eval: Sequence[float] | np.ndarray | None = None, tstops: Sequence[float] | None = None,
                 max_order: int = 5, max_step: float = math.inf, h0: float | None = None, index2: str = "exclude",
                 linear_solver: str = "auto", max_steps: int = 500_000,
                 progress: Callable[[float, float], Any] | None = None,
                 on_step: Callable[[float, np.ndarray], Any] | None = None, dense_output: bool = False,
                 chatter_count: int = CHATTER_COUNT, chatter_window: float | None = None,
                 initialize: bool = True, error_filter: bool | str | None = None) -> None:
        # checked (a clear error for a missing or misshapen attribute); a DAE with only a residual gets
        # difference-quotient Jacobians and the defaults of the optional parts (differences.py)
        dae = self.dae = complete(dae, atol, rtol)
        n = self.n = int(dae.n)
        self.names = list(dae.names)
        self.t0 = seconds(dae.t0, "the DAE's t0")
        self.t_end = seconds(t_end, "t_end")
        if not self.t_end > self.t0:
            raise ValueError(f"t_end ({self.t_end}) must be greater than the DAE's t0 ({self.t0})")
        self.rtol = per_variable(rtol, n, "rtol")
        self.atol = per_variable(atol, n, "atol")
        check_tolerances(self.rtol, self.atol, self.names)
        check_stepper_options(max_order, max_step, index2, error_filter if error_filter is not None else False, h0)
        if linear_solver not in ("auto", "dense", "sparse"):
            raise ValueError(f"linear_solver must be 'auto', 'dense' or 'sparse', got {linear_solver!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        self.t_eval = _times(t_eval, self.t0, self.t_end, "t_eval")
        given = _times(tstops, self.t0, self.t_end, "tstops", ordered=False)
        stops = [*(given.tolist() if given is not None else []), *_model_stop_times(dae, self.t0, self.t_end)]
        self._stops = sorted({t for t in stops if t > self.t0})
        self.options = {"max_order": max_order, "max_step": float(max_step), "h0": h0, "index2": index2,
                        "linear_solver": linear_solver, "error_filter": error_filter}
        self.max_steps, self.progress, self.initialize = int(max_steps), progress, initialize
        self.units = list(getattr(dae, "units", [""] * n))
        self._n_ev = int(getattr(dae, "n_events", 0))
        self._directions = np.asarray(getattr(dae, "event_directions", np.zeros(self._n_ev)), dtype=int).reshape(
            self._n_ev)
        self._dense_kind = linear_solver == "dense" or (linear_solver == "auto" and n <= DENSE_MAX_N)
        self.out = OutputBuffer(n, None if self.t_eval is None else len(self.t_eval) + 1, on_step)
        self.events: list[EventRecord] = []
        self.initial: list[InitRecord] = []
        self.dense: list[tuple[float, float, int, list[float], np.ndarray]] | None = [] if dense_output else None
        span = self.t_end - self.t0
        window = chatter_window if chatter_window is not None else max(CHATTER_WINDOW * span,
                                                                         1000 * root_tolerance(self.t_end, 0.0))
        self._guard = ChatterGuard(chatter_count, window)
        self.status, self.message, self.exception = "running", "", ""
        self.stepper: _bdf.BDF | None = None
        self._init_nre = self._init_nje = self._stops_reached = 0
        self._te = 0  # the next t_eval index
        self._next_te = math.inf  # t_eval[_te] as a float (inf when all are written)
        self._modes_of = getattr(dae, "mode_state", None)
        self._modes0 = self._modes_of() if self._modes_of is not None else None
        self._modes_end: Any = None
        self._clock = time.perf_counter()
        self._finished = False

    # --- the run ---------------------------------------------------------------------
    def run(self) -> Results:
        """Integrate to ``t_end`` (or to the end an event, a failure or an interrupt makes)."""
        with single_threaded_blas(self._dense_kind), np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            try:
                while self.step():
                    pass
            except KeyboardInterrupt:
                self._end("interrupted", f"interrupted (KeyboardInterrupt) at t = {self.t:.10g}")
            except Exception as exc:  # noqa: BLE001 - a failing model keeps its results
                self._end("failed", f"at t = {self.t:.10g}: {type(exc).__name__} raised: {exc}")
                self.exception = traceback.format_exc()
        return self.results()

    @property
    def t(self) -> float:
        """The time [s] of the last accepted step (t0 before the first)."""
        return self.stepper.t if self.stepper is not None else self.t0

    def step(self) -> bool:
        """One accepted step with its output, events and stop times; False once the run has ended
        (``status`` and ``message`` say how). Exceptions of the model and KeyboardInterrupt pass
        through with the state of the last accepted step kept."""
        if self.status != "running":
            return False
        if self.stepper is None:
            return self._start()
        s = self.stepper
        if s.t >= self.t_end:
            self._end("success", f"reached t_end = {self.t_end:.10g}")
            return False
        if s.nst >= self.max_steps:
            held = ", ".join(f"{nm} ({w:.3g})" for nm, w in s.limiting())
            self._end("failed", f"too many steps: {self.max_steps} steps reached at t = {s.t:.10g} (h = {s.h:.3g})"
                      + (f"; the step is held by the local error of {held}" if held else "")
                      + "; raise max_steps or check the model for fast dynamics or chattering")
            return False
        t_old = s.t
        if self._run_on:
            code = s.advance(min(self._next_te, s.t_stop), self.max_steps - s.nst)
        else:
            code = s.step()
        if code != _bdf.OK:
            dominant = s.dominant or s.limiting()
            dom = ", ".join(f"{nm} ({w:.3g})" for nm, w in dominant)
            self._end("failed", f"at t = {s.t:.10g} with step h = {s.h:.3g}: {s.message}"
                      + (f"; dominant variables (weighted): {dom}" if dom else "") + index_diagnosis(self.dae))
            return False
        if self.dense is not None:
            # (base time of the interpolant, end of its validity, order, psi, phi)
            self.dense.append((s.t, s.t, s.kold, list(s.psi), s.phi[: s.kold + 1].copy()))
        handled = False
        if self._n_ev:
            g_hi = self._events_now(s.t)
            if any_crossing(self._g_lo, g_hi, self._dir_l):
                handled = True
                if not self._event(t_old, s.t, g_hi):
                    return False
            else:
                self._g_lo = g_hi
        if not handled:
            if self.t_eval is None:
                self.out.add1(s.t, *s.state())
            elif s.t >= self._next_te:
                self._emit(s.t)
        if s.t >= s.t_stop and s.t_stop < self.t_end and not self._stop_time():
            return False
        if self.progress is not None:
            self.progress(s.t, (s.t - self.t0) / (self.t_end - self.t0))
        return True

    def results(self) -> Results:
        """What was computed so far, as :class:`Results` (the DAE's modes are put back when the run has
        ended)."""
        if self.status != "running" and not self._finished:
            self._finished = True
            if self._modes0 is not None:
                self._modes_end = self._modes_of()
                self.dae.set_mode_state(self._modes0)
        t, y, yp = self.out.arrays()
        return Results(t, y, yp, self.names, self.units, self.status, self.message, self.stats(), self.events,
                       self.initial, self.exception, self.dense, getattr(self.dae, "lookup", None),
                       getattr(self.dae, "derive", None), self._modes_end)

    def stats(self) -> dict[str, Any]:
        """The run's counters (see :class:`Results`)."""
        s = self.stepper
        jac_text, jac_nre = jacobian_stats(self.dae)
        return {"steps": s.nst if s else 0, "failed_steps": (s.netf + s.ncfn) if s else 0,
                "error_test_failures": s.netf if s else 0, "convergence_failures": s.ncfn if s else 0,
                "nre": (s.nre if s else 0) + self._init_nre + jac_nre, "nje": (s.nje if s else 0) + self._init_nje,
                "jacobian": jac_text, "nre_jacobian": jac_nre,
                "nlu": s.nlu if s else 0, "newton_iters": s.nni if s else 0,
                "events": self._actions.count if s else 0, "stops": self._stops_reached,
                "init_nre": self._init_nre, "init_nje": self._init_nje,
                "time_s": time.perf_counter() - self._clock,
                "linear_solver": s.lin.kind if s else "", "lu": s.lin.method if s else "",
                "stepper": s.kind if s else "",
                "max_order": s.max_order if s else self.options["max_order"],
                "error_filter": s.error_filter if s else self.options["error_filter"] is True,
                "error_filter_passes": s.filter_passes if s and s.error_filter else 0,
                "error_filter_from": s.filter_from if s else None}

    # --- the start ---------------------------------------------------------------------
    def _start(self) -> bool:
        """Consistent initial values, the stepper, the first output and the events at the start."""
        dae, t0 = self.dae, self.t0
        y, yp = np.array(dae.y0, dtype=float), np.array(dae.yp0, dtype=float)
        try:
            y, yp = self._initialise(t0, y, yp)
        except InitError as exc:
            self.out.add(t0, y, yp)
            self._end("failed", f"consistent initialisation failed at t = {t0:.6g}: {exc}" + index_diagnosis(dae))
            return False
        opts = dict(self.options)
        cap = getattr(dae, "max_order", None)  # a model whose components need a stable low order
        if cap is not None and cap < opts["max_order"]:
            opts["max_order"] = int(cap)
        if opts["error_filter"] is None:
            asked = getattr(dae, "error_filter", False)  # (the model's: False / 0, True / 1, or a number of passes)
            opts["error_filter"] = (asked if asked is True or int(asked) > 1 else True) if asked else (
                "auto" if not self._n_ev else False)
        cls = specialised_stepper(self.n) if self._dense_kind and self.n <= SPECIALISE_MAX_N else _bdf.BDF
        self.stepper = cls(dae, t0, y, yp, self._stops[0] if self._stops else self.t_end, rtol=self.rtol,
                               atol=self.atol, **opts)
        # nothing to do between steps (no events, no output or callback at every step): the stepper
        # runs on to the next output time in one call
        self._run_on = not self._n_ev and self.dense is None and self.t_eval is not None and self.progress is None
        te = self.t_eval
        if te is None or (len(te) and te[0] == t0):
            self.out.add(t0, y, yp)
        if te is not None:
            self._te = int(np.searchsorted(te, t0, side="right"))
            self._next_te = float(te[self._te]) if self._te < len(te) else math.inf
        self._actions = EventActions(dae, self._directions, list(getattr(dae, "event_names", [
            f"event {i}" for i in range(self._n_ev)])), getattr(dae, "event_owners", None),
            float(self.rtol.min()), self._initialise, self._guard, self.events)
        if self._n_ev:
            return self._start_events(y, yp)
        return True

    def _start_events(self, y: np.ndarray, yp: np.ndarray) -> bool:
        """A directed event function exactly at zero at the start that moves to its firing side fires
        now (an ideal diode starting off at v = 0 with v rising); then the functions' starting values."""
        dae, t0, s = self.dae, self.t0, self.stepper
        self._dir_l = self._directions.tolist()
        self._events_floats = fast_paths(dae).events_floats if s.holds_floats else None
        g_start = np.asarray(dae.events(t0, y, yp), dtype=float)
        dt0 = math.copysign(max(0.01 * abs(s.h), 1e3 * root_tolerance(t0, s.h)), s.h)
        g_ahead = np.asarray(dae.events(t0 + dt0, y + dt0 * yp, yp), dtype=float)
        start = departing_zero(g_start, g_start, g_ahead, self._directions, 0.0)
        if start.any():
            n_logged = len(self.events)
            after = self._actions.fire(t0, y, yp, start, start.copy(), g_start, np.zeros(self._n_ev), s.h, s.h)
            if isinstance(after, Ended):
                self._end_at_event(after)
                return False
            if len(self.events) > n_logged:
                y, yp = after.y, after.yp
                if self.t_eval is None:
                    self.out.add(t0, y, yp)
                s.restart(t0, y, yp, None)
        self._g_lo = functions_at_restart(dae, t0, y, yp, s.h).tolist()
        return True

    def _initialise(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Consistent (y, y') at t (when the run initialises), recorded."""
        if not self.initialize:
            return y, yp
        y2, yp2, rec = consistent_values(self.dae, t, y, yp, self.rtol, self.atol)
        self._init_nre += rec.nre
        self._init_nje += rec.nje
        self.initial.append(rec)
        return y2, yp2

    # --- between steps -------------------------------------------------------------------
    def _events_now(self, t: float) -> list[float]:
        """The event functions at the last accepted step, as a list."""
        s = self.stepper
        if self._events_floats is not None:
            return list(self._events_floats(t, *s.state()))
        return np.asarray(self.dae.events(t, s.y, s.yp), dtype=float).tolist()

    def _emit(self, t_hi: float) -> None:
        """Write the t_eval points up to t_hi from the last step's interpolant."""
        te, j = self.t_eval, self._te
        while j < len(te) and te[j] <= t_hi:
            j += 1
        if j > self._te:
            ts = te[self._te:j]
            yy, yyp = self.stepper.interpolate(ts)
            self.out.add(ts, yy, yyp)
            self._te = j
            self._next_te = float(te[j]) if j < len(te) else math.inf

    def _event(self, t_old: float, t_new: float, g_hi_l: list[float]) -> bool:
        """A sign change in the last step: locate the first root on the dense output, fire, restart
        there; False when the run ends at the event."""
        s, dae, directions = self.stepper, self.dae, self._directions
        g_lo, g_hi = np.array(self._g_lo, dtype=float), np.array(g_hi_l, dtype=float)

        def g_of(tt: float) -> np.ndarray:
            yy, yyp = s.interpolate(tt)
            return np.asarray(dae.events(tt, yy[0], yyp[0]), dtype=float)

        rtol_min = float(self.rtol.min())
        t_r, g_r, fired, _ = locate_root(g_of, t_old, g_lo, t_new, g_hi, directions, root_tolerance(t_new, s.h_used))
        if self.dense is not None:
            self.dense[-1] = (self.dense[-1][0], t_r) + self.dense[-1][2:]
        if self.t_eval is not None:
            self._emit(t_r)
        yy, yyp = s.interpolate(t_r)
        y_ev, yp_ev = yy[0], yyp[0]
        if self.t_eval is None:
            self.out.add(t_r, y_ev, yp_ev)
        # the functions that reach zero together with it fire with it (a bridge's diode pair)
        fired = fired | simultaneous(g_lo, g_hi, g_r, directions, rtol_min)
        after = self._actions.fire(t_r, y_ev, yp_ev, fired, np.zeros(self._n_ev, dtype=bool), g_r,
                                   np.maximum(np.abs(g_lo), np.abs(g_hi)), s.h_used, s.h)
        if isinstance(after, Ended):
            self._end_at_event(after)
            return False
        if self.t_eval is None:
            self.out.add(t_r, after.y, after.yp)
        self._restart(t_r, after.y, after.yp)
        g_new = functions_at_restart(dae, t_r, after.y, after.yp, s.h)
        # a function that fired and sits within roundoff of zero on its starting side after the restart
        # must not fire again at that zero: it is taken as crossed, where it fired with the root before
        # its own zero (still on its starting side at the root, and left there by its action), or where
        # its action changed nothing and the re-initialisation moved it back by roundoff. An action that
        # itself puts the state back before the zero is left to cross again (and the chattering guard)
        ahead = after.done & ((np.sign(g_r) == np.sign(g_lo)) | after.inert) & (np.sign(g_new) == np.sign(g_lo)) & (
            np.abs(g_new) <= rtol_min * np.maximum(np.abs(g_lo), np.abs(g_hi)))
        g_new[ahead] = -g_new[ahead]
        self._g_lo = g_new.tolist()
        return True

    def _stop_time(self) -> bool:
        """The run reached a stop time: re-initialise there and start again at order 1 towards the next
        one (or t_end); False when the re-initialisation fails."""
        s = self.stepper
        t = s.t
        self._stops_reached += 1
        while self._stops and self._stops[0] <= t:
            self._stops.pop(0)
        s.t_stop = self._stops[0] if self._stops else self.t_end
        try:
            y, yp = self._initialise(t, s.y, s.yp)
        except InitError as exc:
            self._end("failed", f"re-initialisation at the stop time t = {t:.10g} failed: {exc}")
            return False
        self._restart(t, y, yp)
        if self._n_ev:
            self._g_lo = functions_at_restart(self.dae, t, y, yp, s.h).tolist()
        return True

    def _restart(self, t: float, y: np.ndarray, yp: np.ndarray) -> None:
        """Start again at order 1 with a small step: no larger than the last step and DASSL's
        starting-step rule at the new state."""
        s = self.stepper
        h_last = abs(s.h_used)
        s.restart(t, y, yp, None)
        if h_last > 0:
            s.h = math.copysign(min(abs(s.h), h_last), s.h)

    # --- the end -------------------------------------------------------------------------
    def _end(self, status: str, message: str) -> None:
        self.status, self.message = status, message

    def _end_at_event(self, ended: Ended) -> None:
        s = self.stepper
        s.t = ended.t  # the solution ends at the event
        if ended.y is not None:
            s.y, s.yp = ended.y, ended.yp
        self._end(ended.status, ended.message)


def _model_stop_times(dae: DAE, t0: float, t_end: float) -> list[float]:
    """The DAE's own stop times in (t0, t_end] (the optional ``stop_times(t0, t_end)``: the corners of
    its piecewise inputs)."""
    hint = getattr(dae, "stop_times", None)
    if hint is None:
        return []
    return [float(t) for t in hint(t0, t_end) if t0 < float(t) <= t_end]


def _times(values: Sequence[float] | np.ndarray | None, t0: float, t_end: float, what: str,
           ordered: bool = True) -> np.ndarray | None:
    """Finite times within [t0, t_end] (ascending where ``ordered``) as an array, or None."""
    if values is None:
        return None
    if isinstance(values, str):
        raise TypeError(f"{what} must be numbers of seconds, got the string {values!r}")
    a = np.asarray(values, dtype=float).ravel()
    if not np.isfinite(a).all():
        raise ValueError(f"{what} must be finite, got {a[~np.isfinite(a)][0]}")
    if ordered and (a[1:] < a[:-1]).any():
        raise ValueError(f"{what} must be ascending")
    if len(a) and (a.min() < t0 or a.max() > t_end):
        raise ValueError(f"{what} must lie within [t0, t_end] = [{t0}, {t_end}], got {a.min()} .. {a.max()}")
    return a
