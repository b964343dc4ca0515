"""The structural index of F(t, y, y') = 0 from its Jacobian patterns: Pryce's Sigma-method.

Pryce, "A simple structural analysis method for DAEs", BIT 41 (2001): with sigma_ij the order to which
variable j appears in equation i (here 1 where dF_i/dy'_j is in the pattern, 0 where only dF_i/dy_j is,
-inf where neither), a transversal T of largest total sigma gives the offsets, the smallest c_i >= 0
and d_j with d_j - c_i >= sigma_ij for all (i, j) and equality on T, found by the fixed-point
iteration d_j = max_i (sigma_ij + c_i), c_i = d_T(i) - sigma_iT(i) from c = 0. Equation i must be
differentiated c_i times (the counts agree with Pantelides' algorithm, SIAM J. Sci. Stat. Comput. 9,
1988, where both apply); the structural index is max c_i, plus 1 if some variable has d_j = 0 (it
appears only undifferentiated, like a Lagrange multiplier). A position-level constraint g(x) = 0 on
the positions x of a mechanism written in first-order form (x' = v, M v' = f - G^T lambda) has
c = 2 and index 3; its velocity form G v = 0 has c = 1 and index 2.

A neutral module: the compiler's structural analysis (:mod:`bondflow.compile.structure`) and the
solver's diagnosis of a failing hand-written DAE (:mod:`bondflow.solver.initial`) both use it. The
index it finds is that of the pattern, for generic values of the nonzero entries: an upper bound of
the differentiation index where the method succeeds (Pryce 2001, section 4), and the method can fail
(a structurally singular pattern) or miss cancellations that the numbers make.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import min_weight_full_bipartite_matching


@dataclass(frozen=True)
class SigmaResult:
    """``index`` (structural), ``c`` (n,) the equations' offsets (how often each is differentiated),
    ``d`` (n,) the variables' offsets, ``transversal`` (n,) the variable matched to each equation."""

    index: int
    c: np.ndarray
    d: np.ndarray
    transversal: np.ndarray

    def equations_differentiated(self, times: int) -> np.ndarray:
        """The equations that must be differentiated at least ``times`` times (indices)."""
        return np.flatnonzero(self.c >= times)


def structural_index(n: int, jy: tuple[np.ndarray, np.ndarray], jyp: tuple[np.ndarray, np.ndarray],
                     max_iterations: int | None = None) -> SigmaResult | None:
    """Pryce's structural analysis of the n x n DAE with the (rows, cols) patterns ``jy`` of dF/dy and
    ``jyp`` of dF/dy' (duplicates allowed). None where the pattern has no transversal (structurally
    singular) or the offsets do not settle (``max_iterations``, default 2 n + 10, a bound that a square
    pattern of orders 0 and 1 with a transversal never reaches in practice)."""
    if n == 0:
        return SigmaResult(0, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64))
    ry, cy = (np.asarray(a, dtype=np.int64) for a in jy)
    rp, cp = (np.asarray(a, dtype=np.int64) for a in jyp)
    # sigma of every entry of either pattern: 1 where y' appears, else 0 (one value per (i, j))
    keys = np.r_[ry * n + cy, rp * n + cp]
    orders = np.r_[np.zeros(len(ry), dtype=np.int64), np.ones(len(rp), dtype=np.int64)]
    uniq, inv = np.unique(keys, return_inverse=True)
    vals = np.zeros(len(uniq), dtype=np.int64)
    np.maximum.at(vals, inv, orders)
    rows_of, cols = uniq // n, uniq % n
    sig = sp.csr_matrix((2.0 - vals, (rows_of, cols)), shape=(n, n))  # weights 1 (order 1) or 2 (order 0)
    sig.sort_indices()
    # a transversal of largest total order: least total weight 2 - sigma (weights must be positive)
    try:
        _, match = min_weight_full_bipartite_matching(sig)
    except ValueError:  # no full matching: structurally singular
        return None
    match = np.asarray(match, dtype=np.int64)
    # sigma on the transversal: the order of (i, T(i))
    sig_t = vals[np.searchsorted(uniq, np.arange(n, dtype=np.int64) * n + match)]
    c = np.zeros(n, dtype=np.int64)
    limit = max_iterations if max_iterations is not None else 2 * n + 10
    for _ in range(limit):
        d = np.full(n, np.iinfo(np.int64).min, dtype=np.int64)
        np.maximum.at(d, cols, vals + c[rows_of])
        c_new = d[match] - sig_t
        if np.array_equal(c_new, c):
            index = int(c.max(initial=0)) + (1 if (d == 0).any() else 0)
            return SigmaResult(index, c, d, match)
        c = c_new
        if (c < 0).any():  # (cannot happen for a transversal of largest order; be safe)
            return None
    return None


__all__ = ["SigmaResult", "structural_index"]
