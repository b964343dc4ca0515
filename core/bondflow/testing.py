"""Checks for component and model authors (the contract-test kit).

``jacobian_error(dae, t, y, yp)`` compares a DAE's Jacobians with central
finite differences of its residual.
"""

from __future__ import annotations

import numpy as np


def finite_difference_jacobians(dae, t: float, y: np.ndarray, yp: np.ndarray, h: float = 1e-6
                                ) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference dF/dy and dF/dy' (dense, (n, n)); step h relative to |y| + 1."""
    n = dae.n
    jy, jyp = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        for target, arr in ((jy, y), (jyp, yp)):
            d = h * (1.0 + abs(arr[j]))
            up, dn = arr.copy(), arr.copy()
            up[j] += d
            dn[j] -= d
            if arr is y:
                target[:, j] = (dae.residual(t, up, yp) - dae.residual(t, dn, yp)) / (2 * d)
            else:
                target[:, j] = (dae.residual(t, y, up) - dae.residual(t, y, dn)) / (2 * d)
    return jy, jyp


def jacobian_error(dae, t: float, y: np.ndarray, yp: np.ndarray) -> float:
    """Largest absolute difference between the DAE's Jacobians and finite differences."""
    fy, fyp = finite_difference_jacobians(dae, t, y, yp)
    jy, jyp = dae.jacobians(t, y, yp)
    return float(max(np.abs(jy.toarray() - fy).max(initial=0.0), np.abs(jyp.toarray() - fyp).max(initial=0.0)))
