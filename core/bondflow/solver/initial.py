"""Consistent initial values for DAEs of index <= 2.

Index 1 (after SUNDIALS IDA's ``IDA_YA_YDP_INIT``, Brown, Hindmarsh & Petzold,
SIAM J. Sci. Comput. 19, 1998): keep the differential y, solve F = 0 for y' of
the differential variables and y of the algebraic ones, by Newton's method
with the DAE's Jacobians.

Index 2 (rows with ``eq_kinds == CONSTRAINT``, velocity-level constraints
g(t, y) = 0):

A. correct the differential variables by a minimum-norm (in the error
   weights) Gauss-Newton step so that the constraint rows and the algebraic
   rows hold; algebraic and index-2 variables move far more cheaply (in a
   compiled bond graph the index-2 flows of dependent storages appear in
   junction balances);
B. solve the differential and algebraic rows together with the constraint
   rows differentiated once, dg/dt = g_t + g_y y' = 0 (g_t by a forward
   difference in t, g_y the constraint rows of dF/dy), for y' of the
   differential variables and of the algebraic variables that appear in
   constraint rows (fixed by A), and y of the other algebraic and of the
   index-2 variables.

Without constraint rows, B is exactly the index-1 problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bondflow.dae import ALGEBRAIC, CONSTRAINT, DAE, DIFFERENTIAL, INDEX2, fast_paths

from .differences import complete
from .linear import DENSE_MAX_N
from .options import per_variable

#: Newton iterations allowed in each phase (IDA's ``maxnit`` is 4 per Jacobian,
#: up to 10 Jacobians; one full Newton with line search needs fewer).
MAX_ITERS = 30
#: Converged when the weighted RMS update is below this (IDA uses
#: 0.33 * 0.01 in its own norm; we ask for more, as the start sets the BDF history).
UPDATE_TOL = 1e-9
#: ... or when the update stops shrinking (or the iterations run out) while it is below this in the
#: error weights: a start within 1e-4 of the local error tolerance (bondflow; IDA accepts 0.0033).
WEIGHTED_TOL = 1e-4
#: Phase A lets algebraic variables move this much more cheaply than differential ones.
ALG_FREEDOM = 1e3
#: Phase A uses a dense least-squares solve up to this many unknowns, LSQR above.
LSTSQ_DENSE_MAX = 3000


class InitError(RuntimeError):
    """Consistent initialisation failed; the message says at which phase."""


@dataclass
class Change:
    """One value that initialisation changed: ``name``, ``what`` ("y" or
    "y'"), ``old``, ``new`` (in the variable's SI unit, per second for y')."""

    name: str
    what: str
    old: float
    new: float

    @property
    def delta(self) -> float:
        return self.new - self.old


@dataclass
class InitRecord:
    """What consistent initialisation did at time ``t``.

    ``projected``: differential variables moved to satisfy the constraints
    and algebraic equations (index 2, phase A); ``changes``: every value that
    changed (y of algebraic and index-2 variables, y' of differential ones,
    and projected differential y), largest relative change first;
    ``residual``: max |F| over the non-constraint rows plus max |g| at the
    end; ``iterations``: Newton iterations (both phases); ``nre``/``nje``.
    """

    t: float
    changes: list[Change] = field(default_factory=list)
    projected: list[Change] = field(default_factory=list)
    residual: float = 0.0
    iterations: int = 0
    nre: int = 0
    nje: int = 0

    def summary(self, count: int = 5) -> str:
        if not self.changes:
            return f"t = {self.t:.6g}: initial values were consistent"
        parts = [f"{c.name}{'' if c.what == 'y' else chr(39)} {c.old:.6g} -> {c.new:.6g}" for c in self.changes[:count]]
        more = f" and {len(self.changes) - count} more" if len(self.changes) > count else ""
        return f"t = {self.t:.6g}: changed " + ", ".join(parts) + more


def _lin_solve(a: sp.spmatrix, b: np.ndarray, least_squares: bool = False) -> np.ndarray:
    if a.shape[0] <= DENSE_MAX_N:
        ad = a.toarray() if sp.issparse(a) else a
        if least_squares:
            # columns scaled to unit norm first: the least-squares solve cuts singular values below eps
            # times the largest, and unknowns of very different sizes (the y' of a node held by a
            # femtofarad next to the y of a current through millisiemens) would lose the small columns
            norms = np.linalg.norm(ad, axis=0)
            scale = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)
            return sla.lstsq(ad * scale, b, check_finite=False)[0] * scale
        # (LAPACK gesv as scipy.linalg.solve's getrf + getrs, without its ~100 us of checks and
        # condition estimate; singular: LinAlgError)
        return np.linalg.solve(ad, b)
    return spla.splu(sp.csc_matrix(a)).solve(b)



def _array(a: Any) -> np.ndarray:
    """A matrix as a dense float array (scipy.sparse or array-like)."""
    return a.toarray() if sp.issparse(a) else np.asarray(a, dtype=float)


def _project_dense(jd: np.ndarray, ja: np.ndarray, r: np.ndarray, wd: np.ndarray, wa: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The step of phase A: min ||W_d dy_d|| subject to J_d dy_d + J_a dy_a = -r, dy_a unpenalised.

    The differential variables move only by the part of the residual that the algebraic
    variables cannot absorb (its component orthogonal to range(J_a)); the algebraic ones then
    take the rest (minimum norm in their weights). A finite weight on dy_a instead lets the
    differential variables move whenever an algebraic variable starts at zero (weight 1/atol).
    """
    nr = len(r)
    if ja.shape[1]:
        u, sv, _ = sla.svd(ja, full_matrices=True, check_finite=False)
        rank = int(np.sum(sv > max(ja.shape) * UROUND * (sv[0] if len(sv) else 0.0)))
        u_perp = u[:, rank:]
    else:
        u_perp = np.eye(nr)
    if u_perp.shape[1] and jd.shape[1]:
        z = sla.lstsq(u_perp.T @ (jd / wd), -(u_perp.T @ r), check_finite=False)[0]
        dyd = z / wd
    else:
        dyd = np.zeros(jd.shape[1])
    rest = -r - jd @ dyd
    dya = sla.lstsq(ja / wa, rest, check_finite=False)[0] / wa if ja.shape[1] else np.zeros(0)
    return dyd, dya

class _Problem:
    """The DAE at time t with the run's error weights, its variables and equations by class, and its
    residual and Jacobians counted in the record ``rec``."""

    def __init__(self, dae: Any, t: float, rtol: np.ndarray, atol: np.ndarray, rec: InitRecord) -> None:
        self.dae, self.t, self.n, self.rec = dae, float(t), int(dae.n), rec
        self.rtol, self.atol = rtol, atol
        self.names = list(dae.names)
        kinds, eqk = np.asarray(dae.kinds), np.asarray(dae.eq_kinds)
        self.dvar = np.flatnonzero(kinds == DIFFERENTIAL)
        self.avar = np.flatnonzero(kinds == ALGEBRAIC)
        self.ivar = np.flatnonzero(kinds == INDEX2)
        self.crow = np.flatnonzero(eqk == CONSTRAINT)
        self.arow = np.flatnonzero(eqk == ALGEBRAIC)
        if len(self.dvar) + len(self.avar) + len(self.ivar) != self.n:
            raise InitError("kinds must be DIFFERENTIAL, ALGEBRAIC or INDEX2 for every variable; got "
                            f"{sorted(set(kinds.tolist()))}")
        # small systems work on dense arrays throughout (a scipy.sparse conversion, slice or product
        # costs 20-100 us at any size, more than a small re-initialisation's arithmetic)
        self.dense = self.n <= DENSE_MAX_N
        self.fast = fast_paths(dae)
        self._dense_jacobians = self.fast.jacobians_dense if self.dense else None

    def weights(self, v: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """1 / (rtol |v| + atol), of the variables ``idx`` (all by default)."""
        if idx is None:
            return 1.0 / (self.rtol * np.abs(v) + self.atol)
        return 1.0 / (self.rtol[idx] * np.abs(v[idx]) + self.atol[idx])

    def res(self, tt: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        self.rec.nre += 1
        return np.asarray(self.dae.residual(tt, y, yp), dtype=float)

    def jacs(self, y: np.ndarray, yp: np.ndarray) -> tuple[Any, Any]:
        """(dF/dy, dF/dy') at t: dense arrays for a small system, else CSC."""
        self.rec.nje += 1
        if self._dense_jacobians is not None:
            return self._dense_jacobians(self.t, y, yp)
        jy, jyp = self.dae.jacobians(self.t, y, yp)
        if self.dense:
            return _array(jy), _array(jyp)
        return sp.csc_matrix(jy), sp.csc_matrix(jyp)


def consistent_init(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, *,
                    rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8
                    ) -> tuple[np.ndarray, np.ndarray, InitRecord]:
    """Consistent (y, y') near the given ones at time t [s].

    ``y``, ``yp``: arrays (n,), not modified. ``rtol``/``atol``: the error weights (scalar or (n,))
    used to measure changes and convergence. Returns (y, yp, record). Raises :class:`InitError` when
    a phase fails. A DAE with only a residual gets difference-quotient Jacobians
    (:func:`bondflow.solver.differences.complete`; their residual evaluations count in
    ``record.nre``).
    """
    given, dae = dae, complete(dae, atol, rtol)
    n = int(dae.n)
    y, yp, rec = consistent_values(dae, t, y, yp, per_variable(rtol, n, "rtol"), per_variable(atol, n, "atol"))
    dq = getattr(dae, "differences", None) if dae is not given else None
    rec.nre += dq.nre if dq is not None else 0
    return y, yp, rec


def consistent_values(dae: Any, t: float, y: np.ndarray, yp: np.ndarray, rtol: np.ndarray, atol: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, InitRecord]:
    """:func:`consistent_init` for a DAE already checked and completed (the integrator's), with the
    tolerances as arrays (n,)."""
    n = int(dae.n)
    rec = InitRecord(t=float(t))
    p = _Problem(dae, t, rtol, atol, rec)
    y_start, yp_start = np.array(y, dtype=float), np.array(yp, dtype=float)
    y, yp = y_start.copy(), yp_start.copy()
    if len(p.crow):
        _project(p, y, yp)
    ypcols, ycols = _phase_b_unknowns(p, y, yp)
    y, yp = _phase_b(p, y, yp, ypcols, ycols)
    _algebraic_derivatives(p, y, yp)
    fin = p.res(t, y, yp)
    rec.residual = float(np.max(np.abs(fin))) if n else 0.0
    _record_changes(p, y_start, yp_start, y, yp, ycols)
    return y, yp, rec


def _project(p: _Problem, y: np.ndarray, yp: np.ndarray) -> None:
    """Phase A: the differential variables (and the algebraic and index-2 ones, far more cheaply)
    moved onto g = 0 and F_alg = 0 by minimum-norm Gauss-Newton steps, in place."""
    t, rows = p.t, np.concatenate([p.arow, p.crow])
    # index-2 variables move freely too: in a bond graph they appear in junction balances
    cols_d, cols_a = p.dvar, np.concatenate([p.avar, p.ivar])
    nd, na = len(cols_d), len(cols_a)
    for _ in range(MAX_ITERS):
        r = p.res(t, y, yp)[rows]
        if not np.all(np.isfinite(r)):
            raise InitError(f"t = {t:.6g}: residual is not finite at the initial values (rows "
                            f"{rows[~np.isfinite(r)][:5].tolist()})")
        if np.max(np.abs(r), initial=0.0) <= 100 * UROUND * (1.0 + np.max(np.abs(y))):
            # satisfied to roundoff (the update test can be too strict when atol is tiny), or
            # consistent as given: the minimum-norm step would be roundoff
            return
        jr = p.jacs(y, yp)[0][rows]
        jd, ja = jr[:, cols_d], jr[:, cols_a]
        wd, wa = p.weights(y, cols_d), p.weights(y, cols_a)
        # min ||W_d dy_d||^2 (+ a much cheaper ||W_a dy_a||^2) s.t. J_d dy_d + J_a dy_a = -r, as the
        # minimum-norm solution in scaled unknowns z = W dy; scaling the columns keeps it well
        # conditioned where a KKT matrix with W^2 in it is not
        try:
            if nd + na <= LSTSQ_DENSE_MAX:
                dyd, dya = _project_dense(_array(jd), _array(ja), r, wd, wa)
            else:
                m_s = sp.hstack([jd @ sp.diags(1.0 / wd), ja @ sp.diags(ALG_FREEDOM / wa)], format="csc")
                z = spla.lsqr(m_s, -r, atol=1e-14, btol=1e-14, iter_lim=10 * m_s.shape[1])[0]
                dyd, dya = z[:nd] / wd, z[nd:] * ALG_FREEDOM / wa
        except (RuntimeError, np.linalg.LinAlgError, ValueError) as exc:
            raise InitError(f"t = {t:.6g}: projection onto the constraints failed ({exc}); the constraint rows "
                            "may be dependent or not involve differential variables") from exc
        y[cols_d] += dyd
        y[cols_a] += dya
        p.rec.iterations += 1
        upd = math.sqrt((np.sum((dyd * wd) ** 2) + np.sum((dya * p.weights(y, cols_a)) ** 2)) / max(nd + na, 1))
        if upd <= UPDATE_TOL:
            return
    raise InitError(f"t = {t:.6g}: projection onto the constraints did not converge in {MAX_ITERS} iterations")


def _phase_b_unknowns(p: _Problem, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unknowns of phase B: y' of the differential variables and of the algebraic variables that
    appear in constraint rows (a compiled bond graph's constraints pass through port variables; phase
    A fixed their y), and y of the other algebraic and of the index-2 variables."""
    if len(p.crow):
        # the stored entries, as the pattern (a partial derivative that happens to be 0 here counts):
        # the DAE's fixed pattern, else that of a Jacobian made here
        in_con = np.zeros(p.n, dtype=bool)
        patterns = p.fast.coo_patterns
        if patterns is not None:
            ry, cy = patterns()[0]
            in_con[cy[np.isin(ry, p.crow)]] = True
        else:
            p.rec.nje += 1
            in_con[sp.csr_matrix(p.dae.jacobians(p.t, y, yp)[0])[p.crow].indices] = True
        bvar, avar_y = p.avar[in_con[p.avar]], p.avar[~in_con[p.avar]]
    else:
        bvar, avar_y = p.avar[:0], p.avar
    return np.concatenate([p.dvar, bvar]), np.concatenate([avar_y, p.ivar])


class _PhaseB:
    """The equations of phase B: the differential and algebraic rows, and the constraint rows
    differentiated once, dg/dt = g_t + g_y y' = 0 (g_t by a forward difference in t, g_y the
    constraint rows of dF/dy), in the unknowns u = [y' of ``ypcols``, y of ``ycols``]."""

    def __init__(self, p: _Problem, ypcols: np.ndarray, ycols: np.ndarray) -> None:
        self.p, self.ypcols, self.ycols = p, ypcols, ycols
        self.nd = len(ypcols)
        self.is_c = np.zeros(p.n, dtype=bool)
        self.is_c[p.crow] = True
        self.dt = math.sqrt(UROUND) * max(1.0, abs(p.t))

    def residual(self, y: np.ndarray, yp: np.ndarray, jy: Any = None) -> np.ndarray:
        p = self.p
        f = p.res(p.t, y, yp)
        if len(p.crow):
            gt = (p.res(p.t + self.dt, y, yp)[p.crow] - f[p.crow]) / self.dt
            if jy is None:
                jy = p.jacs(y, yp)[0]
            f[p.crow] = gt + jy[p.crow] @ yp
        return f

    def matrix(self, jy: Any, jyp: Any) -> Any:
        """d(residual)/du, the constraint rows' derivative taken as linear in y' and independent of y
        (quasi-Newton there)."""
        ypcols, ycols, is_c = self.ypcols, self.ycols, self.is_c
        if self.p.dense:
            mat = np.empty((self.p.n, len(ypcols) + len(ycols)))
            mat[:, :self.nd] = np.where(is_c[:, None], jy[:, ypcols], jyp[:, ypcols])
            mat[:, self.nd:] = jy[:, ycols]
            mat[is_c, self.nd:] = 0.0
            return mat
        pc, pn = sp.diags(is_c.astype(float)), sp.diags((~is_c).astype(float))
        return sp.hstack([pn @ jyp[:, ypcols] + pc @ jy[:, ypcols], pn @ jy[:, ycols]], format="csc")

    def moved(self, y: np.ndarray, yp: np.ndarray, du: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
        y2, yp2 = y.copy(), yp.copy()
        yp2[self.ypcols] += lam * du[:self.nd]
        y2[self.ycols] += lam * du[self.nd:]
        return y2, yp2

    def norm(self, du: np.ndarray, y: np.ndarray, yp: np.ndarray) -> float:
        """The weighted RMS norm of an update du of the unknowns (the weights at y, y')."""
        p = self.p
        wy, wyp = p.weights(y, self.ycols), p.weights(yp, self.ypcols)
        return math.sqrt((np.sum((du[:self.nd] * wyp) ** 2) + np.sum((du[self.nd:] * wy) ** 2))
                         / max(len(du), 1))


def _phase_b(p: _Problem, y: np.ndarray, yp: np.ndarray, ypcols: np.ndarray, ycols: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Phase B by damped Newton (the step halved until the residual's max-norm decreases). Converged
    when the update is below UPDATE_TOL in the weights (or at the rounding level of the values), when
    the residual is roundoff of each row's own terms, or when the update has stopped shrinking while it
    is below WEIGHTED_TOL: a start that close to the solution is as good as the run's tolerances
    can tell (rounding in a least-squares step can keep a strict test from ever being met)."""
    b = _PhaseB(p, ypcols, ycols)
    jy, jyp = p.jacs(y, yp)
    f = b.residual(y, yp, jy)
    if not np.all(np.isfinite(f)):
        raise InitError(f"t = {p.t:.6g}: residual is not finite at the initial values")
    last = math.inf
    for _ in range(MAX_ITERS):
        f0 = _max_norm(f)
        if f0 == 0.0:
            return y, yp  # consistent as given (a model at rest): no Newton step to take
        du = _newton_step(p, b.matrix(jy, jyp), f)
        lam = 1.0
        for _ in range(12):
            y_try, yp_try = b.moved(y, yp, du, lam)
            f_try = b.residual(y_try, yp_try)
            if np.all(np.isfinite(f_try)) and (_max_norm(f_try) <= (1 - 1e-4 * lam) * f0):
                break
            lam *= 0.5
        y, yp, f = y_try, yp_try, f_try
        p.rec.iterations += 1
        upd = lam * b.norm(du, y, yp)
        if _solved(p, b, f, f0, upd, y, yp, jy, jyp) or (upd <= WEIGHTED_TOL and upd >= 0.5 * last):
            return y, yp
        last = upd
        jy, jyp = p.jacs(y, yp)
    if last <= WEIGHTED_TOL:
        return y, yp
    worst = int(np.argmax(np.abs(f)))
    raise InitError(f"t = {p.t:.6g}: consistent initialisation did not converge in {MAX_ITERS} Newton iterations; "
                    f"largest residual {abs(f[worst]):.3g} in equation {worst}, last update {last:.3g} in the "
                    "error weights")


def _max_norm(f: np.ndarray) -> float:
    return float(np.max(np.abs(f))) if len(f) else 0.0


def _newton_step(p: _Problem, mat: Any, f: np.ndarray) -> np.ndarray:
    """The Newton step -mat^+ f: least squares (dense), so that a DAE whose classification leaves the
    matrix singular (algebraic relations hidden in combinations of rows, a singular mass matrix) still
    gets a minimum-norm step."""
    try:
        du = _lin_solve(mat, -f, least_squares=True)
    except (RuntimeError, np.linalg.LinAlgError, ValueError) as exc:
        raise InitError(f"t = {p.t:.6g}: the initialisation matrix is singular ({exc}); for index 2 the constraint "
                        "rows must fix the index-2 variables through the differential equations") from exc
    if not np.all(np.isfinite(du)):
        raise InitError(f"t = {p.t:.6g}: the initialisation matrix is singular")
    return du


def _solved(p: _Problem, b: _PhaseB, f: np.ndarray, f0: float, upd: float, y: np.ndarray, yp: np.ndarray,
            jy: Any, jyp: Any) -> bool:
    """Phase B's strict tests (see :func:`_phase_b`)."""
    # an update at the rounding level of the values cannot shrink further (rtol < ~1e-7 puts
    # UPDATE_TOL below it for large values)
    wy, wyp = p.weights(y, b.ycols), p.weights(yp, b.ypcols)
    floor = 10.0 * UROUND * math.sqrt((np.sum((yp[b.ypcols] * wyp) ** 2) + np.sum((y[b.ycols] * wy) ** 2))
                                      / max(len(b.ypcols) + len(b.ycols), 1))
    if upd <= max(UPDATE_TOL, floor) or _max_norm(f) == 0.0:
        return True
    # a residual at roundoff of each row's own terms is solved, even if a least-squares step along a
    # near-null direction keeps the update from shrinking; per row, so that rows of tiny units (m^3/s
    # beside Pa) are judged on their own scale
    terms = abs(jy) @ np.abs(y) + abs(jyp) @ np.abs(yp)
    if np.all(np.abs(f) <= 1e3 * UROUND * terms):
        return True
    # no progress is possible any more (the line search could not lower the residual) and what is left
    # is roundoff of the largest terms of the system
    return _max_norm(f) >= f0 and _max_norm(f) <= 1e3 * UROUND * float(np.max(terms, initial=0.0))


def _algebraic_derivatives(p: _Problem, y: np.ndarray, yp: np.ndarray) -> None:
    """y' of the algebraic variables from the differentiated algebraic rows, in place (a better first
    BDF predictor; y' of index-2 variables is left as given)."""
    if not (len(p.avar) and len(p.arow) == len(p.avar)):
        return
    try:
        dt = math.sqrt(UROUND) * max(1.0, abs(p.t))
        fa = p.res(p.t, y, yp)
        fat = (p.res(p.t + dt, y, yp)[p.arow] - fa[p.arow]) / dt
        jya = p.jacs(y, yp)[0][p.arow]
        rhs = -(fat + jya[:, p.dvar] @ yp[p.dvar] + jya[:, p.ivar] @ yp[p.ivar])
        ypa = _lin_solve(jya[:, p.avar], rhs)
        if np.all(np.isfinite(ypa)):
            yp[p.avar] = ypa
    except (RuntimeError, np.linalg.LinAlgError, ValueError):
        pass


def _record_changes(p: _Problem, y0: np.ndarray, yp0: np.ndarray, y: np.ndarray, yp: np.ndarray,
                    ycols: np.ndarray) -> None:
    """The record's ``projected`` and ``changes``, largest weighted change first."""
    rec, names = p.rec, p.names

    def diff(old: np.ndarray, new: np.ndarray, idx: np.ndarray, what: str) -> list[Change]:
        idx = np.asarray(idx, dtype=np.int64)
        o, w = old[idx], new[idx]
        moved = idx[np.abs(w - o) > 1e-12 * np.maximum(np.maximum(np.abs(o), np.abs(w)), 1e-300) + 1e-300]
        return [Change(names[i], what, float(old[i]), float(new[i])) for i in moved.tolist()]

    # (identity, not a comparison of floats: whether anything was changed at all)
    if not (np.array_equal(y, y0) and np.array_equal(yp, yp0)):
        rec.projected = diff(y0, y, p.dvar, "y")
        rec.changes = rec.projected + diff(y0, y, ycols, "y") + diff(yp0, yp, p.dvar, "y'")
    if len(rec.changes) > 1:
        w_all = p.weights(y)
        pos = {nm: i for i, nm in enumerate(names)}
        rec.changes.sort(key=lambda c: -abs(c.delta) * w_all[pos[c.name]])


UROUND = float(np.finfo(float).eps)


#: the structural diagnosis of a failed run looks at DAEs up to this size (a matching of the pattern;
#: beyond, the failure message goes without it)
DIAGNOSE_MAX_N = 20_000


def index_diagnosis(dae: Any) -> str:
    """A sentence for a failed run's message when the DAE's Jacobian pattern has a structural index above
    two (Pryce's Sigma-method, :mod:`bondflow.structural_index`): the index, the equations that must be
    differentiated twice or more and the variables in them, and what to do; else "".

    The solver integrates index two at most, and a DAE of index three (a position-level constraint on
    differential variables) fails by its Newton iteration not converging, near the start, whose message
    alone points at the variables where the step failed. The pattern is the DAE's: its fixed
    ``coo_patterns`` (a compiled model, the difference quotients' detected or declared one), else the
    stored entries of its ``jacobians`` at (t0, y0, y0'). The index is that of the pattern for generic
    values, so the sentence says "structural".
    """
    try:
        n = int(dae.n)
        if n > DIAGNOSE_MAX_N:
            return ""
        from bondflow.structural_index import structural_index

        patterns = fast_paths(dae).coo_patterns
        if patterns is None:
            dq = getattr(dae, "differences", None)
            patterns = dq.coo_patterns if dq is not None else None
        if patterns is not None:
            jy, jyp = patterns()
        else:
            a, b = (sp.coo_matrix(m) for m in dae.jacobians(float(dae.t0), np.asarray(dae.y0, dtype=float),
                                                              np.asarray(dae.yp0, dtype=float)))
            jy, jyp = (a.row, a.col), (b.row, b.col)
        sigma = structural_index(n, jy, jyp)
    except Exception:  # noqa: BLE001 - a diagnosis must not hide the failure it comments on
        return ""
    if sigma is None or sigma.index <= 2:
        return ""
    eqs = sigma.equations_differentiated(sigma.index - 1)
    names = list(getattr(dae, "names", [f"y{i}" for i in range(n)]))
    ry = np.asarray(jy[0], dtype=np.int64)
    cy = np.asarray(jy[1], dtype=np.int64)
    in_eqs = sorted(set(cy[np.isin(ry, eqs)].tolist()))
    shown = ", ".join(str(int(i)) for i in eqs[:8]) + (" ..." if len(eqs) > 8 else "")
    variables = ", ".join(names[j] for j in in_eqs[:8]) + (" ..." if len(in_eqs) > 8 else "")
    times = "twice" if sigma.index == 3 else f"{sigma.index - 1} times"
    return (f"; index {sigma.index}: write the constraint at velocity level (the DAE's Jacobian pattern has "
            f"structural index {sigma.index} by Pryce's Sigma-method: equation{'s' if len(eqs) > 1 else ''} "
            f"{shown}, in {variables}, must be differentiated {times}, and the solver takes index two at most; "
            f"the velocity form is the constraint's time derivative, e.g. x u + y v = 0 for x^2 + y^2 = 1; "
            f"docs/own-dae.md, 'The index boundary')")
