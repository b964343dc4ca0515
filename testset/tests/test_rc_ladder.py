import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import DAE, DIFFERENTIAL
from bondflow_testset import RCLadder, scd
from bondflow_testset.checks import jacobian_error, same_pattern


@pytest.mark.parametrize("N", [1, 2, 10])
def test_protocol_and_consistency(N):
    p = RCLadder(N)
    assert isinstance(p, DAE) and p.n == N and np.all(p.kinds == DIFFERENTIAL)
    assert np.all(p.residual(0.0, p.y0, p.yp0) == 0.0)
    rng = np.random.default_rng(N)
    y, yp = rng.normal(size=N), rng.normal(size=N)
    assert jacobian_error(p, 3.0, y, yp) < 1e-8
    assert same_pattern(p.jacobians(0, y, yp)[0], p.jacobians(1, 2 * y, yp)[0])


def test_bad_n():
    with pytest.raises(ValueError, match="positive integer"):
        RCLadder(0)


def test_no_reference_for_other_sizes():
    assert RCLadder(7).reference is None and RCLadder(10, R=2.0).reference is None


def test_casadi_form_on_floats_equals_residual():
    p = RCLadder(10)
    y, yp = np.linspace(0, 1, 10), np.ones(10)
    # (two codes of one residual: the same operations, perhaps in another order; values of size ~1)
    np.testing.assert_allclose(p.casadi_residual(2.0, y, yp), p.residual(2.0, y, yp), rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("N,method", [(10, "Radau"), (10, "BDF"), (1000, "Radau"), (1000, "BDF")])
def test_scipy_reproduces_reference(N, method):
    p = RCLadder(N)
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 10.0), ode.z0, method=method, jac=ode.jac, rtol=1e-10, atol=1e-12)
    assert sol.success
    assert scd(p.reference.select(sol.y[:, -1]), p.reference.y) > 8.0


def test_floor_at_n_10000_uses_its_sparse_jacobian_and_agrees_with_the_long_ladder():
    """The scaling benchmark's floor (scipy BDF with the sparse Jacobian, rtol 1e-6; its time is in
    benchmarks/reports/scaling.json): one Jacobian, a few dozen LUs, and the first two stages' voltages
    at t = 10 agree with the N = 1000 reference (a ladder's first stages do not see its far end) to
    1e-4 (1.5e-5 when written)."""
    p = RCLadder(10_000)
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 10.0), ode.z0, method="BDF", jac=ode.jac, rtol=1e-6, atol=1e-8)
    assert sol.success and sol.njev == 1 and sol.nlu < 50
    ref = RCLadder(1000).reference
    assert np.allclose(sol.y[ref.indices, -1], ref.y, rtol=1e-4, atol=0)


def test_declares_a_constant_jacobian_truthfully():
    """``constant_jacobian`` (protocol item 10): F is affine in (v, v') at any t, with the same dF/dv and
    dF/dv' everywhere."""
    p = RCLadder(12)
    assert p.constant_jacobian
    rng = np.random.default_rng(3)
    jy0, jyp0 = (m.toarray() for m in p.jacobians(0.0, p.y0, p.yp0))
    for t in (0.7, 3.1):
        y, yp = rng.normal(size=p.n), rng.normal(size=p.n)
        jy, jyp = (m.toarray() for m in p.jacobians(t, y, yp))
        assert np.array_equal(jy, jy0) and np.array_equal(jyp, jyp0)  # (constant: the same numbers)
        affine = p.residual(t, np.zeros(p.n), np.zeros(p.n)) + jy @ y + jyp @ yp
        assert np.allclose(p.residual(t, y, yp), affine, rtol=0, atol=1e-12)
