import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import DAE, DIFFERENTIAL
from bondflow_testset import Transistor, scd
from bondflow_testset.checks import fd_jacobians, jacobian_error, pattern_covers, same_pattern
from bondflow_testset.transistor import TESTSET_YP0_PRINTED


@pytest.fixture(scope="module")
def prob():
    return Transistor()


def test_protocol_and_kinds(prob):
    assert isinstance(prob, DAE)
    assert prob.n == 8 and np.all(prob.kinds == DIFFERENTIAL) and np.all(prob.eq_kinds == DIFFERENTIAL)
    # M has rank 5: three algebraic combinations
    assert np.linalg.matrix_rank(prob.mass.toarray()) == 5


def test_initial_values_consistent(prob):
    assert np.max(np.abs(prob.residual(0.0, prob.y0, prob.yp0))) < 1e-18  # F is in amperes, ~1e-3
    # hidden constraints: d/dt of f1+f2, f4+f5, f7+f8 vanish along yp0
    eps = 1e-7
    for i, j in prob._ALG_PAIRS:
        fp = prob.f(eps, prob.y0 + eps * prob.yp0)
        fm = prob.f(-eps, prob.y0 - eps * prob.yp0)
        assert abs((fp[i] + fp[j] - fm[i] - fm[j]) / (2 * eps)) < 1e-9
    # the test set's printed U'(0): equal where F alone fixes it, up to 5e-4 off elsewhere
    ok = ~np.isnan(TESTSET_YP0_PRINTED)
    assert np.allclose(prob.yp0[ok], TESTSET_YP0_PRINTED[ok], rtol=6e-4)
    printed = np.where(ok, TESTSET_YP0_PRINTED, prob.yp0)
    assert np.max(np.abs(prob.residual(0.0, prob.y0, printed))) < 1e-12


def test_jacobians_match_finite_differences(prob):
    rng = np.random.default_rng(3)
    first = prob.jacobians(0.0, prob.y0, prob.yp0)
    for _ in range(5):
        y = prob.y0 + rng.normal(scale=0.05, size=8)
        yp = rng.normal(scale=50, size=8)
        t = rng.uniform(0, 0.2)
        assert jacobian_error(prob, t, y, yp) < 1e-7
        jy, jyp = prob.jacobians(t, y, yp)
        fy, fyp = fd_jacobians(prob, t, y, yp)
        assert pattern_covers(jy, fy, tol=1e-12) and pattern_covers(jyp, fyp, tol=1e-12)
        assert same_pattern(jy, first[0]) and same_pattern(jyp, first[1])


def test_casadi_form_equals_residual(prob):
    rng = np.random.default_rng(4)
    y, yp = prob.y0 + rng.normal(scale=0.05, size=8), rng.normal(size=8)
    assert np.allclose(prob.casadi_residual(0.013, y, yp), prob.residual(0.013, y, yp), rtol=1e-13, atol=1e-18)


def _solve(prob, rtol):
    ode = prob.ode_form()
    sol = solve_ivp(ode.fun, (0.0, prob.reference.t_end), ode.z0, method="Radau", rtol=rtol, atol=rtol)
    assert sol.success
    return ode.to_y(sol.t[-1], sol.y[:, -1])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scipy's num_jac overflows harmlessly on exp()
def test_underlying_ode_reproduces_reference(prob):
    """scipy Radau on the underlying ODE, rtol = atol = 1e-7: >= 5 digits (about 5 s of CPU)."""
    assert scd(_solve(prob, 1e-7), prob.reference.y) > 5.0


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_underlying_ode_reproduces_reference_tight(prob):
    """rtol = atol = 1e-8: >= 7 digits (about 12 s)."""
    assert scd(_solve(prob, 1e-8), prob.reference.y) > 7.0
