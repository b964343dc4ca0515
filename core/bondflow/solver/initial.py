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

from .options import per_variable
from .differences import complete
from .linear import DENSE_MAX_N

#: Newton iterations allowed in each phase (IDA's ``maxnit`` is 4 per Jacobian,
#: up to 10 Jacobians; one full Newton with line search needs fewer).
MAX_ITERS = 30
#: Converged when the weighted RMS update is below this (IDA uses
#: 0.33 * 0.01 in its own norm; we ask for more, as the start sets the BDF history).
UPDATE_TOL = 1e-9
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
            return sla.lstsq(ad, b, check_finite=False)[0]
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

def consistent_init(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, *,
                    rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8
                    ) -> tuple[np.ndarray, np.ndarray, InitRecord]:
    """Consistent (y, y') near the given ones at time t [s].

    ``y``, ``yp``: arrays (n,), not modified. ``rtol``/``atol``: the error
    weights (scalar or (n,)) used to measure changes and convergence.
    Returns (y, yp, record). Raises :class:`InitError` when a phase fails. A DAE with only a
    residual gets difference-quotient Jacobians (:func:`bondflow.solver.differences.complete`;
    their residual evaluations count in ``record.nre``).
    """
    given, dae = dae, complete(dae, atol, rtol)
    dq = getattr(dae, "differences", None) if dae is not given else None
    n = dae.n
    y = np.array(y, dtype=float)
    yp = np.array(yp, dtype=float)
    kinds = np.asarray(dae.kinds)
    eqk = np.asarray(dae.eq_kinds)
    names = list(dae.names)
    rtol_a = per_variable(rtol, n)
    atol_a = per_variable(atol, n)
    rec = InitRecord(t=float(t))
    y_start, yp_start = y.copy(), yp.copy()

    dvar = np.flatnonzero(kinds == DIFFERENTIAL)
    avar = np.flatnonzero(kinds == ALGEBRAIC)
    ivar = np.flatnonzero(kinds == INDEX2)
    crow = np.flatnonzero(eqk == CONSTRAINT)
    arow = np.flatnonzero(eqk == ALGEBRAIC)
    if len(dvar) + len(avar) + len(ivar) != n:
        raise InitError(f"kinds must be DIFFERENTIAL, ALGEBRAIC or INDEX2 for every variable; got {sorted(set(kinds.tolist()))}")

    def weights(v: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        if idx is None:
            return 1.0 / (rtol_a * np.abs(v) + atol_a)
        return 1.0 / (rtol_a[idx] * np.abs(v[idx]) + atol_a[idx])

    def res(tt: float, yy: np.ndarray, yyp: np.ndarray) -> np.ndarray:
        rec.nre += 1
        return np.asarray(dae.residual(tt, yy, yyp), dtype=float)

    # small systems work on dense arrays throughout (a scipy.sparse conversion, slice or product
    # costs 20-100 us at any size: a re-initialisation after an event took ~5 ms at n = 9)
    dense = n <= DENSE_MAX_N

    dense_jacobians = fast_paths(dae).jacobians_dense if dense else None

    def jacs(yy: np.ndarray, yyp: np.ndarray) -> tuple[Any, Any]:
        rec.nje += 1
        if dense_jacobians is not None:
            return dense_jacobians(t, yy, yyp)
        jy, jyp = dae.jacobians(t, yy, yyp)
        if dense:
            return _array(jy), _array(jyp)
        return sp.csc_matrix(jy), sp.csc_matrix(jyp)

    # ---- phase A: project the differential variables onto g = 0, F_alg = 0 ----
    rows = np.concatenate([arow, crow])
    if len(crow):
        # index-2 variables move freely too: in a bond graph they appear in junction balances
        cols_d, cols_a = dvar, np.concatenate([avar, ivar])
        for it in range(MAX_ITERS):
            r = res(t, y, yp)[rows]
            if not np.all(np.isfinite(r)):
                raise InitError(f"t = {t:.6g}: residual is not finite at the initial values (rows {rows[~np.isfinite(r)][:5].tolist()})")
            if np.max(np.abs(r), initial=0.0) <= 100 * UROUND * (1.0 + np.max(np.abs(y))):
                # satisfied to roundoff (the update test can be too strict when atol is tiny), or
                # consistent as given: the minimum-norm step would be roundoff
                break
            jy, _ = jacs(y, yp)
            jr = jy[rows]
            jd = jr[:, cols_d]
            ja = jr[:, cols_a]
            wd = weights(y, cols_d)
            wa = weights(y, cols_a)
            nd, na = len(cols_d), len(cols_a)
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
                raise InitError(f"t = {t:.6g}: projection onto the constraints failed ({exc}); "
                                "the constraint rows may be dependent or not involve differential variables") from exc
            y[cols_d] += dyd
            y[cols_a] += dya
            rec.iterations += 1
            upd = math.sqrt((np.sum((dyd * wd) ** 2) + np.sum((dya * weights(y, cols_a)) ** 2)) / max(nd + na, 1))
            if upd <= UPDATE_TOL:
                break
        else:
            raise InitError(f"t = {t:.6g}: projection onto the constraints did not converge in {MAX_ITERS} iterations")

    # ---- phase B: y' of differential, y of algebraic and index-2 variables ----
    # Algebraic variables that appear in constraint rows (a compiled bond graph's
    # constraints pass through port variables) are fixed by phase A: their y'
    # is an unknown of the differentiated constraints, like y' of the
    # differential variables.
    if len(crow):
        # the stored entries, as the pattern (a partial derivative that happens to be 0 here counts):
        # a compiled model's fixed pattern, else those of a Jacobian made here
        in_con = np.zeros(n, dtype=bool)
        patterns = fast_paths(dae).coo_patterns
        if patterns is not None:
            ry, cy = patterns()[0]
            in_con[cy[np.isin(ry, crow)]] = True
        else:
            rec.nje += 1
            in_con[sp.csr_matrix(dae.jacobians(t, y, yp)[0])[crow].indices] = True
        bvar = avar[in_con[avar]]
        avar_y = avar[~in_con[avar]]
    else:
        bvar, avar_y = avar[:0], avar
    ypcols = np.concatenate([dvar, bvar])
    ycols = np.concatenate([avar_y, ivar])
    nd, ny = len(ypcols), len(ycols)
    is_c = np.zeros(n, dtype=bool)
    is_c[crow] = True
    if n > DENSE_MAX_N:  # (the sparse assembly below; ~0.2 ms to build at any size)
        pc = sp.diags(is_c.astype(float))
        pn = sp.diags((~is_c).astype(float))
    dt = math.sqrt(UROUND) * max(1.0, abs(t))

    def resid_b(yy: np.ndarray, yyp: np.ndarray, jy: sp.csc_matrix | None) -> np.ndarray:
        f = res(t, yy, yyp)
        if len(crow):
            gt = (res(t + dt, yy, yyp)[crow] - f[crow]) / dt
            if jy is None:
                jy = jacs(yy, yyp)[0]
            f[crow] = gt + jy[crow] @ yyp
        return f

    def scaled_norm(f: np.ndarray) -> float:
        return float(np.max(np.abs(f))) if len(f) else 0.0

    jy, jyp = jacs(y, yp)
    f = resid_b(y, yp, jy)
    if not np.all(np.isfinite(f)):
        raise InitError(f"t = {t:.6g}: residual is not finite at the initial values")
    for it in range(MAX_ITERS):
        if scaled_norm(f) == 0.0:
            break  # consistent as given (a model at rest): no Newton step to take
        # unknowns u = [y'_d, y_(a, i2)]; the constraint rows' derivative is
        # linear in y' and taken as independent of y (quasi-Newton there).
        if dense:
            mat = np.empty((n, nd + ny))
            mat[:, :nd] = np.where(is_c[:, None], jy[:, ypcols], jyp[:, ypcols])
            mat[:, nd:] = jy[:, ycols]
            mat[is_c, nd:] = 0.0
        else:
            m_d = pn @ jyp[:, ypcols] + pc @ jy[:, ypcols]
            m_y = pn @ jy[:, ycols]
            mat = sp.hstack([m_d, m_y], format="csc")
        try:
            # dense: least squares, so a DAE whose classification leaves the
            # matrix singular (algebraic relations hidden in combinations of
            # rows, e.g. a singular mass matrix) still gets a minimum-norm step
            du = _lin_solve(mat, -f, least_squares=True)
        except (RuntimeError, np.linalg.LinAlgError, ValueError) as exc:
            raise InitError(f"t = {t:.6g}: the initialisation matrix is singular ({exc}); for index 2 the constraint "
                            "rows must fix the index-2 variables through the differential equations") from exc
        if not np.all(np.isfinite(du)):
            raise InitError(f"t = {t:.6g}: the initialisation matrix is singular")
        # damped Newton: halve the step until the residual max-norm decreases
        f0 = scaled_norm(f)
        lam = 1.0
        for _ in range(12):
            y_try, yp_try = y.copy(), yp.copy()
            yp_try[ypcols] += lam * du[:nd]
            y_try[ycols] += lam * du[nd:]
            f_try = resid_b(y_try, yp_try, None)
            if np.all(np.isfinite(f_try)) and (scaled_norm(f_try) <= (1 - 1e-4 * lam) * f0 or f0 == 0):
                break
            lam *= 0.5
        y, yp, f = y_try, yp_try, f_try
        rec.iterations += 1
        wy = weights(y, ycols)
        wyp = weights(yp, ypcols)
        upd = lam * math.sqrt((np.sum((du[:nd] * wyp) ** 2) + np.sum((du[nd:] * wy) ** 2)) / max(nd + ny, 1))
        # an update at the rounding level of the values cannot shrink further (rtol < ~1e-7
        # puts UPDATE_TOL below it for large values)
        floor = 10.0 * UROUND * math.sqrt((np.sum((yp[ypcols] * wyp) ** 2) + np.sum((y[ycols] * wy) ** 2))
                                          / max(nd + ny, 1))
        if upd <= max(UPDATE_TOL, floor) or scaled_norm(f) == 0.0:
            break
        # a residual at roundoff of each row's own terms is solved, even if a least-squares step along a
        # near-null direction keeps the update from shrinking (a flexible mechanism: 3.5e-17); per row, so
        # that rows of tiny units (m^3/s beside Pa) are judged on their own scale
        terms = abs(jy) @ np.abs(y) + abs(jyp) @ np.abs(yp)
        if np.all(np.abs(f) <= 1e3 * UROUND * terms):
            break
        # no progress is possible any more (the line search could not lower the residual) and what is left
        # is roundoff of the largest terms of the system: solved
        if scaled_norm(f) >= f0 and scaled_norm(f) <= 1e3 * UROUND * float(np.max(terms, initial=0.0)):
            break
        jy, jyp = jacs(y, yp)
    else:
        worst = int(np.argmax(np.abs(f)))
        raise InitError(f"t = {t:.6g}: consistent initialisation did not converge in {MAX_ITERS} Newton iterations; "
                        f"largest residual {abs(f[worst]):.3g} in equation {worst}")
    # derivatives of algebraic variables from the differentiated algebraic
    # rows (a better first BDF predictor; y' of index-2 variables left as given)
    if len(avar) and len(arow) == len(avar):
        try:
            fa = res(t, y, yp)
            fat = (res(t + dt, y, yp)[arow] - fa[arow]) / dt
            jy, _ = jacs(y, yp)
            jya = jy[arow]
            ja = jya[:, avar]
            rhs = -(fat + jya[:, dvar] @ yp[dvar] + jya[:, ivar] @ yp[ivar])
            ypa = _lin_solve(ja, rhs)
            if np.all(np.isfinite(ypa)):
                yp[avar] = ypa
        except (RuntimeError, np.linalg.LinAlgError, ValueError):
            pass

    fin = res(t, y, yp)
    rec.residual = float(np.max(np.abs(fin))) if n else 0.0
    rec.nre += dq.nre if dq is not None else 0

    def diff(old: np.ndarray, new: np.ndarray, idx: np.ndarray, what: str) -> list[Change]:
        idx = np.asarray(idx, dtype=np.int64)
        o, w = old[idx], new[idx]
        moved = idx[np.abs(w - o) > 1e-12 * np.maximum(np.maximum(np.abs(o), np.abs(w)), 1e-300) + 1e-300]
        return [Change(names[i], what, float(old[i]), float(new[i])) for i in moved.tolist()]

    if not (np.array_equal(y, y_start) and np.array_equal(yp, yp_start)):
        rec.projected = diff(y_start, y, dvar, "y")
        rec.changes = rec.projected + diff(y_start, y, ycols, "y") + diff(yp_start, yp, dvar, "y'")
    if len(rec.changes) > 1:
        w_all = weights(y)
        pos = {nm: i for i, nm in enumerate(names)}
        rec.changes.sort(key=lambda c: -abs(c.delta) * w_all[pos[c.name]])
    return y, yp, rec


UROUND = float(np.finfo(float).eps)
