"""What happens at a located event: the DAE's actions, the re-initialisation after them, and the
cascade of other event functions that an action makes cross zero at the same instant."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from bondflow.dae import DAE, EventAction

from .events import ChatterGuard, crossings, departing_zero, root_tolerance
from .initial import InitError
from .results import EventRecord

#: Events fired at one instant in a cascade (one action making other event functions cross), at most.
MAX_CASCADE = 20
#: A cascade crossing must leave zero by more than this (relative): a function that merely sits at zero
#: at the event (both pairs of a bridge rectifier at the source's zero crossing) does not fire.
CASCADE_NOISE = 1e-10


@dataclass
class Fired:
    """After the actions at an event: the new consistent y, y' (n,), which functions acted (``done``)
    and which of those acted without changing a mode or a value (``inert``), bool (n_events,)."""

    y: np.ndarray
    yp: np.ndarray
    done: np.ndarray
    inert: np.ndarray


@dataclass
class Ended:
    """An action ended the run at time t: ``status`` "stopped" (an event asked to stop) or "failed"."""

    status: str
    message: str
    t: float
    y: np.ndarray | None = None
    yp: np.ndarray | None = None


class EventActions:
    """Applies the DAE's actions for located events.

    ``reinit(t, y, yp)`` gives consistent values after an action (the driver's consistent
    initialisation); ``guard`` stops a run whose events come too thick; ``log`` receives an
    :class:`EventRecord` per event. ``owners`` (n_events,), optional: the component of each event
    function; after an action, the functions of *other* components that it made cross zero fire at
    the same instant (a cascade), while a component's own functions may jump as its mode changes
    and are left to it.
    """

    def __init__(self, dae: DAE, directions: np.ndarray, names: list[str], owners: np.ndarray | None,
                 rtol_min: float, reinit: Callable[[float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
                 guard: ChatterGuard, log: list[EventRecord]) -> None:
        self.dae, self.directions, self.names, self.owners = dae, directions, names, owners
        self.rtol_min, self.reinit, self.guard, self.log = rtol_min, reinit, guard, log
        self.modes_of = getattr(dae, "mode_state", None)
        self.count = 0

    def fire(self, t_r: float, y_ev: np.ndarray, yp_ev: np.ndarray, fired: np.ndarray, quiet: np.ndarray,
             g_before: np.ndarray, scale: np.ndarray, h_ref: float, h: float) -> Fired | Ended:
        """Handle the events ``fired`` (bool, n_events) at t_r [s] and the cascade they set off.

        ``quiet``: fired functions that merely sit at zero (an action of theirs that changes nothing is
        not an event); ``g_before``: the functions at t_r before any action; ``scale`` (n_events,): each
        function's size over the step, for what counts as sitting at zero; ``h_ref``: the last step,
        ``h`` the next one (its sign is the direction of time)."""
        n_ev = len(fired)
        done = np.zeros(n_ev, dtype=bool)
        inert = np.zeros(n_ev, dtype=bool)
        tried = fired.copy()
        y_new, yp_new = y_ev, yp_ev
        for _ in range(MAX_CASCADE):
            before = self.modes_of() if self.modes_of is not None else None
            action, which = act(self.dae, t_r, y_ev, yp_ev, fired, quiet)
            if not which:
                break  # only functions at zero whose actions change nothing: already consistent
            done[which] = True
            if before is not None and same_state(before, self.modes_of()) and np.array_equal(action.y, y_ev) \
                    and np.array_equal(action.yp, yp_ev) and not action.stop:
                inert[which] = True  # (a monitor: its action changes no mode and no value)
            self.count += 1
            self.log.append(EventRecord(t_r, which, [self.names[i] for i in which], action.message, action.stop))
            if action.stop:
                return Ended("stopped", f"stopped by event at t = {t_r:.10g}"
                             + (f": {action.message}" if action.message else ""), t_r, y_ev.copy(), yp_ev.copy())
            chatter = self.guard.add(t_r)
            if chatter:
                return Ended("failed", chatter, t_r)
            try:
                y_new, yp_new = self.reinit(t_r, np.array(action.y, dtype=float), np.array(action.yp, dtype=float))
            except InitError as exc:
                return Ended("failed", f"re-initialisation after the event at t = {t_r:.10g} failed: {exc}", t_r)
            fired, quiet, g_before = self._cascade(t_r, y_new, yp_new, g_before, scale, done, tried, h_ref, h)
            if not fired.any():
                break
            tried |= fired
            y_ev, yp_ev = y_new, yp_new
        return Fired(y_new, yp_new, done, inert)

    def _cascade(self, t: float, y: np.ndarray, yp: np.ndarray, g_before: np.ndarray, scale: np.ndarray,
                 done: np.ndarray, tried: np.ndarray, h_ref: float, h: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The functions of other components that the actions so far made cross zero at t (``fired``),
        those among them that sit at zero and move to their firing side (``quiet``), and the functions
        after the actions. A crossing must hold a little ahead too (along y'), so that roundoff around
        a function that sits at zero at this instant does not count."""
        directions = self.directions
        g_after = np.asarray(self.dae.events(t, y, yp), dtype=float)
        mine = np.isin(self.owners, self.owners[done]) if self.owners is not None else done
        dt_look = math.copysign(max(0.01 * abs(h_ref), 1e3 * root_tolerance(t, h)), h)
        g_ahead = np.asarray(self.dae.events(t + dt_look, y + dt_look * yp, yp), dtype=float)
        clear = np.abs(g_after) > CASCADE_NOISE * np.maximum(1.0, np.abs(g_before))
        crossed = crossings(g_before, g_after, directions) & crossings(g_before, g_ahead, directions) & clear & ~mine
        quiet = departing_zero(g_before, g_after, g_ahead, directions, self.rtol_min * scale) & ~crossed & ~mine
        quiet &= ~tried
        return crossed | quiet, quiet, g_after


def act(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray,
        quiet: np.ndarray) -> tuple[EventAction, list[int]]:
    """Call ``on_event`` for ``fired`` (bool, n_events): once for those not ``quiet``, then one by one
    for the quiet ones, each kept only if its action changes something (a mode by ``mode_state()``,
    y, y', a stop or a message; a DAE without ``mode_state`` always counts as changed). Returns the
    combined action (y and y' always set) and the indices that acted."""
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
        unchanged = (before is not None and same_state(before, state_of()) and np.array_equal(y1, y_cur)
                     and np.array_equal(yp1, yp_cur) and not a.stop and not a.message)
        if unchanged:
            continue
        which.append(int(i))
        y_cur, yp_cur = y1, yp1
        stop, messages = stop or a.stop, messages + ([a.message] if a.message else [])
    return EventAction(y=y_cur, yp=yp_cur, stop=stop, message="; ".join(messages)), sorted(which)


def same_state(a: Any, b: Any) -> bool:
    """Whether two ``mode_state()`` snapshots are equal (arrays, or lists / tuples of them)."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_state(x, z) for x, z in zip(a, b))
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except Exception:  # noqa: BLE001 - an opaque state: compare by ==
        return bool(a == b)
