"""Checks any hand-written DAE can run on itself: residual at the initial
values, analytic Jacobians against finite differences, fixed sparsity
pattern. Used by testset/tests (a plugin author has the same finite-difference
check in the core's contract kit, :func:`bondflow.testing.jacobian_error`)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from bondflow.dae import DAE


def fd_jacobians(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, rel: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference (dF/dy, dF/dy'), dense (n, n); step rel*max(1, |y_j|)."""
    n = dae.n
    jy = np.zeros((n, n))
    jyp = np.zeros((n, n))
    for j in range(n):
        for v, out in ((y, jy), (yp, jyp)):
            h = rel * max(1.0, abs(v[j]))
            vp = v.copy()
            vm = v.copy()
            vp[j] += h
            vm[j] -= h
            if v is y:
                fp, fm = dae.residual(t, vp, yp), dae.residual(t, vm, yp)
            else:
                fp, fm = dae.residual(t, y, vp), dae.residual(t, y, vm)
            out[:, j] = (fp - fm) / (2 * h)
    return jy, jyp


def jacobian_error(dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, rel: float = 1e-6) -> float:
    """Largest |analytic - finite difference| over both Jacobians, each entry
    scaled by 1 + the largest |entry| of its row in either Jacobian (the
    rounding error of a difference quotient grows with the row's scale):
    small (~1e-6 or less) when they agree."""
    ajy, ajyp = dae.jacobians(t, y, yp)
    fjy, fjyp = fd_jacobians(dae, t, y, yp, rel)
    for a in (ajy, ajyp):
        if not sp.isspmatrix_csc(a) and not isinstance(a, sp.csc_array):
            raise TypeError(f"jacobians must return CSC matrices, got {type(a).__name__}")
    ady, adyp = ajy.toarray(), ajyp.toarray()
    rowscale = 1.0 + np.maximum(np.abs(ady).max(axis=1), np.abs(adyp).max(axis=1))[:, None]
    return float(max(np.max(np.abs(ady - fjy) / rowscale), np.max(np.abs(adyp - fjyp) / rowscale)))


def pattern(m: sp.spmatrix) -> tuple[np.ndarray, np.ndarray]:
    """(indptr, indices) of a CSC matrix: equal patterns give equal arrays."""
    m = m.tocsc()
    return m.indptr.copy(), m.indices.copy()


def same_pattern(a: sp.spmatrix, b: sp.spmatrix) -> bool:
    """True when two CSC matrices store exactly the same (row, col) entries."""
    pa, pb = pattern(a), pattern(b)
    return bool(np.array_equal(pa[0], pb[0]) and np.array_equal(pa[1], pb[1]))


def pattern_covers(a: sp.spmatrix, dense: np.ndarray, tol: float = 1e-8) -> bool:
    """True when every entry of ``dense`` larger than tol lies in a's pattern."""
    mask = np.zeros(dense.shape, dtype=bool)
    coo = a.tocoo()
    mask[coo.row, coo.col] = True
    return bool(np.all(mask | (np.abs(dense) <= tol)))
