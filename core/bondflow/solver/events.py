"""Zero crossings of the event functions on the dense output.

Located by the Illinois variant of the secant method (regula falsi with the
retained end's value halved when the same end survives twice), over all event
functions at once, as SUNDIALS IDA's ``IDARootfind`` does; the tolerance is
``ROOT_TOL_FACTOR`` * unit roundoff * (|t| + |h|) (IDA: 100 * uround). The
root returned is the right end of the last bracket, so the crossing has
happened at the returned time.

Two rules (bondflow's, beyond IDA) decide which other functions fire at the
same instant:

- :func:`simultaneous`: at a located root, every other function that changes
  sign within the same step and sits at zero there, to the run's relative
  tolerance of its own size over the step, fires with it (two diodes in
  series whose currents reach zero together; their roots differ by far more
  than the root tolerance, by the off-state leak currents and the dense
  output's error, so the root finder alone would keep only one).
- :func:`departing_zero`: at the start, and after every event's action, a
  directed function that sits at zero and moves, a little ahead, to the side
  its direction fires on, fires at once (an ideal diode at v = 0 with v
  rising). A function at zero gives no sign change to locate, so IDA never
  reports it; a function with direction 0 does not fire this way, as the
  side it came from is unknown.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any
from collections.abc import Callable

import numpy as np

#: IDA's root tolerance: ttol = 100 * uround * (|t_n| + |h|).
ROOT_TOL_FACTOR = 100.0
UROUND = float(np.finfo(float).eps)
MAX_ROOT_ITERS = 200


def root_tolerance(t: float, h: float) -> float:
    """IDA's tolerance for the location of a root near t with step h."""
    return ROOT_TOL_FACTOR * UROUND * (abs(t) + abs(h))


def crossings(glo: np.ndarray, ghi: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Bool (n_events,): which functions cross zero going from glo to ghi,
    honouring ``directions`` (+1 rising only, -1 falling only, 0 both). A
    function that starts exactly at zero does not count (it fired already)."""
    rising = (glo < 0.0) & (ghi >= 0.0)
    falling = (glo > 0.0) & (ghi <= 0.0)
    return np.where(directions > 0, rising, np.where(directions < 0, falling, rising | falling))


def any_crossing(glo: list[float], ghi: list[float], directions: list[int]) -> bool:
    """Whether :func:`crossings` has any True, on lists (the per-step test: a few numpy calls on
    arrays of a few event functions cost ~10 us, this ~0.3 us a function)."""
    for a, b, d in zip(glo, ghi, directions):
        if (a < 0.0 <= b and d >= 0) or (a > 0.0 >= b and d <= 0):
            return True
    return False


def simultaneous(glo: np.ndarray, ghi: np.ndarray, g_root: np.ndarray, directions: np.ndarray,
                 rtol: float) -> np.ndarray:
    """Bool (n_events,): the functions that cross zero in the step [glo -> ghi]
    (values at its ends) and sit at zero at the located root (``g_root``):
    ``|g_root| <= rtol * max(|glo|, |ghi|)``, so their own root lies within
    about rtol of the step from it."""
    scale = np.maximum(np.abs(glo), np.abs(ghi))
    return crossings(glo, ghi, directions) & (np.abs(g_root) <= rtol * scale)


def departing_zero(g_side: np.ndarray, g_now: np.ndarray, g_ahead: np.ndarray, directions: np.ndarray,
                   zero_tol: np.ndarray | float) -> np.ndarray:
    """Bool (n_events,): the directed functions at zero now (``|g_now| <=
    zero_tol``) that move away from it to their firing side a little ahead
    (``g_ahead``). ``g_side``: a value from before (a function exactly at 0
    there is taken to come from the side opposite its direction)."""
    side = np.where(g_side != 0.0, g_side, -directions.astype(float))
    return ((np.abs(g_now) <= zero_tol) & (directions != 0) & crossings(side, g_ahead, directions)
            & (np.abs(g_ahead) > np.abs(g_now)))


def locate_root(g: Callable[[float], np.ndarray], tlo: float, glo: np.ndarray, thi: float, ghi: np.ndarray,
                directions: np.ndarray, ttol: float) -> tuple[float, np.ndarray, np.ndarray, int]:
    """First zero crossing in (tlo, thi] of the functions g(t) (n_events,).

    ``glo``/``ghi``: g at the ends; at least one function must cross. Returns
    (t_root, g(t_root), fired (bool, n_events), evaluations). t_root is
    within ttol after the earliest crossing.
    """
    nev = 0
    mask = crossings(glo, ghi, directions)
    if not mask.any():
        raise ValueError("locate_root needs a bracketed crossing")
    alpha = 1.0
    side = sideprev = 0
    for _ in range(MAX_ROOT_ITERS):
        if abs(thi - tlo) <= ttol:
            break
        # Illinois weight: same side kept twice -> weight the other end
        if side != 0 and side == sideprev:
            alpha = alpha * 2.0 if side == 2 else alpha * 0.5
        else:
            alpha = 1.0
        # secant on the function whose crossing is estimated earliest
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(mask, np.abs(ghi / (ghi - alpha * glo)), -1.0)
        imax = int(np.argmax(frac))
        tmid = thi - (thi - tlo) * ghi[imax] / (ghi[imax] - alpha * glo[imax])
        if not np.isfinite(tmid) or not (min(tlo, thi) < tmid < max(tlo, thi)):
            tmid = 0.5 * (tlo + thi)
        # keep away from the ends (IDA), so the bracket shrinks
        if abs(tmid - tlo) < 0.5 * ttol:
            fracint = abs(thi - tlo) / ttol
            tmid = tlo + (0.1 if fracint > 5 else 0.5 / fracint) * (thi - tlo)
        if abs(thi - tmid) < 0.5 * ttol:
            fracint = abs(thi - tlo) / ttol
            tmid = thi - (0.1 if fracint > 5 else 0.5 / fracint) * (thi - tlo)
        gmid = g(tmid)
        nev += 1
        sideprev = side
        left = crossings(glo, gmid, directions)
        if left.any():
            thi, ghi, mask, side = tmid, gmid, left, 1
        else:
            tlo, glo, side = tmid, gmid, 2
            mask = crossings(glo, ghi, directions)
            if not mask.any():  # cannot happen for a true bracket; be safe
                break
    fired = crossings(glo, ghi, directions)
    return thi, ghi, fired, nev


class ChatterGuard:
    """Stops a run whose events come too thick: ``count`` events within a
    time window of ``window`` [s] (default, set by the driver: 1e-7 of the
    span, at least 1000 root tolerances)."""

    def __init__(self, count: int, window: float) -> None:
        self.count = int(count)
        self.window = float(window)
        self.times: deque[float] = deque(maxlen=max(self.count, 2))

    def add(self, t: float) -> str | None:
        """Record an event at t; return a message if the run chatters."""
        self.times.append(t)
        if self.count > 0 and len(self.times) >= self.count:
            span = self.times[-1] - self.times[0]
            if span <= self.window:
                return (f"chattering: {self.count} events within {span:.3g} s (limit {self.window:.3g} s) "
                        f"up to t = {t:.10g}; the mode switches faster than the model can be integrated "
                        "(a Zeno or chattering switch; add hysteresis or a resting mode)")
        return None


def functions_at_restart(dae: Any, t: float, y: np.ndarray, yp: np.ndarray, h: float) -> np.ndarray:
    """Event functions at a (re)start (n_events,). A function exactly at zero takes the sign it has just
    after t (at t + 100 uround (|t| + |h|), from y + dt y'), as IDA's IDARcheck1 does, so that a
    crossing right after a restart at a zero (a ball leaving the ground) is not missed."""
    g = np.asarray(dae.events(t, y, yp), dtype=float).copy()
    zero = g == 0.0
    if zero.any():
        dt = math.copysign(root_tolerance(t, h), h)
        g1 = np.asarray(dae.events(t + dt, y + dt * yp, yp), dtype=float)
        g[zero] = g1[zero]
    return g
