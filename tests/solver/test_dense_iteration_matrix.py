"""The dense iteration matrix of the small-system path (no scipy.sparse in the
step loop) equals the sparse one, and a run with it equals a run with the
sparse LU to the tolerance."""

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import DIFFERENTIAL, INDEX2, DAEBase
from bondflow.solver import solve
from bondflow.solver.bdf import BDF
from bondflow_testset import CarAxis, Pendulum, RCLadder, Robertson, SliderCrank, Transistor
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

from .problems import Oscillator


def _point(dae, seed=0):
    rng = np.random.default_rng(seed)
    return dae.y0 + 0.1 * rng.standard_normal(dae.n), dae.yp0 + 0.1 * rng.standard_normal(dae.n)


@pytest.mark.parametrize("make", [Robertson, Pendulum, Transistor, SliderCrank, CarAxis, RCLadder, Oscillator])
def test_scattered_matrix_equals_the_sparse_iteration_matrix(make):
    dae = make()
    solver = BDF(dae, dae.t0, dae.y0, dae.yp0, 1.0, linear_solver="dense")
    for seed, cj in ((0, 1.0), (1, 37.5), (2, 1e6)):
        y, yp = _point(dae, seed)
        a = solver._dense(0.0, y, yp, cj)
        assert isinstance(a, np.ndarray) and a.flags.f_contiguous and a.shape == (dae.n, dae.n)
        # the protocol's iteration matrix, to roundoff of the one addition per entry
        ref = dae.jacobian(0.0, y, yp, cj).toarray()
        np.testing.assert_allclose(a, ref, rtol=1e-15, atol=1e-15 * np.abs(ref).max())


@pytest.mark.parametrize("make", [Robertson, Pendulum, Transistor, SliderCrank, CarAxis, RCLadder])
def test_dense_jacobians_of_the_reference_problems_equal_their_csc_ones(make):
    """The reference problems' jacobians_dense (the small-system path, no scipy.sparse) and their
    protocol Jacobians hold the same values: dense dF/dy is zero outside its pattern."""
    dae = make()
    for seed in (0, 1):
        y, yp = _point(dae, seed)
        jy, jyp = dae.jacobians_dense(0.0, y, yp)
        cy, cyp = dae.jacobians(0.0, y, yp)
        assert isinstance(jy, np.ndarray) and isinstance(jyp, np.ndarray)
        # (the same partial derivatives by two assemblies)
        np.testing.assert_allclose(jy, cy.toarray(), rtol=1e-14, atol=1e-14 * np.abs(jy).max())
        np.testing.assert_allclose(jyp, cyp.toarray(), rtol=1e-14, atol=1e-14 * np.abs(jyp).max())
        # fresh arrays: a caller may overwrite them
        jy[:] = jyp[:] = np.nan
        assert not np.isnan(dae.jacobians_dense(0.0, y, yp)[1]).any()


@pytest.mark.parametrize("make", [Robertson, Pendulum, Transistor, SliderCrank, CarAxis, RCLadder])
def test_the_matrix_from_floats_is_the_iteration_matrix(make):
    """iteration_matrix_floats (DAE protocol item 12: the small-system stepper's matrix, from its
    lists of floats) holds the protocol's iteration matrix to roundoff, column by column, in a fresh
    list of floats."""
    dae = make()
    n = dae.n
    for seed, cj in ((0, 1.0), (1, 37.5), (2, 1e6)):
        y, yp = _point(dae, seed)
        a = dae.iteration_matrix_floats(0.0, y.tolist(), yp.tolist(), cj)
        assert type(a) is list and len(a) == n * n and all(type(v) is float for v in a)
        ref = dae.jacobian(0.0, y, yp, cj).toarray()
        np.testing.assert_allclose(np.array(a).reshape((n, n), order="F"), ref, rtol=1e-14,
                                   atol=1e-14 * np.abs(ref).max())
        a[:] = [np.nan] * (n * n)
        assert not np.isnan(dae.iteration_matrix_floats(0.0, y.tolist(), yp.tolist(), cj)).any()


def test_compiled_model_builds_its_dense_matrix_without_scipy_sparse():
    dae = rc_ladder_model(3).compile()
    y, yp = _point(dae)
    a = dae.iteration_matrix_dense(0.0, y, yp, 12.5)
    assert a.flags.f_contiguous and not sp.issparse(a)
    ref = dae.jacobian(0.0, y, yp, 12.5).toarray()
    np.testing.assert_allclose(a, ref, rtol=1e-14, atol=1e-14 * np.abs(ref).max())
    solver = BDF(dae, dae.t0, dae.y0, dae.yp0, 1.0)
    assert solver.lin.kind == "dense" and solver._dense.own is not None
    # and from lists of floats, the same entries column by column
    np.testing.assert_allclose(dae.iteration_matrix_floats(0.0, y.tolist(), yp.tolist(), 12.5), a.ravel(order="F"),
                               rtol=1e-14, atol=1e-14 * np.abs(a).max())


class _ChangingPattern(DAEBase):
    """x' = -x with a Jacobian whose stored pattern changes between calls
    (sp.csc_matrix of a dense array drops zeros): the scatter must follow it.
    Also stores a duplicate entry, which toarray() sums."""

    n = 2
    names = ["a", "b"]
    units = ["", ""]
    kinds = np.array([DIFFERENTIAL, DIFFERENTIAL], dtype=np.int8)
    eq_kinds = kinds
    t0 = 0.0
    y0 = np.array([1.0, 2.0])
    yp0 = np.array([-1.0, -4.0])

    def residual(self, t, y, yp):
        return np.array([yp[0] + y[0], yp[1] + 2.0 * y[1]])

    def jacobians(self, t, y, yp):
        off = 0.0 if t < 0.5 else 1e-300  # a stored entry appears at t >= 0.5 (value ~0)
        jy = sp.csc_matrix(np.array([[1.0, off], [0.0, 2.0]]))
        # (0, 0) stored twice, 0.5 + 0.5: not canonical, summed by toarray()
        jyp = sp.csc_matrix((np.array([0.5, 0.5, 1.0]), np.array([0, 0, 1]), np.array([0, 2, 3])), shape=(2, 2))
        return jy, jyp


def test_scatter_follows_a_changing_pattern_and_sums_duplicates():
    dae = _ChangingPattern()
    solver = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, linear_solver="dense")
    for t in (0.0, 1.0, 0.0):
        a = solver._dense(t, dae.y0, dae.yp0, 3.0)
        jy, jyp = dae.jacobians(t, dae.y0, dae.yp0)
        np.testing.assert_allclose(a, jy.toarray() + 3.0 * jyp.toarray(), rtol=1e-15, atol=0)
    r = solve(dae, 1.0, rtol=1e-8, atol=1e-10, t_eval=[1.0])
    assert r.success
    assert r.y[-1] == pytest.approx([np.exp(-1.0), 2.0 * np.exp(-2.0)], rel=1e-6)


@pytest.mark.parametrize("make, t_end", [(Pendulum, 2.0), (Robertson, 40.0), (CarAxis, 0.5)])
def test_dense_and_sparse_lu_runs_agree(make, t_end):
    dense = solve(make(), t_end, rtol=1e-7, atol=1e-9, t_eval=[t_end], linear_solver="dense")
    sparse = solve(make(), t_end, rtol=1e-7, atol=1e-9, t_eval=[t_end], linear_solver="sparse")
    assert dense.success and sparse.success
    assert dense.stats["linear_solver"] == "dense" and sparse.stats["linear_solver"] == "sparse"
    # the same method on the same matrices: the LUs differ only in pivoting/roundoff
    i2 = make().kinds == INDEX2
    scale = np.maximum(np.abs(sparse.y[-1]), 1e-3)
    assert np.max((np.abs(dense.y[-1] - sparse.y[-1]) / scale)[~i2]) < 1e-4
    # index-2 variables are out of the error test: the car axis's multipliers are ~2e-11 at t = 0.5 and
    # both runs carry 1e-8..1e-7 of roundoff in them (numpy 2.4 / 2.5), so they agree to 1e4 atol
    assert np.max(np.abs(dense.y[-1] - sparse.y[-1])[i2], initial=0.0) < 1e-5
    assert abs(dense.stats["steps"] - sparse.stats["steps"]) <= 0.1 * sparse.stats["steps"]
