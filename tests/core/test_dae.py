"""DAEBase: the iteration matrix keeps one sparsity pattern, whatever the values."""

import numpy as np
import scipy.sparse as sp

from bondflow.dae import DAEBase


class Cancelling(DAEBase):
    """F = (y1' - y0 y1, y0 + y1 - 1): at y0 = c the (0, 1) entries of dF/dy and c dF/dy' cancel."""

    n = 2

    def jacobians(self, t, y, yp):
        jy = sp.csc_matrix(np.array([[-y[1], -y[0]], [1.0, 1.0]]))
        jyp = sp.csc_matrix(np.array([[0.0, 1.0], [0.0, 0.0]]))
        return jy, jyp


def test_iteration_matrix_pattern_is_fixed_when_entries_cancel():
    dae = Cancelling()
    a = dae.jacobian(0.0, np.array([2.0, 1.0]), np.zeros(2), 2.0)  # -y0 + c = 0
    b = dae.jacobian(0.0, np.array([3.0, 1.0]), np.zeros(2), 2.0)
    assert a.nnz == b.nnz == 4
    assert np.array_equal(a.indices, b.indices) and np.array_equal(a.indptr, b.indptr)
    assert a.toarray()[0, 1] == 0.0 and b.toarray()[0, 1] == -1.0
