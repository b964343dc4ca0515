"""Consistent initialisation: index 1 (y of algebraic, y' of differential)
and index 2 (projection onto the constraints, then the differentiated
constraints for y' and the index-2 variables); the record says what changed."""

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL, DAEBase

from bondflow.solver import consistent_init, solve
from bondflow_testset import Robertson
from bondflow_testset.pendulum import Pendulum


def test_index1_fixes_algebraic_and_derivatives():
    d = Robertson()
    y0 = np.array([1.0, 0.0, 0.3])  # y3 violates y1 + y2 + y3 = 1
    yp0 = np.zeros(3)
    y, yp, rec = consistent_init(d, 0.0, y0, yp0)
    assert y[:2].tolist() == [1.0, 0.0]  # differential values kept
    assert y[2] == pytest.approx(0.0, abs=1e-14)
    assert yp[0] == pytest.approx(-0.04) and yp[1] == pytest.approx(0.04)
    assert np.max(np.abs(d.residual(0.0, y, yp))) < 1e-12
    changed = {(c.name, c.what): c for c in rec.changes}
    assert ("y3", "y") in changed and changed[("y3", "y")].delta == pytest.approx(-0.3)
    assert ("y1", "y'") in changed and ("y2", "y'") in changed
    assert rec.projected == []
    assert "y3" in rec.summary()


def test_index2_projects_and_solves_lambda():
    d = Pendulum()
    y0 = np.array([0.8, -0.6, 1.0, 0.5, 0.0])  # x u + y v = 0.5, not 0
    y, yp, rec = consistent_init(d, 0.0, y0, np.zeros(5), rtol=1e-8, atol=1e-8)
    x, yy, u, v, lam = y
    assert abs(x * u + yy * v) < 1e-12  # the constraint holds
    # differential variables were moved, by a small (minimum-norm) amount
    moved = {c.name for c in rec.projected}
    assert moved and moved <= {"x", "y", "u", "v"}
    assert np.linalg.norm(y[:4] - y0[:4]) < 0.5
    # lambda from the differentiated constraint: m (u^2 + v^2 - g y) / (x^2 + y^2)
    assert lam == pytest.approx((u * u + v * v - 9.81 * yy) / (x * x + yy * yy), rel=1e-8)
    assert np.max(np.abs(d.residual(0.0, y, yp)[:4])) < 1e-10
    assert ("lambda", "y") in {(c.name, c.what) for c in rec.changes}


def test_solve_records_initialisation_and_runs_from_inconsistent_start():
    d = Pendulum()
    d.y0 = np.array([1.0, 0.0, 0.3, 0.5, 0.0])  # velocity not tangent: x u + y v = 0.3
    r = solve(d, 1.0, rtol=1e-7, atol=1e-7)
    assert r.success, r.message
    rec = r.initial[0]
    assert rec.projected and rec.t == 0.0
    assert np.max(np.abs(r["x"] * r["u"] + r["y"] * r["v"])) < 1e-6


def test_consistent_values_are_left_alone():
    d = Pendulum()
    y, yp, rec = consistent_init(d, 0.0, d.y0, d.yp0)
    assert rec.changes == [] and rec.projected == []
    assert np.array_equal(y, d.y0)


def test_a_start_on_the_constraints_is_not_projected_and_reads_the_fixed_patterns(monkeypatch):
    """A start that holds the constraint rows to roundoff takes no projection step (it would be roundoff),
    and the constraint rows' pattern comes from the DAE's fixed patterns (coo_patterns), not from a sparse
    Jacobian made for it."""
    from bondflow.solver import initial

    d = Pendulum()
    # on the circle, moving along it (x u + y v = 0 to roundoff), lambda and y' consistent
    phi, w = 0.3, 0.7
    x, yy = np.cos(phi), np.sin(phi)
    u, v = -w * yy, w * x
    lam = (u * u + v * v - d.g * yy) / (x * x + yy * yy)
    y0 = np.array([x, yy, u, v, lam])
    yp0 = np.array([u, v, -lam * x, -lam * yy - d.g, 0.0])
    assert abs(x * u + yy * v) < 1e-16
    projections, csc = [], []
    project = initial._project_dense
    monkeypatch.setattr(initial, "_project_dense", lambda *a: projections.append(a) or project(*a))
    monkeypatch.setattr(d, "jacobians", lambda *a: csc.append(a) or Pendulum.jacobians(d, *a))
    y, yp, rec = consistent_init(d, 0.0, y0, yp0)
    assert projections == [] and csc == []
    # the Newton solve for lambda and y' may move y's index-2 entry by roundoff (the BLAS kernel's)
    assert rec.projected == [] and rec.changes == []
    np.testing.assert_allclose(y, y0, rtol=1e-13, atol=1e-13)
    assert yp == pytest.approx(yp0, abs=1e-12)
    # off the constraint, the projection runs
    consistent_init(d, 0.0, y0 + np.array([0.0, 0.0, 1e-3, 0.0, 0.0]), yp0)
    assert projections
    # the fixed patterns are those of the CSC Jacobians (at a point where no entry happens to be 0)
    (ry, cy), (rp, cp) = d.coo_patterns()
    jy, jyp = Pendulum.jacobians(d, 0.0, y0, yp0)
    assert set(zip(ry.tolist(), cy.tolist())) == set(zip(*(a.tolist() for a in jy.nonzero())))
    assert set(zip(rp.tolist(), cp.tolist())) == set(zip(*(a.tolist() for a in jyp.nonzero())))



class _RoundingNoise(DAEBase):
    """x' = -x and an algebraic z = 0 whose residual carries noise at the 1e-19 level, as a sum of large
    terms carries rounding (the analytic Jacobian does not see it): the Newton update for z cannot
    shrink below ~1e-19, 1e-6 in z's error weights with atol 1e-13."""

    n = 2
    names = ["x", "z"]
    units = ["", ""]
    kinds = np.array([DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
    eq_kinds = kinds
    t0 = 0.0
    y0 = np.array([1.0, 1e-3])
    yp0 = np.array([0.0, 0.0])

    def residual(self, t, y, yp):
        return np.array([yp[0] + y[0], y[1] - 1e-19 * np.sin(y[1] * 1e25 + 0.3)])

    def jacobians(self, t, y, yp):
        return sp.csc_matrix(np.array([[1.0, 0.0], [0.0, 1.0]])), sp.csc_matrix(np.array([[1.0, 0.0], [0.0, 0.0]]))


def test_a_start_the_strict_tests_cannot_judge_converges_by_the_weighted_norm(monkeypatch):
    """Where rounding keeps phase B's update from meeting the strict tests (a residual of 1e-19 in a row
    of tiny terms, a variable of tiny atol), the update that has stopped shrinking below WEIGHTED_TOL
    in the error weights ends the iteration, consistent to far within the run's tolerance. Without
    that rule the same start fails after MAX_ITERS iterations, naming the update."""
    from bondflow.solver import initial

    monkeypatch.setattr(initial, "_solved", lambda *a: False)  # (the strict tests never met)
    d = _RoundingNoise()
    atol = np.array([1e-10, 1e-13])
    y, yp, rec = consistent_init(d, 0.0, d.y0, d.yp0, rtol=1e-6, atol=atol)
    assert rec.iterations < initial.MAX_ITERS
    assert abs(y[1]) <= 1e-18 and yp[0] == pytest.approx(-1.0, rel=1e-12)
    r = solve(d, 1.0, rtol=1e-6, atol=atol)  # (and the run starts from it)
    assert r.success and r["x"][-1] == pytest.approx(np.exp(-1.0), rel=1e-4)
    monkeypatch.setattr(initial, "WEIGHTED_TOL", 0.0)
    with pytest.raises(initial.InitError, match="did not converge in 30 Newton iterations.*last update"):
        consistent_init(d, 0.0, d.y0, d.yp0, rtol=1e-6, atol=atol)


class _FemtofaradNode(DAEBase):
    """A node held by C = 1 fF, charged through R = 1 kohm from 1 V: C v' = i, R i = 1 - v. At the start
    (v = 0) v' = 1 / (R C) = 1e12 V/s; the initialisation's matrix has columns 1e-15 (v') and ~1e3 (i)."""

    n = 2
    names = ["v", "i"]
    units = ["V", "A"]
    kinds = np.array([DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
    eq_kinds = kinds
    t0 = 0.0
    y0 = np.array([0.0, 0.0])
    yp0 = np.array([0.0, 0.0])
    C, R = 1e-15, 1e3

    def residual(self, t, y, yp):
        return np.array([self.C * yp[0] - y[1], self.R * y[1] - (1.0 - y[0])])

    def jacobians(self, t, y, yp):
        return (sp.csc_matrix(np.array([[0.0, -1.0], [1.0, self.R]])),
                sp.csc_matrix(np.array([[self.C, 0.0], [0.0, 0.0]])))


def test_unknowns_of_very_different_sizes_are_all_solved_for():
    """The least-squares step scales its columns: a femtofarad's y' beside a current through a
    kilo-ohm (a cut at eps times the largest singular value would drop it)."""
    d = _FemtofaradNode()
    y, yp, rec = consistent_init(d, 0.0, d.y0, d.yp0, rtol=1e-6, atol=1e-9)
    assert y[1] == pytest.approx(1e-3, rel=1e-12) and yp[0] == pytest.approx(1e12, rel=1e-9)
    r = solve(d, 1e-11, rtol=1e-6, atol=1e-9)  # (tau = R C = 1 ps)
    assert r.success and r["v"][-1] == pytest.approx(1.0 - np.exp(-10.0), rel=1e-4)
