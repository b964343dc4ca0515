"""Operating points of a compiled DAE: where a linearisation is taken.

Three kinds (:func:`operating_point`):

* ``"initial"``: the consistent initial values at t0
  (:func:`bondflow.solver.consistent_init` from the model's y0);
* a time t [s]: the state reached at t by a simulation from t0
  (:func:`bondflow.solver.solve`), with its y' (the model may be moving there:
  the linearisation is then the frozen-time one);
* ``"steady"``: a rest state, F(t, y, y') = 0 with y' = 0, by Newton's method
  over the variables that can be at rest (:func:`steady_state`).

Every operating point is in the variables of the *full* compiled model: a
model compiled with ``eliminate=True`` (:class:`~bondflow.compile.eliminate.ReducedDAE`)
is analysed through its ``full`` model, whose Jacobians are the kernels' own
(the substitution of the eliminated variables is only a faster way to solve).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..dae import DIFFERENTIAL

#: Newton iterations of the steady-state solve (a full Newton method with a line search converges in a
#: handful on the models here; more means no solution nearby)
STEADY_MAX_ITERS = 50
#: the steady state holds when every residual is below this fraction of the size of its row's terms
STEADY_RTOL = 1e-9
#: ... or below the change of its row for a change of this much (SI) in each of its unknowns
STEADY_ATOL = 1e-10
#: up to this many unknowns the steady-state Newton steps are dense (least squares where singular)
DENSE_STEADY_MAX = 3000


class OperatingPointError(ValueError):
    """No operating point of the kind asked for: the message says why and which equations."""


@dataclass
class OperatingPoint:
    """Where a model is linearised: time ``t`` [s], ``y`` and ``yp`` (n,) of the full compiled model.

    ``how``: "initial", "time" or "steady". ``moving``: the positions that a steady state leaves
    moving at constant speed (their speeds are ``yp`` there). ``residual``: max |F(t, y, yp)| there.
    ``unique``: False where the steady state is one of many (its Newton matrix was singular: positions
    that nothing fixes, such as the duplicated node coordinates of beam elements, keep their start).
    """

    t: float
    y: np.ndarray
    yp: np.ndarray
    how: str
    moving: list[str] = field(default_factory=list)
    residual: float = 0.0
    unique: bool = True


def full_model(dae: Any) -> Any:
    """The full compiled model behind ``dae`` (itself unless it is a reduced one)."""
    return getattr(dae, "full", dae)


def _to_full(dae: Any, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(y, yp) of the full model from a reduced model's (z, z'); unchanged for a full model."""
    full = full_model(dae)
    if full is dae:
        return np.array(y, dtype=float), np.array(yp, dtype=float)
    y_full = dae.expand(np.asarray(y, dtype=float))
    yp_full = np.zeros(full.n)
    # (eliminated variables are algebraic: no equation holds their derivative)
    yp_full[dae.plan.kept] = yp
    return y_full, yp_full


def initial_point(dae: Any, *, rtol: float = 1e-8, atol: float = 1e-10) -> OperatingPoint:
    """The consistent initial values at t0 of ``dae`` (its y0, made consistent)."""
    from ..solver import consistent_init

    full = full_model(dae)
    y, yp, _ = consistent_init(full, full.t0, full.y0, full.yp0, rtol=rtol, atol=atol)
    return OperatingPoint(float(full.t0), y, yp, "initial", residual=_max_residual(full, full.t0, y, yp))


def point_at_time(dae: Any, t: float, **solver_options: Any) -> OperatingPoint:
    """The state of ``dae`` at time ``t`` [s] of a simulation from t0 (options as :func:`bondflow.solver.solve`;
    default rtol 1e-8, atol 1e-10). Raises :class:`OperatingPointError` if the run fails before t."""
    from ..solver import solve

    t = float(t)
    t0 = float(dae.t0)
    if t <= t0:
        if t == t0:
            return initial_point(dae)
        raise OperatingPointError(f"operating point at t = {t:g} s: the model starts at t0 = {t0:g} s; "
                                  f"expected a time after t0")
    options = {"rtol": 1e-8, "atol": 1e-10, **solver_options}
    options.pop("t_eval", None)
    res = solve(dae, t, t_eval=[t], **options)
    if res.status not in ("success",) or not len(res.t) or res.t[-1] != t:
        raise OperatingPointError(f"operating point at t = {t:g} s: the simulation ended with status "
                                  f"{res.status!r} at t = {res.t[-1] if len(res.t) else t0:g} s: {res.message}")
    y, yp = _to_full(dae, res.y[-1], res.yp[-1])
    full = full_model(dae)
    return OperatingPoint(t, y, yp, "time", residual=_max_residual(full, t, y, yp))


def _max_residual(full: Any, t: float, y: np.ndarray, yp: np.ndarray) -> float:
    F = full.residual(t, y, yp)
    return float(np.max(np.abs(F))) if len(F) else 0.0


def cyclic_positions(full: Any, jy: sp.csc_matrix) -> np.ndarray:
    """Indices of the differential variables that no equation depends on at this point: their column of
    dF/dy is zero (structurally, or in value: a body's angle at rest when nothing acts through its
    points' offsets). A motor's angle, a body's x and y when nothing acts on its position, a work or
    energy integral. In a steady state they may keep moving at constant speed: their value is free
    and their derivative is fixed by the equation that integrates them."""
    jy = sp.csc_matrix(jy)
    nz = np.zeros(jy.shape[1], dtype=bool)
    cols = np.repeat(np.arange(jy.shape[1]), np.diff(jy.indptr))
    nz[cols[jy.data != 0.0]] = True
    return np.flatnonzero(~nz & (np.asarray(full.kinds) == DIFFERENTIAL))


def steady_state(dae: Any, *, t: float | None = None, y: np.ndarray | None = None,
                 max_iters: int = STEADY_MAX_ITERS, rtol: float = STEADY_RTOL, atol: float = STEADY_ATOL
                 ) -> OperatingPoint:
    """A rest state of ``dae``: F(t, y, y') = 0 with y' = 0, except the positions that move at constant speed.

    Newton's method from ``y`` (default: the consistent initial values) at time ``t`` [s] (default
    t0; time-dependent sources are taken at that time). The unknowns are y of every variable but the
    *cyclic* positions (:func:`cyclic_positions`), which keep their value, and those positions'
    speeds y'. Where the Newton matrix is singular (positions nothing fixes; rigid-body and
    duplicated coordinates), each step is the least-squares step of minimum norm, so those keep their
    start and the point is one of many (``unique`` False). The equations hold when each residual is
    below ``rtol`` times the size of its row's terms plus the row's change for changes of ``atol`` (SI)
    in its unknowns (as a solver's absolute tolerance: rows of roundoff-sized terms need it).

    Raises :class:`OperatingPointError` naming the equations that cannot hold at rest when there is
    no steady state nearby (a constant force on a free body, a constant current into a capacitor).
    """
    full = full_model(dae)
    n = full.n
    start = initial_point(dae) if y is None else None
    t = float(full.t0 if t is None else t)
    if y is None:
        y = start.y.copy()
    else:
        y = np.array(y, dtype=float)
        if y.shape != (n,):
            raise OperatingPointError(f"steady state: y must have shape ({n},) (the full model's unknowns), "
                                      f"got {y.shape}")
    yp = np.zeros(n)
    jy, jyp = full.jacobians(t, y, yp)
    cyc = cyclic_positions(full, jy)
    if start is not None and len(cyc):
        yp[cyc] = start.yp[cyc]  # (a good first guess of the speeds)

    def split(cyc: np.ndarray) -> np.ndarray:
        is_cyc = np.zeros(n, dtype=bool)
        is_cyc[cyc] = True
        return np.flatnonzero(~is_cyc)

    def newton_matrix(jy: Any, jyp: Any, rest: np.ndarray, cyc: np.ndarray) -> sp.csc_matrix:
        return sp.hstack([sp.csc_matrix(jy)[:, rest], sp.csc_matrix(jyp)[:, cyc]], format="csc")

    def unpack(z_step: np.ndarray, rest: np.ndarray, cyc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dy, dyp = np.zeros(n), np.zeros(n)
        dy[rest] = z_step[:len(rest)]
        dyp[cyc] = z_step[len(rest):]
        return dy, dyp

    def row_scale(jy: Any, jyp: Any, F: np.ndarray, dy: np.ndarray, dyp: np.ndarray) -> np.ndarray:
        # the size of each row's terms, before and after the Newton step: |dF/dy| (|y| + |dy|) (and the
        # same for the speeds) plus what the row holds without them (a source's value)
        return (abs(sp.csr_matrix(jy)) @ (np.abs(y) + np.abs(dy)) + abs(sp.csr_matrix(jyp)) @ (np.abs(yp) + np.abs(dyp))
                + np.abs(F))

    def floor(jy: Any, jyp: Any) -> np.ndarray:
        return atol * (abs(sp.csr_matrix(jy)) @ np.ones(n) + abs(sp.csr_matrix(jyp)) @ np.ones(n))

    F = full.residual(t, y, yp)
    scale = np.zeros(n)
    unique = True
    for _ in range(max_iters):
        # (the free positions are those of the current iterate: a body's angle is free at rest and bound
        # once the body turns with its points off its centre, which is then no steady state)
        cyc = cyclic_positions(full, jy)
        bound = np.setdiff1d(np.flatnonzero(yp), cyc)
        if len(bound):
            yp[bound] = 0.0
            F = full.residual(t, y, yp)
        rest = split(cyc)
        J = newton_matrix(jy, jyp, rest, cyc)
        step, singular = _newton_step(J, -F)
        dy, dyp = unpack(step, rest, cyc)
        scale = np.maximum(scale, row_scale(jy, jyp, F, dy, dyp))
        tol = rtol * scale + floor(jy, jyp)
        if np.all(np.abs(F) <= tol):
            break
        unique = unique and not singular
        weight = 1.0 / np.maximum(tol, 1e-300)
        norm0 = np.linalg.norm(F * weight)
        lam = 1.0
        for _ls in range(30):  # a backtracking line search on the scaled residual
            y_try, yp_try = y + lam * dy, yp + lam * dyp
            F_try = full.residual(t, y_try, yp_try)
            if np.all(np.isfinite(F_try)) and np.linalg.norm(F_try * weight) < norm0 * (1 - 1e-4 * lam):
                break
            lam *= 0.5
        else:
            break  # no descent: the least-squares minimum (or a point that the step cannot leave)
        y, yp, F = y_try, yp_try, F_try
        jy, jyp = full.jacobians(t, y, yp)
    # (a little looser than the Newton test: a least-squares minimum can stop just above it)
    tol = 100 * (rtol * scale + floor(jy, jyp))
    bad = np.flatnonzero(np.abs(F) > tol)
    if len(bad):
        worst = bad[np.argsort(-np.abs(F[bad]) / np.maximum(tol[bad], 1e-300))][:3]
        where = "; ".join(f"{full.equation_owner(int(r))} keeps a residual of {F[r]:.3g} (its terms are of size "
                          f"{scale[r]:.3g})" for r in worst)
        moving = ", ".join(full.names[i] for i in cyc[:8]) or "none"
        raise OperatingPointError(
            f"no steady state near the {'initial state' if start is not None else 'given state'} at t = {t:g} s: "
            f"with y' = 0 (positions moving at constant speed: {moving}) the equations cannot all hold: {where}. "
            f"Something accelerates or charges without end (a constant force on a free body, a constant current "
            f"into a capacitor, a source with no path to balance it); linearise at the initial state or at a time "
            f"of a run instead")
    return OperatingPoint(t, y, yp, "steady", moving=[full.names[i] for i in cyc if abs(yp[i]) > atol],
                          residual=float(np.max(np.abs(F))) if n else 0.0, unique=unique)


def _newton_step(J: sp.csc_matrix, rhs: np.ndarray) -> tuple[np.ndarray, bool]:
    """(step, singular): J step = rhs by LU, or the minimum-norm least-squares step where J is singular."""
    n = J.shape[0]
    if n <= DENSE_STEADY_MAX:
        Jd = J.toarray()
        try:
            with warnings.catch_warnings():  # (a singular matrix is expected here: least squares follow)
                warnings.simplefilter("ignore", sla.LinAlgWarning)
                lu = sla.lu_factor(Jd, check_finite=True)
            diag = np.abs(np.diag(lu[0]))
            if diag.min() > 1e-13 * max(diag.max(), 1e-300):
                return sla.lu_solve(lu, rhs), False
        except (ValueError, sla.LinAlgError):
            pass
        step = sla.lstsq(Jd, rhs, cond=1e-12, lapack_driver="gelsd")[0]
        return step, True
    try:
        lu = spla.splu(J)
        step = lu.solve(rhs)
        if np.all(np.isfinite(step)) and np.linalg.norm(J @ step - rhs) <= 1e-8 * max(np.linalg.norm(rhs), 1e-300):
            return step, False
    except RuntimeError:
        pass
    step = spla.lsmr(J, rhs, atol=1e-14, btol=1e-14, maxiter=20 * n)[0]
    return step, True


def operating_point(dae: Any, at: Any = "initial", **options: Any) -> OperatingPoint:
    """The operating point ``at``: "initial", "steady", a time t [s] (float), or an
    :class:`OperatingPoint` (returned as it is). ``options`` go to :func:`point_at_time` (solver
    options) or :func:`steady_state` (``t``, ``y``)."""
    if isinstance(at, OperatingPoint):
        return at
    if isinstance(at, str):
        if at == "initial":
            return initial_point(dae)
        if at == "steady":
            return steady_state(dae, **options)
        raise OperatingPointError(f"operating point {at!r}: expected 'initial', 'steady' or a time in s")
    if isinstance(at, (int, float)) and not isinstance(at, bool) and math.isfinite(at):
        return point_at_time(dae, float(at), **options)
    raise OperatingPointError(f"operating point {at!r}: expected 'initial', 'steady', a time in s or an "
                              f"OperatingPoint")
