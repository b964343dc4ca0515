"""``dae.error_test``: the unknowns a model leaves out of the local error test (derived quantities)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL, DAEBase
from bondflow.solver import solve
from bondflow.solver.bdf import BDF

R = 100.0
T_END = 2.0


class CirclingPoint(DAEBase):
    """A point on a circle of radius R: x'' = -x, y'' = -y, and u = vx cos t + vy sin t, its velocity
    along the radius seen from a frame that turns with it: exactly 0 (x = R cos t, y = R sin t), and
    computed from velocities of size R. ``tested``: the mask given as ``error_test`` (None: all)."""

    def __init__(self, tested: np.ndarray | None = None) -> None:
        self.n = 5
        self.names = ["p.x", "p.y", "p.vx", "p.vy", "p.u"]
        self.units = ["m", "m", "m/s", "m/s", "m/s"]
        self.kinds = np.array([DIFFERENTIAL] * 4 + [ALGEBRAIC], dtype=np.int8)
        self.eq_kinds = self.kinds.copy()
        self.t0 = 0.0
        self.y0 = np.array([R, 0.0, 0.0, R, 0.0])
        self.yp0 = np.array([0.0, R, -R, 0.0, 0.0])
        self.error_test = tested
        self._jyp = sp.csc_matrix(np.diag([1.0, 1.0, 1.0, 1.0, 0.0]))

    def residual(self, t, y, yp):
        x, yy, vx, vy, u = y
        return np.array([yp[0] - vx, yp[1] - vy, yp[2] + x, yp[3] + yy, u - (vx * np.cos(t) + vy * np.sin(t))])

    def jacobians(self, t, y, yp):
        jy = sp.csc_matrix(np.array([[0, 0, -1, 0, 0], [0, 0, 0, -1, 0], [1, 0, 0, 0, 0], [0, 1, 0, 0, 0],
                                     [0, 0, -np.cos(t), -np.sin(t), 1]], dtype=float))
        return jy, self._jyp.copy()


def _run(tested):
    return solve(CirclingPoint(tested), T_END, rtol=1e-6, atol=1e-8, t_eval=[T_END])


def test_a_derived_unknown_left_out_of_the_error_test_does_not_hold_the_step():
    """u is 0 and so held to atol alone, while its error is that of velocities of size R: in the test
    it holds every step; left out, the states alone set the step, with fewer steps and the positions
    still within the tolerance's order of the exact circle."""
    everything = _run(None)
    without_u = _run(np.array([True, True, True, True, False]))
    assert everything.status == without_u.status == "success"
    assert without_u.stats["steps"] < everything.stats["steps"] / 2
    exact = R * np.array([np.cos(T_END), np.sin(T_END)])
    assert np.max(np.abs(without_u.y[-1][:2] - exact)) < 1e-3 * R


def test_a_mask_of_every_unknown_runs_as_none():
    a, b = _run(None), _run(np.ones(5, dtype=bool))
    assert a.stats["steps"] == b.stats["steps"]
    np.testing.assert_array_equal(a.y[-1], b.y[-1])


def test_a_mask_of_the_wrong_size_is_an_error_naming_its_shape():
    dae = CirclingPoint(np.ones(4, dtype=bool))
    with pytest.raises(ValueError, match=r"error_test must be a mask of the 5 unknowns, got shape \(4,\)"):
        BDF(dae, 0.0, dae.y0, dae.yp0, 1.0)
