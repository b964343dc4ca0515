"""Alias elimination: a union-find with signs.

Junction equalities and two-term balances (x + y = 0, x - y = 0) make
variables aliases of one another, x = s * y with s = +1 or -1. Each class of
aliases keeps one representative, which becomes one unknown of the DAE.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


class SignedUnionFind:
    """Classes of variables 0..n-1 where each member is ``sign * representative``."""

    def __init__(self, n: int):
        self.parent = list(range(n))
        self.sign = [1] * n  # sign relative to parent

    def grow(self, n: int) -> None:
        old = len(self.parent)
        self.parent.extend(range(old, n))
        self.sign.extend([1] * (n - old))

    def find(self, x: int) -> tuple[int, int]:
        """(representative, s) with x = s * representative."""
        parent, sign = self.parent, self.sign
        path = []
        while parent[x] != x:
            path.append(x)
            x = parent[x]
        root = x
        # compress: accumulate signs from the root down
        acc = 1
        for node in reversed(path):
            acc *= sign[node]
            sign[node] = acc
            parent[node] = root
        if path:
            return root, sign[path[0]]
        return root, 1

    def union(self, a: int, b: int, s: int = 1) -> bool:
        """Record a = s * b. Returns False (and records nothing) if that contradicts what is known."""
        ra, sa = self.find(a)
        rb, sb = self.find(b)
        if ra == rb:
            return sa == s * sb
        # a = sa ra, b = sb rb, a = s b  ->  ra = sa * s * sb * rb
        self.parent[ra] = rb
        self.sign[ra] = sa * s * sb
        return True

    def resolve(self) -> tuple[np.ndarray, np.ndarray]:
        """Arrays (rep, sign) for every variable, after full compression."""
        n = len(self.parent)
        rep = np.empty(n, dtype=np.int64)
        sgn = np.empty(n, dtype=np.int8)
        for x in range(n):
            r, s = self.find(x)
            rep[x] = r
            sgn[x] = s
        return rep, sgn


def eliminate(n_raw: int, pairs: tuple[np.ndarray, np.ndarray], rows: tuple[np.ndarray, np.ndarray, np.ndarray]
              ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """Join raw variables into unknowns.

    ``pairs`` (a, b): a = b (junction equalities). ``rows`` (row, raw, coeff):
    linear balances sum coeff * raw = 0. Equalities are joined by connected
    components; balances of two terms with equal weights become signed
    aliases; the others are kept.

    Returns (var, sign, kept, kept_rows): raw variable r is sign[r] * y[var[r]];
    ``kept`` = (row, var, coeff) of the remaining balances in unknowns, rows
    renumbered 0..; ``kept_rows[i]`` is the original row id of kept row i.
    """
    a, b = pairs
    g = sp.coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n_raw, n_raw))
    n_lab, label = connected_components(g, directed=False)
    r_row, r_raw, r_c = rows
    lab = label[r_raw]
    key = r_row.astype(np.int64) * n_lab + lab
    ukey, inv = np.unique(key, return_inverse=True)
    coeff = np.bincount(inv, weights=r_c, minlength=len(ukey))
    nz = coeff != 0
    t_row, t_lab, t_c = (ukey // n_lab)[nz], (ukey % n_lab)[nz], coeff[nz]
    # t_row is sorted (ukey is): its runs are the rows
    first = np.flatnonzero(np.r_[True, t_row[1:] != t_row[:-1]]) if len(t_row) else np.zeros(0, dtype=np.int64)
    row_ids, count = t_row[first], np.diff(np.r_[first, len(t_row)])
    uf = SignedUnionFind(n_lab)
    keep_mask = np.ones(len(row_ids), dtype=bool)
    for i in np.flatnonzero(count == 2):
        j = first[i]
        ca, cb = t_c[j], t_c[j + 1]
        if abs(ca) == abs(cb) and uf.union(int(t_lab[j]), int(t_lab[j + 1]), -int(np.sign(ca * cb))):
            keep_mask[i] = False
    # rows that lost every term still count (0 = 0 is a structural defect the analysis reports)
    n_rows = int(r_row.max()) + 1 if len(r_row) else 0
    present = np.bincount(r_row, minlength=n_rows) > 0
    present[row_ids] = False
    empty = np.flatnonzero(present)
    rep = np.arange(n_lab)
    sgn = np.ones(n_lab, dtype=np.int8)
    touched = np.flatnonzero(np.asarray(uf.parent) != np.arange(n_lab))
    for x in touched.tolist():
        r, s = uf.find(x)
        rep[x], sgn[x] = r, s
    # unknowns numbered by their representatives in increasing order
    is_rep = rep == np.arange(n_lab)
    var_of_lab = (np.cumsum(is_rep) - 1)[rep]
    var = var_of_lab[label]
    sign = sgn[label]
    kept_ids = np.concatenate([row_ids[keep_mask], empty])
    new_row = -np.ones(n_rows, dtype=np.int64)
    new_row[kept_ids] = np.arange(len(kept_ids))
    sel = new_row[t_row] >= 0
    kept = (new_row[t_row[sel]], var_of_lab[t_lab[sel]], t_c[sel] * sgn[t_lab[sel]])
    return var, sign, kept, kept_ids
