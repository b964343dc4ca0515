"""The linear algebra of the Newton iteration: the iteration matrix assembled
dense for small systems (:class:`DenseIterationMatrix`) and its LU.

Dense (LAPACK getrf/getrs) for small systems, sparse for large, chosen by
the number of unknowns; a sparse matrix is factored as a band (LAPACK
gbtrf/gbtrs) when a reordering makes it narrow, else by SuperLU.
"""

from __future__ import annotations

from typing import Any
from collections.abc import Iterator

import numpy as np
from scipy.linalg.lapack import (dgbtrf as _gbtrf, dgbtrs as _gbtrs, dgetrf as _getrf, dgetrs as _getrs,
                                 dgttrf as _gttrf, dgttrs as _gttrs)
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from bondflow.dae import fast_paths
from bondflow.matching import maximum_matching

#: Default bound between dense and sparse LU, number of unknowns (bondflow:
#: below this a dense LAPACK factorisation is faster than SuperLU).
DENSE_MAX_N = 150
#: A sparse iteration matrix whose rows and columns, reordered by reverse
#: Cuthill-McKee, fit in a band of at most this many sub- plus
#: super-diagonals is factored by LAPACK's banded LU (gbtrf: O(n kl (kl + ku))
#: with partial pivoting) instead of SuperLU, whose column ordering and
#: supernode set-up dominate on chains (bondflow, measured on RC ladders: a
#: tridiagonal band factors and solves ~10x faster than through SuperLU).
BAND_MAX = 24


class DenseIterationMatrix:
    """dF/dy + c dF/dy' of a DAE as a dense Fortran-ordered, owned (n, n)
    array (LAPACK factors it in place), without scipy.sparse construction or
    ``toarray``, which cost more than the whole LU at small n.

    From the DAE's fast paths (:class:`bondflow.dae.FastPaths`): its ``iteration_matrix_dense`` (a
    compiled model scatters its kernels' values straight into an array), else its
    ``iteration_matrix_floats`` on lists of floats (:meth:`entries` prefers it), else its
    ``jacobians_dense``; else from the two CSC Jacobians of ``jacobians`` scattered by their patterns
    (kept while the patterns stay; the protocol's ``jacobian`` is their sum by definition). Used by
    the solver and by the benchmarks' IDA adapter, so that both assemble the same matrix at the same
    cost.
    """

    def __init__(self, dae: Any) -> None:
        self.dae = dae
        self.n = int(dae.n)
        fast = fast_paths(dae)
        #: the DAE's own dense assembly, or None
        self.own = fast.iteration_matrix_dense
        #: the DAE's assembly from lists of floats, or None
        self.on_floats = fast.iteration_matrix_floats
        #: the DAE's dense Jacobians, else its CSC ones
        self.jacobians = fast.jacobians_dense or dae.jacobians
        self._cache: tuple | None = None

    def __call__(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> np.ndarray:
        if self.own is not None:
            return self.own(t, y, yp, c)
        if self.on_floats is not None:
            return np.array(self.on_floats(t, y.tolist(), yp.tolist(), c)).reshape((self.n, self.n), order="F")
        jy, jyp = self.jacobians(t, y, yp)
        return self.scatter(jy, jyp, c)

    def entries(self, t: float, y: list[float], yp: list[float], c: float) -> list[float]:
        """The same matrix at y, yp given as lists of n floats, as its n * n entries column by
        column (a fresh list)."""
        if self.on_floats is not None:
            return self.on_floats(t, y, yp, c)
        return self(t, np.array(y), np.array(yp), c).ravel(order="F").tolist()

    def scatter(self, jy: Any, jyp: Any, c: float) -> np.ndarray:
        """jy + c jyp (CSC, or anything ``np.asarray`` takes) as a dense array."""
        n = self.n
        if type(jy) is np.ndarray and type(jyp) is np.ndarray:
            return np.add(jy, c * jyp, order="F")
        if type(jy) is sp.csc_matrix and type(jyp) is sp.csc_matrix:
            key = (jy.indptr.tobytes(), jy.indices.tobytes(), jyp.indptr.tobytes(), jyp.indices.tobytes())
            cache = self._cache
            if cache is None or cache[0] != key:
                def flat(m: sp.csc_matrix) -> np.ndarray:  # column-major position of every stored entry
                    cols = np.repeat(np.arange(n, dtype=np.int64), np.diff(m.indptr))
                    return cols * n + m.indices
                cache = self._cache = (key, np.concatenate([flat(jy), flat(jyp)]))
            # bincount sums duplicate entries, as toarray() does
            vals = np.concatenate((jy.data, c * jyp.data))
            return np.bincount(cache[1], weights=vals, minlength=n * n).reshape((n, n), order="F")
        a = jy.toarray(order="F") if sp.issparse(jy) else np.array(jy, dtype=float, order="F")
        a += c * (jyp.toarray() if sp.issparse(jyp) else np.asarray(jyp, dtype=float))
        return a


class LinearSolver:
    """LU of the iteration matrix: dense (LAPACK getrf), or sparse, as a band
    (LAPACK gbtrf after a reverse Cuthill-McKee reordering) when the pattern
    allows it, else SuperLU.

    ``kind``: "dense" or "sparse" (what the caller assembles); ``method``:
    "dense", "banded" or "superlu" (what factors it; a sparse solver decides at
    its first matrix and again whenever the pattern leaves the band).
    """

    def __init__(self, n: int, kind: str) -> None:
        if kind == "auto":
            kind = "dense" if n <= DENSE_MAX_N else "sparse"
        if kind not in ("dense", "sparse"):
            raise ValueError(f"linear_solver must be 'auto', 'dense' or 'sparse', got {kind!r}")
        self.kind = kind
        self.method = "dense" if kind == "dense" else ""
        self._lu: Any = None
        # banded plan: row and column orders, sub- and super-diagonals, and for the pattern last seen
        # (its CSC indptr and indices) where each stored entry goes in the band storage
        self._rows: np.ndarray | None = None
        self._cols: np.ndarray | None = None
        self._rinv: np.ndarray | None = None  # position of each row / column in the band order
        self._cinv: np.ndarray | None = None
        self._kl = self._ku = 0
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None
        self._where: np.ndarray | None = None

    def factor(self, mat: sp.spmatrix | np.ndarray, owned: bool = False) -> bool:
        """Factor ``mat`` (n, n); False when it is singular. ``owned``: a
        dense ``mat`` is the caller's scratch and may be overwritten (no copy
        when it is Fortran-ordered float64)."""
        if self.kind == "dense":
            if type(mat) is np.ndarray and owned:
                a = mat
            elif sp.issparse(mat):
                a = mat.toarray(order="F")
            elif owned:
                a = np.asarray(mat, dtype=float, order="F")
            else:
                a = np.array(mat, dtype=float, order="F")
            # LAPACK getrf/getrs directly: scipy.linalg.lu_factor/lu_solve add
            # ~20 us of argument checking per call, more than the work at small n
            lu, piv, info = _getrf(a, overwrite_a=True)
            if info != 0 or not np.isfinite(lu.diagonal()).all():
                # info > 0: an exactly zero pivot (index-2 matrices have a
                # condition ~ 1/h^2, so nothing is judged by size here)
                self._lu = None
                return False
            self._lu = (lu, piv)
            return True
        csc = sp.csc_matrix(mat)
        if self.method != "superlu":
            if self._rows is None:
                self._plan(csc)
            if self._rows is not None and self._locate(csc):
                return self._factor_band(csc.data)
        try:
            self._lu = spla.splu(csc)
        except RuntimeError:  # "Factor is exactly singular"
            self._lu = None
            return False
        return True

    def _plan(self, csc: sp.csc_matrix) -> None:
        """Choose banded or SuperLU for this pattern: pair each column with a row holding an entry (a
        DAE's equations and unknowns come in no common order): as given when the diagonal is full, by
        each column's largest entry when those rows differ, else by a perfect matching; order
        rows and columns by reverse Cuthill-McKee on each paired pattern, and keep the narrowest band,
        if it is at most :data:`BAND_MAX` wide."""
        n = csc.shape[0]
        self._rows = None
        self.method = "superlu"
        if n < 3:
            return  # (a sparse solver forced on a tiny system)
        coo, csr = csc.tocoo(), csc.tocsr()
        # the pattern with ones: reverse_cuthill_mckee(symmetric_mode=False) orders A + A^T, in which
        # entries of opposite sign cancel (a bond graph's junction rows are +-1) and their edges are lost
        ones = sp.csr_matrix((np.ones(csr.nnz), csr.indices, csr.indptr), shape=csr.shape)
        best = None
        for match in _pairings(csc, coo):
            cols = reverse_cuthill_mckee(ones[match], symmetric_mode=False).astype(np.int64)
            rows = match[cols]
            rinv, cinv = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
            rinv[rows] = cinv[cols] = np.arange(n)
            d = rinv[coo.row] - cinv[coo.col]
            kl, ku = (max(int(d.max()), 0), max(int(-d.min()), 0)) if len(d) else (0, 0)
            if best is None or kl + ku < best[0] + best[1]:
                best = (kl, ku, rows, cols, rinv, cinv)
            if kl + ku <= 2:
                break  # tridiagonal: no pairing does better
        if best is not None and best[0] + best[1] <= BAND_MAX:
            self._kl, self._ku, self._rows, self._cols, self._rinv, self._cinv = best
            self._pattern = None
            self.method = "banded"

    def _locate(self, csc: sp.csc_matrix) -> bool:
        """Where the stored entries go in the band storage (cached while the pattern stays); False when
        an entry falls outside the band (the solver then plans again at the next matrix)."""
        pat = self._pattern
        if pat is not None and pat[0].shape == csc.indptr.shape and pat[1].shape == csc.indices.shape \
                and np.array_equal(pat[1], csc.indices) and np.array_equal(pat[0], csc.indptr):
            return True
        n, kl, ku = len(self._rows), self._kl, self._ku
        col = np.repeat(np.arange(n), np.diff(csc.indptr))
        i, j = self._rinv[csc.indices], self._cinv[col]
        d = i - j
        if len(d) and (d.max() > kl or -d.min() > ku):
            self._rows = None
            self.method = ""
            return False
        if kl <= 1 and ku <= 1:  # one buffer [sub-diagonal (n-1) | diagonal (n) | super-diagonal (n-1)]
            self._where = np.where(d > 0, j, np.where(d == 0, (n - 1) + i, (2 * n - 1) + i))
        else:  # LAPACK band storage (2 kl + ku + 1, n), Fortran order: A[i, j] at [kl + ku + i - j, j]
            self._where = (kl + ku + d) + (2 * kl + ku + 1) * j
        self._pattern = (csc.indptr.copy(), csc.indices.copy())
        return True

    def _factor_band(self, data: np.ndarray) -> bool:
        kl, ku = self._kl, self._ku
        n = len(self._rows)
        if kl <= 1 and ku <= 1:  # tridiagonal: gttrf/gttrs, without gbtrs's BLAS call per column
            buf = np.zeros(3 * n - 2)
            buf[self._where] = data
            dl, d, du = buf[:n - 1], buf[n - 1:2 * n - 1], buf[2 * n - 1:]
            dl, d, du, du2, piv, info = _gttrf(dl, d, du, overwrite_dl=True, overwrite_d=True, overwrite_du=True)
            if info != 0 or not np.isfinite(d).all():
                self._lu = None
                return False
            self._lu = _TridiagonalLU(dl, d, du, du2, piv, self._rows, self._cols)
            return True
        ab = np.zeros((2 * kl + ku + 1, n), order="F")
        ab.ravel(order="F")[self._where] = data
        lu, piv, info = _gbtrf(ab, kl, ku, overwrite_ab=True)
        if info != 0 or not np.isfinite(lu[kl + ku]).all():
            self._lu = None
            return False
        self._lu = _BandLU(lu, piv, kl, ku, self._rows, self._cols)
        return True

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.kind == "dense":
            x, _ = _getrs(self._lu[0], self._lu[1], b)
            return x
        return self._lu.solve(b)


def _pairings(csc: sp.csc_matrix, coo: sp.coo_matrix) -> Iterator[np.ndarray]:
    """Candidate pairings of columns with rows (the row paired with each column), best guesses first:
    the given one when the diagonal is full, each column's largest entry when those rows differ, and
    only when neither exists a perfect matching (:func:`_matching`)."""
    n = csc.shape[0]
    found = False
    on = coo.row == coo.col
    if np.count_nonzero(np.bincount(coo.row[on], minlength=n)) == n:
        found = True
        yield np.arange(n)
    counts = np.diff(csc.indptr)
    if (counts > 0).all():
        size = np.abs(csc.data)
        col = np.repeat(np.arange(n), counts)
        top = size == np.maximum.reduceat(size, csc.indptr[:-1])[col]
        _, first = np.unique(col[top], return_index=True)
        largest = csc.indices[np.flatnonzero(top)[first]].astype(np.int64)
        if len(np.unique(largest)) == n:
            found = True
            yield largest
    if not found:
        match = _matching(csc)
        if match is not None:
            yield match


def _matching(csc: sp.csc_matrix) -> np.ndarray | None:
    """A perfect matching of the pattern's columns with rows (the row of each column), or None when there
    is none: the compiler's maximum matching (:func:`bondflow.matching.maximum_matching`, on the
    columns), not scipy's ``maximum_bipartite_matching``, whose Hopcroft-Karp search never marks dead ends
    and takes exponential time on chain-like patterns (scipy issue #26147), which banded DAE matrices are;
    it hung this module's tests on a permuted band of a few hundred unknowns."""
    row_of = maximum_matching(csc.indptr, csc.indices, csc.shape[0])
    return row_of if (row_of >= 0).all() else None


class _TridiagonalLU:
    """A tridiagonal LU of the reordered matrix A[rows][:, cols], solving A x = b in the original order."""

    __slots__ = ("dl", "d", "du", "du2", "piv", "rows", "cols")

    def __init__(self, dl: np.ndarray, d: np.ndarray, du: np.ndarray, du2: np.ndarray, piv: np.ndarray,
                 rows: np.ndarray, cols: np.ndarray) -> None:
        self.dl, self.d, self.du, self.du2, self.piv, self.rows, self.cols = dl, d, du, du2, piv, rows, cols

    def solve(self, b: np.ndarray) -> np.ndarray:
        y, _ = _gttrs(self.dl, self.d, self.du, self.du2, self.piv, b[self.rows], overwrite_b=True)
        x = np.empty_like(y)
        x[self.cols] = y
        return x


class _BandLU:
    """A banded LU of the reordered matrix A[rows][:, cols], solving A x = b in the original order
    (like SuperLU's ``solve``)."""

    __slots__ = ("lu", "piv", "kl", "ku", "rows", "cols")

    def __init__(self, lu: np.ndarray, piv: np.ndarray, kl: int, ku: int, rows: np.ndarray,
                 cols: np.ndarray) -> None:
        self.lu, self.piv, self.kl, self.ku, self.rows, self.cols = lu, piv, kl, ku, rows, cols

    def solve(self, b: np.ndarray) -> np.ndarray:
        y, _ = _gbtrs(self.lu, self.kl, self.ku, b[self.rows], self.piv, overwrite_b=True)
        x = np.empty_like(y)
        x[self.cols] = y
        return x
