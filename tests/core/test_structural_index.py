"""Pryce's Sigma-method (bondflow.structural_index) on problems of known index, and the solver's and the
compiler's index-3 diagnosis."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.dae import CONSTRAINT, DIFFERENTIAL, INDEX2
from bondflow.solver import solve
from bondflow.structural_index import structural_index
from bondflow_testset.car_axis import CarAxis


def _pattern(dae):
    """(rows, cols) of dF/dy and dF/dy' at the DAE's start (stored entries)."""
    jy, jyp = dae.jacobians(dae.t0, dae.y0, dae.yp0)
    a, b = jy.tocoo(), jyp.tocoo()
    return (a.row, a.col), (b.row, b.col)


# the pendulum in first-order form: x' = u, y' = v, u' = -lambda x, v' = -lambda y - g and a constraint
PENDULUM_Y = ([0, 1, 2, 2, 3, 3], [2, 3, 4, 0, 4, 1])
PENDULUM_YP = ([0, 1, 2, 3], [0, 1, 2, 3])


@pytest.mark.parametrize("constraint,index,offsets", [
    (([4, 4], [0, 1]), 3, [1, 1, 0, 0, 2]),              # x^2 + y^2 = 1: position level
    (([4, 4, 4, 4], [0, 1, 2, 3]), 2, [0, 0, 0, 0, 1]),  # x u + y v = 0: velocity level
])
def test_pendulum_index_and_offsets(constraint, index, offsets):
    """The position-level pendulum has index 3, its constraint differentiated twice (c = 2); the velocity
    form has index 2, differentiated once; the multiplier has d = 0 (Pryce 2001's worked example, in
    first-order form)."""
    jy = (PENDULUM_Y[0] + constraint[0], PENDULUM_Y[1] + constraint[1])
    r = structural_index(5, jy, PENDULUM_YP)
    assert r.index == index and r.c.tolist() == offsets and r.d[4] == 0
    assert r.equations_differentiated(2).tolist() == ([4] if index == 3 else [])


def test_index_one_zero_and_singular_patterns():
    """Robertson's DAE: index 1; an ODE: index 0; an equation set with an unknown in no equation:
    structurally singular (None)."""
    full = (np.repeat(np.arange(3), 3), np.tile(np.arange(3), 3))
    assert structural_index(3, full, ([0, 1], [0, 1])).index == 1
    assert structural_index(2, ([0, 1], [1, 0]), ([0, 1], [0, 1])).index == 0
    assert structural_index(2, ([0, 1], [0, 0]), ([], [])) is None


@pytest.mark.parametrize("formulation", ["ggl", "velocity"])
def test_the_car_axis_index_two_forms_are_index_two(formulation):
    """The Test Set's car axis in bondflow's index-2 forms (its index-3 original is not solvable here)."""
    dae = CarAxis(formulation=formulation)
    r = structural_index(dae.n, *_pattern(dae))
    assert r is not None and r.index == 2


class Pendulum:
    n = 5
    names = ["x", "y", "u", "v", "lambda"]
    units = ["m", "m", "m/s", "m/s", "1/s**2"]
    kinds = [DIFFERENTIAL] * 4 + [INDEX2]
    eq_kinds = [DIFFERENTIAL] * 4 + [CONSTRAINT]
    t0 = 0.0
    y0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    yp0 = np.zeros(5)

    def residual(self, t, y, yp):
        x, yy, u, v, lam = y
        return [yp[0] - u, yp[1] - v, yp[2] + lam * x, yp[3] + lam * yy + 9.81, x * u + yy * v]


class PendulumIndex3(Pendulum):
    def residual(self, t, y, yp):
        f = Pendulum.residual(self, t, y, yp)
        return f[:4] + [y[0] ** 2 + y[1] ** 2 - 1.0]


def test_a_failing_index_3_dae_is_told_to_write_its_constraint_at_velocity_level():
    """The solver cannot integrate the position-level pendulum; its failure's message says why: the
    structural index 3, the equation (4) and its variables (x, y), and what to do."""
    res = solve(PendulumIndex3(), 10.0)
    assert res.status == "failed"
    msg = res.message
    assert "index 3: write the constraint at velocity level" in msg
    assert "equation 4, in x, y, must be differentiated twice" in msg and "docs/own-dae.md" in msg


def test_a_failing_index_2_dae_gets_no_index_advice():
    """The velocity-level pendulum whose residual turns non-finite after 1 s fails there by its Newton
    iteration too; its structure is index 2, so the message gives no index advice."""
    class Broken(Pendulum):
        def residual(self, t, y, yp):
            f = Pendulum.residual(self, t, y, yp)
            return f if t < 1.0 else [np.nan] * 5

    res = solve(Broken(), 10.0)
    assert res.status == "failed" and "the Newton iteration failed" in res.message
    assert "write the constraint at velocity level" not in res.message
