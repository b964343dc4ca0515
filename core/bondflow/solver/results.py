"""The driver ``solve`` and its :class:`Results`.

``solve`` initialises consistently, steps the BDF, writes output at the
requested times (or every step), finds and handles events, and turns every
way a run can end (success, an event's stop, a failure, Ctrl-C) into a
:class:`Results` that keeps what was computed.
"""

from __future__ import annotations

import math
import time as _time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from bondflow.dae import DAE, EventAction

from . import bdf as _bdf
from .differences import complete, jacobian_stats
from .events import ChatterGuard, any_crossing, crossings, departing_zero, locate_root, root_tolerance, simultaneous
from .initial import InitError, InitRecord, consistent_init
from .linear import DENSE_MAX_N
from .unrolled import UNROLLED_MAX_N, _Unrolled, unrolled_bdf

#: Events fired at one instant in a cascade (one action making other event functions cross), at most.
MAX_CASCADE = 20
#: A cascade crossing must leave zero by more than this (relative): a function that merely sits at zero
#: at the event (both pairs of a bridge rectifier at the source's zero crossing) does not fire.
CASCADE_NOISE = 1e-10
#: The chattering guard stops a run after CHATTER_COUNT events ...
CHATTER_COUNT = 10
#: ... within this fraction of the span (bondflow's choice: a run that needs
#: ten events in 1e-7 of its span would need ~1e8 events to finish).
CHATTER_WINDOW = 1e-7


@dataclass
class EventRecord:
    """One handled event: time [s], ``which`` (indices of the functions that
    fired), ``names`` (their names if the DAE gives ``event_names``),
    ``message`` (the EventAction's), ``stop``."""

    t: float
    which: list[int]
    names: list[str]
    message: str = ""
    stop: bool = False


@dataclass
class Results:
    """Output of :func:`solve`.

    ``t`` (m,) [s]; ``y``, ``yp`` (m, n) in the variables' SI units (per
    second for yp); ``names``/``units`` (n,); ``status``: "success",
    "failed", "interrupted" or "stopped" (an event asked to stop);
    ``message``; ``stats``: steps, failed_steps, error_test_failures,
    convergence_failures, nre (difference quotients included), nje, nlu,
    newton_iters, events, init_nre, init_nje, jacobian ("analytic", or how
    difference quotients made them: :mod:`bondflow.solver.differences`),
    nre_jacobian (the residual evaluations those took), time_s, linear_solver ("dense" or "sparse"), lu ("dense",
    "banded" or "superlu": what factored the last matrix), stepper ("unrolled":
    the generated float code of small systems, :mod:`bondflow.solver.unrolled`,
    or "numpy"); ``events``: list
    of :class:`EventRecord`; ``initial``:
    list of :class:`InitRecord` (the start, then one per event restart);
    ``exception``: the exception text if one ended the run; ``modes``: the
    DAE's ``mode_state()`` where the run ended.
    ``result["a.b"]`` is the column (m,) of the variable named "a.b".
    """

    t: np.ndarray
    y: np.ndarray
    yp: np.ndarray
    names: list[str]
    units: list[str]
    status: str
    message: str
    stats: dict[str, Any]
    events: list[EventRecord] = field(default_factory=list)
    initial: list[InitRecord] = field(default_factory=list)
    exception: str = ""
    _dense: list[tuple[float, float, int, np.ndarray, np.ndarray]] | None = field(default=None, repr=False)
    #: name -> (index, sign) for every alias of a variable (a compiled model's ``lookup``), or None
    lookup: Callable[[str], tuple[int, int]] | None = field(default=None, repr=False)
    #: name, y (m, n) -> column (m,) of a variable that is not a column of y (one the compiler
    #: eliminated by substitution: ReducedDAE.derive), or None
    derive: Callable[[str, np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    #: the DAE's ``mode_state()`` where the run ended (the DAE itself is put back as it was before
    #: the run), or None for a DAE without modes
    modes: Any = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status == "success"

    def _find(self, name: str) -> tuple[int, int] | None:
        pos = self.__dict__.get("_pos")
        if pos is None:
            pos = self.__dict__["_pos"] = {nm: i for i, nm in enumerate(self.names)}
        if name in pos:
            return pos[name], 1
        if self.lookup is not None:
            try:
                return self.lookup(name)
            except KeyError:
                pass
        return None

    def _signed_index(self, name: str) -> tuple[int, int]:
        found = self._find(name)
        if found is None:
            close = [n for n in self.names if name.split(".")[-1] in n][:5]
            hint = f"; similar: {', '.join(close)}" if close else ""
            raise KeyError(f"no variable named {name!r} in the results ({len(self.names)} variables{hint})")
        return found

    def index(self, name: str) -> int:
        return self._signed_index(name)[0]

    def __getitem__(self, name: str) -> np.ndarray:
        """The column (m,) of variable ``name`` (any alias of it: ``tf.p2.f`` is ``-J2.port.f``)."""
        found = self._find(name)
        if found is None:
            if self.derive is None:
                self._signed_index(name)  # raises, with similar names
            return self.derive(name, self.y)
        i, sign = found
        return self.y[:, i] if sign == 1 else sign * self.y[:, i]

    def unit(self, name: str) -> str:
        """SI unit string of the variable ``name`` ("" for dimensionless)."""
        return self.units[self.index(name)]

    def derivative(self, name: str) -> np.ndarray:
        """Column (m,) of y' of ``name`` [unit/s]."""
        return self.yp[:, self.index(name)]

    def sol(self, t: float | np.ndarray) -> np.ndarray:
        """Dense output: y at t (scalar -> (n,), array (m,) -> (m, n)).

        Available when ``solve(..., dense_output=True)``; between steps it
        is the BDF interpolating polynomial of the step covering t.
        """
        if self._dense is None:
            raise RuntimeError("dense output was not kept: call solve(..., dense_output=True)")
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((len(ts), len(self.names)))
        ends = np.array([d[1] for d in self._dense])
        for j, tt in enumerate(ts):
            i = int(np.searchsorted(ends, tt))
            i = min(max(i, 0), len(self._dense) - 1)
            t_end, _, kold, psi, phi = self._dense[i]  # (base time, valid until, ...)
            out[j] = _interp(t_end, kold, psi, phi, tt)
        return out[0] if np.ndim(t) == 0 else out

    def __repr__(self) -> str:
        return (f"Results(status={self.status!r}, points={len(self.t)}, n={len(self.names)}, "
                f"steps={self.stats.get('steps')}, message={self.message!r})")


def _interp(t: float, kold: int, psi: np.ndarray, phi: np.ndarray, tt: float) -> np.ndarray:
    dt = tt - t
    out = phi[0].copy()
    c, gam = 1.0, dt / psi[0] if kold > 0 else 0.0
    for j in range(1, kold + 1):
        c *= gam
        gam = (dt + psi[j - 1]) / psi[j]
        out += c * phi[j]
    return out


class _Out:
    """Output buffer (grows by chunks, no per-point reallocation)."""

    def __init__(self, n: int, on_step: Callable[[float, np.ndarray], Any] | None) -> None:
        self.n = n
        self.cap = 1024
        self.t = np.empty(self.cap)
        self.y = np.empty((self.cap, n))
        self.yp = np.empty((self.cap, n))
        self.m = 0
        self.on_step = on_step

    def add(self, t: np.ndarray, y: np.ndarray, yp: np.ndarray) -> None:
        t = np.atleast_1d(t)
        y = np.atleast_2d(y)
        yp = np.atleast_2d(yp)
        k = len(t)
        if self.m + k > self.cap:
            self.cap = max(2 * self.cap, self.m + k)
            for name in ("t", "y", "yp"):
                old = getattr(self, name)
                new = np.empty((self.cap,) + old.shape[1:])
                new[: self.m] = old[: self.m]
                setattr(self, name, new)
        self.t[self.m:self.m + k] = t
        self.y[self.m:self.m + k] = y
        self.yp[self.m:self.m + k] = yp
        self.m += k
        if self.on_step is not None:
            for i in range(k):
                self.on_step(float(t[i]), y[i].copy())

    def add1(self, t: float, y: Sequence[float], yp: Sequence[float]) -> None:
        """One point (the per-step path); y, yp arrays (n,) or lists of n floats."""
        if self.m == self.cap:
            self.add(np.array([t]), np.asarray(y, dtype=float), np.asarray(yp, dtype=float))
            return
        m = self.m
        self.t[m] = t
        self.y[m] = y
        self.yp[m] = yp
        self.m = m + 1
        if self.on_step is not None:
            self.on_step(float(t), np.array(y, dtype=float))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.t[: self.m].copy(), self.y[: self.m].copy(), self.yp[: self.m].copy()


def _stepper(n: int, linear_solver: str) -> type:
    """The stepper class for n unknowns: the generated float code up to UNROLLED_MAX_N unknowns
    with a dense LU, else the numpy one; the same rules."""
    dense = linear_solver == "dense" or (linear_solver == "auto" and n <= DENSE_MAX_N)
    return unrolled_bdf(n) if dense and n <= UNROLLED_MAX_N else _bdf.BDF


#: Floating-point warnings are not raised while a run steps: a trial Newton iterate may overflow (an
#: exponential diode law far from its solution), and the solver handles a non-finite residual itself
#: (the step is retried smaller; a run it ends names the non-finite equations in its message).
@np.errstate(over="ignore", divide="ignore", invalid="ignore")
def solve(dae: DAE, t_end: float, *, rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8,
          t_eval: Sequence[float] | np.ndarray | None = None, max_order: int = 5, max_step: float = math.inf,
          h0: float | None = None, index2: str = "exclude", linear_solver: str = "auto",
          max_steps: int = 500_000, progress: Callable[[float, float], Any] | None = None,
          on_step: Callable[[float, np.ndarray], Any] | None = None, dense_output: bool = False,
          chatter_count: int = CHATTER_COUNT, chatter_window: float | None = None,
          initialize: bool = True, error_filter: bool | str | None = None) -> Results:
    """Integrate the DAE from ``dae.t0`` to ``t_end`` [s].

    ``rtol``/``atol``: scalars or arrays (n,) (atol in the variables' units).
    ``t_eval``: output times (ascending, within [t0, t_end]); None writes
    every step. ``max_order`` 1..5, ``max_step`` [s], ``h0`` first step [s]
    (None: chosen). ``index2``: "exclude" the INDEX2 variables from the
    error test, or "scale" their error by h. ``linear_solver``: "auto"
    (dense LU up to 150 unknowns, sparse above), "dense" or "sparse".
    ``max_steps``: the run fails after this many steps. ``progress(t,
    fraction)`` is called after every step; ``on_step(t, y)`` for every
    output point (t, y (n,)), e.g. to stream to disk. ``dense_output``:
    keep the interpolants for ``Results.sol``. ``chatter_count`` events
    within ``chatter_window`` [s] (default 1e-7 of the span) stop the run as
    "failed". ``initialize``: compute consistent values first (and after
    every event). ``error_filter``: filter the local error estimate by the
    iteration matrix (Shampine 1980; see :meth:`bondflow.solver.bdf.BDF._filtered`),
    so that stiff components the step damps do not shrink it: True, False,
    or "auto" (off until more than one step in two fails its error test,
    then on for the rest of the run: :data:`bondflow.solver.bdf.AUTO_FILTER_RATE`;
    ``stats["error_filter_from"]`` says when); None (the default): True where
    the model asks (``dae.error_filter``, set by components such as flexible
    beam elements whose undamped high-frequency modes need not be resolved),
    else "auto" for a model without event functions and False for one with.

    Never raises for a failing integration: the status and message of the
    returned :class:`Results` say what happened. Raises TypeError / ValueError
    for a DAE that lacks or misshapes what the solver needs
    (:func:`bondflow.solver.differences.check_dae`); a DAE without
    ``jacobians`` gets difference quotients (:mod:`bondflow.solver.differences`;
    an exception its residual raises at y0 while their pattern is detected
    is raised here). The DAE's modes
    (``mode_state``), which events switch during the run, are as they were
    before it when it returns, so that solving again gives the same run. numpy's floating-point
    warnings (overflow, division by zero, invalid) are off during the run,
    callbacks included: a non-finite value is the solver's to handle.
    """
    clock = _time.perf_counter()
    # checked (a clear error for a missing or misshapen attribute); a DAE with only a residual gets
    # difference-quotient Jacobians and the defaults of the optional parts (differences.py)
    dae = complete(dae, atol, rtol)
    n = int(dae.n)
    t0 = float(dae.t0)
    t_end = float(t_end)
    if not t_end > t0:
        raise ValueError(f"t_end ({t_end}) must be greater than the DAE's t0 ({t0})")
    rtol_a = _bdf.per_variable(rtol, n)
    atol_a = _bdf.per_variable(atol, n)
    names = list(dae.names)
    units = list(getattr(dae, "units", [""] * n))
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float).ravel()
        if (t_eval[1:] < t_eval[:-1]).any():
            raise ValueError("t_eval must be ascending")
        if len(t_eval) and (t_eval[0] < t0 or t_eval[-1] > t_end):
            raise ValueError(f"t_eval must lie within [t0, t_end] = [{t0}, {t_end}]")
    n_ev = int(getattr(dae, "n_events", 0))
    directions = np.asarray(getattr(dae, "event_directions", np.zeros(n_ev)), dtype=int).reshape(n_ev)
    ev_names = list(getattr(dae, "event_names", [f"event {i}" for i in range(n_ev)]))
    out = _Out(n, on_step)
    event_log: list[EventRecord] = []
    init_log: list[InitRecord] = []
    dense: list | None = [] if dense_output else None
    status, message, exc_text = "success", "", ""
    solver: _bdf.BDF | None = None
    ev_pos = 0  # next t_eval index
    next_te = math.inf  # t_eval[ev_pos] as a float (inf when all are written): the per-step test
    init_nre = init_nje = 0
    n_events = 0

    def stats() -> dict[str, Any]:
        s = solver
        jac_text, jac_nre = jacobian_stats(dae)
        d = {"steps": s.nst if s else 0, "failed_steps": (s.netf + s.ncfn) if s else 0,
             "error_test_failures": s.netf if s else 0, "convergence_failures": s.ncfn if s else 0,
             "nre": (s.nre if s else 0) + init_nre + jac_nre, "nje": (s.nje if s else 0) + init_nje,
             "jacobian": jac_text, "nre_jacobian": jac_nre,
             "nlu": s.nlu if s else 0, "newton_iters": s.nni if s else 0, "events": n_events,
             "init_nre": init_nre, "init_nje": init_nje, "time_s": _time.perf_counter() - clock,
             "linear_solver": s.lin.kind if s else "", "lu": s.lin.method if s else "",
             "stepper": ("unrolled" if isinstance(s, _Unrolled) else "numpy") if s else "", "max_order": max_order,
             "error_filter": s.error_filter if s else error_filter is True,
             "error_filter_from": s.filter_from if s else None}
        return d

    def emit_teval(t_hi: float) -> None:
        """Write the t_eval points up to t_hi from the last step's interpolant."""
        nonlocal ev_pos, next_te
        if t_eval is None:
            return
        j = ev_pos
        while j < len(t_eval) and (t_eval[j] <= t_hi):
            j += 1
        if j > ev_pos:
            ts = t_eval[ev_pos:j]
            yy, yyp = solver.interpolate(ts)
            out.add(ts, yy, yyp)
            ev_pos = j
            next_te = float(t_eval[j]) if j < len(t_eval) else math.inf

    def do_init(t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nonlocal init_nre, init_nje
        if not initialize:
            return y, yp
        y2, yp2, rec = consistent_init(dae, t, y, yp, rtol=rtol_a, atol=atol_a)
        init_nre += rec.nre
        init_nje += rec.nje
        init_log.append(rec)
        return y2, yp2

    span = t_end - t0
    guard = ChatterGuard(chatter_count, chatter_window if chatter_window is not None else
                         max(CHATTER_WINDOW * span, 1000 * root_tolerance(t_end, 0.0)))
    y = np.array(dae.y0, dtype=float)
    yp = np.array(dae.yp0, dtype=float)
    modes_of = getattr(dae, "mode_state", None)
    modes0 = modes_of() if modes_of is not None else None
    try:
        try:
            y, yp = do_init(t0, y, yp)
        except InitError as exc:
            status, message = "failed", f"consistent initialisation failed at t = {t0:.6g}: {exc}"
            out.add(np.array([t0]), y, yp)
            raise _Stop from None
        model_cap = getattr(dae, "max_order", None)  # a model whose components need a stable low order
        if model_cap is not None and model_cap < max_order:
            max_order = int(model_cap)
        if error_filter is None:
            # (not "auto" with event functions: filtered, the stiff components an event function reads go
            # out of the error control, and an ideal-diode bridge's switching times moved by 4e-6 s)
            error_filter = True if getattr(dae, "error_filter", False) else ("auto" if not n_ev else False)
        solver = _stepper(n, linear_solver)(dae, t0, y, yp, t_end, rtol=rtol_a, atol=atol_a, max_order=max_order,
                                            max_step=max_step, h0=h0, index2=index2, linear_solver=linear_solver,
                                            error_filter=error_filter)
        if t_eval is None or (len(t_eval) and t_eval[0] == t0):
            out.add(np.array([t0]), y, yp)
            if t_eval is not None:
                ev_pos = int(np.searchsorted(t_eval, t0, side="right"))
        if t_eval is not None and ev_pos < len(t_eval):
            next_te = float(t_eval[ev_pos])
        owners = getattr(dae, "event_owners", None)  # optional: the component of each event function
        rtol_min = float(rtol_a.min())

        def fire(t_r: float, y_ev: np.ndarray, yp_ev: np.ndarray, fired: np.ndarray, quiet: np.ndarray,
                 g_before: np.ndarray, scale: np.ndarray,
                 h_ref: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
            """Handle the events ``fired`` at t_r and the cascade they set off; return (y, y', which
            functions acted, which of those acted without changing a mode or a value (both bool,
            n_events)) after it, or None when the run ends there (status and message set).
            ``quiet``: fired functions that merely sit at zero; an action of theirs that changes
            nothing is not an event. ``scale`` (n_events,): each function's size over the step, for
            what counts as sitting at zero."""
            nonlocal status, message, n_events
            done = np.zeros(n_ev, dtype=bool)
            inert = np.zeros(n_ev, dtype=bool)
            tried = fired.copy()
            y_new, yp_new = y_ev, yp_ev
            for _cascade in range(MAX_CASCADE):
                before = modes_of() if modes_of is not None else None
                action, which = _act(dae, t_r, y_ev, yp_ev, fired, quiet)
                if not which:
                    break  # only functions at zero whose actions change nothing: already consistent
                done[which] = True
                if before is not None and _same_state(before, modes_of()) and np.array_equal(action.y, y_ev) \
                        and np.array_equal(action.yp, yp_ev) and not action.stop:
                    inert[which] = True  # (a monitor: its action changes no mode and no value)
                n_events += 1
                event_log.append(EventRecord(t_r, which, [ev_names[i] for i in which], action.message,
                                             action.stop))
                if action.stop:
                    status = "stopped"
                    message = f"stopped by event at t = {t_r:.10g}" + (f": {action.message}" if action.message else "")
                    solver.t = t_r  # the solution ends at the event
                    solver.y, solver.yp = y_ev.copy(), yp_ev.copy()
                    return None
                chat = guard.add(t_r)
                if chat:
                    status, message = "failed", chat
                    solver.t = t_r
                    return None
                try:
                    y_new, yp_new = do_init(t_r, np.array(action.y, dtype=float), np.array(action.yp, dtype=float))
                except InitError as exc:
                    status = "failed"
                    message = f"re-initialisation after the event at t = {t_r:.10g} failed: {exc}"
                    solver.t = t_r
                    return None
                # An action may make other event functions jump across zero at the same instant (a step
                # source closing a switch): fire those too, until none is left. A component's own functions
                # may jump as its mode changes (one armed, the other disarmed): only other components'
                # functions join. A crossing must hold a little ahead too (along y'), so that roundoff
                # around a function that sits at zero at this instant does not count; a directed function
                # that sits at zero and moves to its firing side fires as well (departing_zero).
                g_after = np.asarray(dae.events(t_r, y_new, yp_new), dtype=float)
                mine = np.isin(owners, owners[done]) if owners is not None else done
                dt_look = math.copysign(max(0.01 * abs(h_ref), 1e3 * root_tolerance(t_r, solver.h)), solver.h)
                g_ahead = np.asarray(dae.events(t_r + dt_look, y_new + dt_look * yp_new, yp_new), dtype=float)
                clear = np.abs(g_after) > CASCADE_NOISE * np.maximum(1.0, np.abs(g_before))
                crossed = (crossings(g_before, g_after, directions) & crossings(g_before, g_ahead, directions)
                           & clear & ~mine)
                quiet = departing_zero(g_before, g_after, g_ahead, directions, rtol_min * scale) & ~crossed & ~mine
                quiet &= ~tried
                fired = crossed | quiet
                if not fired.any():
                    break
                tried |= fired
                g_before, y_ev, yp_ev = g_after, y_new, yp_new
            return y_new, yp_new, done, inert

        if n_ev:
            # a directed event function exactly at zero at the start that moves to its firing side
            # fires now (an ideal diode starting off at v = 0 with v rising)
            g_start = np.asarray(dae.events(t0, y, yp), dtype=float)
            dt0 = math.copysign(max(0.01 * abs(solver.h), 1e3 * root_tolerance(t0, solver.h)), solver.h)
            g_ahead0 = np.asarray(dae.events(t0 + dt0, y + dt0 * yp, yp), dtype=float)
            start = departing_zero(g_start, g_start, g_ahead0, directions, 0.0)
            if start.any():
                n_logged = len(event_log)
                after0 = fire(t0, y, yp, start, start.copy(), g_start, np.zeros(n_ev), solver.h)
                if after0 is None:
                    raise _Stop
                if len(event_log) > n_logged:
                    y, yp, _, _ = after0
                    if t_eval is None:
                        out.add(np.array([t0]), y, yp)
                    solver.restart(t0, y, yp, None)
        # (after every step the event functions are read and screened for a sign change on lists of floats;
        # arrays are made only where one changes sign)
        g_lo_l = _g_after_restart(dae, t0, y, yp, solver.h).tolist() if n_ev else None
        dir_l = directions.tolist()
        on_lists = isinstance(solver, _Unrolled)  # (its state is lists of floats)
        events_floats = getattr(dae, "events_floats", None) if on_lists else None  # (DAE protocol item 12)

        def events_now(tt: float) -> list[float]:
            """The event functions at the last accepted step, as a list."""
            if events_floats is not None:
                return events_floats(tt, *solver.state_lists())
            return np.asarray(dae.events(tt, solver.y, solver.yp), dtype=float).tolist()
        # nothing to do between steps (no event functions, no output or callback at every step): the
        # stepper runs on to the next output time in one call
        run_on = not n_ev and dense is None and t_eval is not None and progress is None
        while solver.t < t_end:
            if solver.nst >= max_steps:
                status = "failed"
                message = (f"too many steps: {max_steps} steps reached at t = {solver.t:.10g} (h = {solver.h:.3g}); "
                           "raise max_steps or check the model for fast dynamics or chattering")
                break
            t_old = solver.t
            code = solver.advance(next_te, max_steps - solver.nst) if run_on else solver.step()
            if code != _bdf.OK:
                status = "failed"
                dom = ", ".join(f"{nm} ({w:.3g})" for nm, w in solver.dominant)
                message = (f"at t = {solver.t:.10g} with step h = {solver.h:.3g}: {solver.message}"
                           + (f"; dominant variables (weighted): {dom}" if dom else ""))
                break
            t_new = solver.t
            if dense is not None:
                # (base time of the interpolant, end of its validity, order, psi, phi)
                dense.append((t_new, t_new, solver.kold, solver.psi.copy(),
                              solver.phi[: solver.kold + 1].copy()))
            handled = False
            if n_ev:
                g_hi_l = events_now(t_new)
                if any_crossing(g_lo_l, g_hi_l, dir_l):
                    handled = True
                    g_lo, g_hi = np.array(g_lo_l, dtype=float), np.array(g_hi_l, dtype=float)

                    def g_of(tt: float) -> np.ndarray:
                        yy, yyp = solver.interpolate(tt)
                        return np.asarray(dae.events(tt, yy[0], yyp[0]), dtype=float)

                    ttol = root_tolerance(t_new, solver.h_used)
                    t_r, g_r, fired, _ = locate_root(g_of, t_old, g_lo, t_new, g_hi, directions, ttol)
                    if dense is not None:
                        dense[-1] = (dense[-1][0], t_r) + dense[-1][2:]
                    emit_teval(t_r)
                    yy, yyp = solver.interpolate(t_r)
                    y_ev, yp_ev = yy[0], yyp[0]
                    if t_eval is None:
                        out.add(np.array([t_r]), y_ev, yp_ev)
                    # the functions that reach zero together with it fire with it (a bridge's diode pair)
                    fired = fired | simultaneous(g_lo, g_hi, g_r, directions, rtol_min)
                    after = fire(t_r, y_ev, yp_ev, fired, np.zeros(n_ev, dtype=bool), g_r,
                                 np.maximum(np.abs(g_lo), np.abs(g_hi)), solver.h_used)
                    if after is None:
                        break
                    y_new, yp_new, done, inert = after
                    if t_eval is None:
                        out.add(np.array([t_r]), y_new, yp_new)
                    # restart at order 1 with a small step: no larger than the last step
                    # and DASSL's starting-step rule at the new state
                    h_last = abs(solver.h_used)
                    solver.restart(t_r, y_new, yp_new, None)
                    solver.h = math.copysign(min(abs(solver.h), h_last), solver.h)
                    g_new = _g_after_restart(dae, t_r, y_new, yp_new, solver.h)
                    # a function that fired and sits within roundoff of zero on its starting side after
                    # the restart must not fire again at that zero: it is taken as crossed, where it fired
                    # with the root before its own zero, a hair later (still on its starting side at the
                    # root, and left there by its action), or where its action changed nothing and the
                    # re-initialisation moved it back by roundoff (a threshold on an algebraic current,
                    # 5.6e-16 A back, fired a second time 1.1e-14 s later). An action that itself puts the
                    # state back before the zero is left to cross again (and the chattering guard to judge)
                    ahead = done & ((np.sign(g_r) == np.sign(g_lo)) | inert) & (np.sign(g_new) == np.sign(g_lo)) & (
                        np.abs(g_new) <= rtol_min * np.maximum(np.abs(g_lo), np.abs(g_hi)))
                    g_new[ahead] = -g_new[ahead]
                    g_lo_l = g_new.tolist()
                else:
                    g_lo_l = g_hi_l
            if not handled:
                if t_eval is None:
                    out.add1(t_new, *(solver.state_lists() if on_lists else (solver.y, solver.yp)))
                elif t_new >= next_te:
                    emit_teval(t_new)
            if progress is not None:
                progress(solver.t, (solver.t - t0) / span)
    except _Stop:
        pass
    except KeyboardInterrupt:
        status = "interrupted"
        tt = solver.t if solver else t0
        message = f"interrupted (KeyboardInterrupt) at t = {tt:.10g}; results up to that time are kept"
    except Exception as exc:  # noqa: BLE001 - a failing model keeps its results
        status = "failed"
        tt = solver.t if solver else t0
        message = f"at t = {tt:.10g}: {type(exc).__name__} raised: {exc}"
        exc_text = traceback.format_exc()
    modes_end = None
    if modes0 is not None:
        modes_end = modes_of()
        dae.set_mode_state(modes0)  # (so that the next run starts as this one did)
    if status == "success":
        message = f"reached t_end = {t_end:.10g}"
    tt, yy, yyp = out.arrays()
    res = Results(tt, yy, yyp, names, units, status, message, stats(), event_log, init_log, exc_text, dense,
                  getattr(dae, "lookup", None), getattr(dae, "derive", None), modes_end)
    return res


def _g_after_restart(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, h: float) -> np.ndarray:
    """Event functions at a (re)start. A function exactly at zero takes the
    sign it has just after t (at t + 100 uround (|t| + |h|), from y + dt y'),
    as IDA's IDARcheck1 does, so a crossing right after a restart at a zero
    (a ball leaving the ground) is not missed."""
    g = np.asarray(dae.events(t, y, yp), dtype=float).copy()
    zero = g == 0.0
    if zero.any():
        dt = math.copysign(root_tolerance(t, h), h)
        g1 = np.asarray(dae.events(t + dt, y + dt * yp, yp), dtype=float)
        g[zero] = g1[zero]
    return g


def _act(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray,
         quiet: np.ndarray) -> tuple[EventAction, list[int]]:
    """Call ``on_event`` for ``fired`` (bool, n_events): once for those not ``quiet``, then one by
    one for the quiet ones, each kept only if its action changes something (a mode by
    ``mode_state()``, y, y', a stop or a message; a DAE without ``mode_state`` always counts as
    changed). Returns the combined action (y and y' always set) and the indices that acted."""
    which: list[int] = []
    y_cur, yp_cur = y.copy(), yp.copy()
    stop, messages = False, []

    def apply(a: EventAction | None) -> tuple[np.ndarray, np.ndarray, EventAction]:
        a = a if a is not None else EventAction()
        y1 = y_cur if a.y is None else np.array(a.y, dtype=float)
        yp1 = yp_cur if a.yp is None else np.array(a.yp, dtype=float)
        return y1, yp1, a

    loud = fired & ~quiet
    if loud.any():
        y_cur, yp_cur, a = apply(dae.on_event(t, y_cur.copy(), yp_cur.copy(), loud.copy()))
        which += np.flatnonzero(loud).tolist()
        stop, messages = stop or a.stop, messages + ([a.message] if a.message else [])
    state_of = getattr(dae, "mode_state", None)
    for i in np.flatnonzero(fired & quiet):
        before = state_of() if state_of is not None else None
        one = np.zeros(len(fired), dtype=bool)
        one[i] = True
        y1, yp1, a = apply(dae.on_event(t, y_cur.copy(), yp_cur.copy(), one))
        unchanged = (before is not None and _same_state(before, state_of()) and np.array_equal(y1, y_cur)
                     and np.array_equal(yp1, yp_cur) and not a.stop and not a.message)
        if unchanged:
            continue
        which.append(int(i))
        y_cur, yp_cur = y1, yp1
        stop, messages = stop or a.stop, messages + ([a.message] if a.message else [])
    return EventAction(y=y_cur, yp=yp_cur, stop=stop, message="; ".join(messages)), sorted(which)


def _same_state(a: Any, b: Any) -> bool:
    """Whether two ``mode_state()`` snapshots are equal (arrays, or lists / tuples of them)."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same_state(x, z) for x, z in zip(a, b))
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except Exception:  # noqa: BLE001 - an opaque state: compare by ==
        return bool(a == b)


class _Stop(Exception):
    pass
