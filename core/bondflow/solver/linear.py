"""The linear algebra of the Newton iteration: LU of the iteration matrix.

Dense (LAPACK getrf/getrs) for small systems, sparse (SuperLU) for large,
chosen by the number of unknowns.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.linalg.lapack import dgetrf as _getrf, dgetrs as _getrs
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Default bound between dense and sparse LU, number of unknowns (bondflow:
#: below this a dense LAPACK factorisation is faster than SuperLU).
DENSE_MAX_N = 150


class LinearSolver:
    """LU of the iteration matrix, dense (LAPACK getrf) or sparse (SuperLU)."""

    def __init__(self, n: int, kind: str) -> None:
        if kind == "auto":
            kind = "dense" if n <= DENSE_MAX_N else "sparse"
        if kind not in ("dense", "sparse"):
            raise ValueError(f"linear_solver must be 'auto', 'dense' or 'sparse', got {kind!r}")
        self.kind = kind
        self._lu: Any = None

    def factor(self, mat: sp.spmatrix | np.ndarray, owned: bool = False) -> bool:
        """Factor ``mat`` (n, n); False when it is singular. ``owned``: a
        dense ``mat`` is the caller's scratch and may be overwritten (no copy
        when it is Fortran-ordered float64)."""
        if self.kind == "dense":
            if sp.issparse(mat):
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
        try:
            self._lu = spla.splu(sp.csc_matrix(mat))
        except RuntimeError:  # "Factor is exactly singular"
            self._lu = None
            return False
        return True

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.kind == "dense":
            x, _ = _getrs(self._lu[0], self._lu[1], b)
            return x
        return self._lu.solve(b)
