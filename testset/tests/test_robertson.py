import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL, DAE
from bondflow_testset import Robertson, scd
from bondflow_testset.checks import jacobian_error, pattern_covers, same_pattern, fd_jacobians


@pytest.fixture
def prob():
    return Robertson()


def test_protocol_and_kinds(prob):
    assert isinstance(prob, DAE)
    assert list(prob.kinds) == [DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC]
    assert list(prob.eq_kinds) == [DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC]


def test_initial_values_consistent(prob):
    assert np.max(np.abs(prob.residual(prob.t0, prob.y0, prob.yp0))) == 0.0


def test_jacobians_match_finite_differences(prob):
    rng = np.random.default_rng(1)
    ref = None
    for _ in range(5):
        y = rng.uniform(0, 1, 3)
        yp = rng.normal(size=3)
        assert jacobian_error(prob, 1.0, y, yp) < 1e-6
        jy, jyp = prob.jacobians(1.0, y, yp)
        fy, fyp = fd_jacobians(prob, 1.0, y, yp)
        assert pattern_covers(jy, fy) and pattern_covers(jyp, fyp)
        if ref is None:
            ref = (jy, jyp)
        assert same_pattern(jy, ref[0]) and same_pattern(jyp, ref[1])
    # the pattern holds at the initial values too, where some entries are 0
    jy0, _ = prob.jacobians(0.0, prob.y0, prob.yp0)
    assert same_pattern(jy0, ref[0])


def test_iteration_matrix(prob):
    y, yp = np.array([0.5, 1e-5, 0.5]), np.zeros(3)
    jy, jyp = prob.jacobians(0.0, y, yp)
    assert np.allclose(prob.jacobian(0.0, y, yp, 3.0).toarray(), (jy + 3.0 * jyp).toarray())


def test_reduced_ode_reproduces_reference(prob):
    """scipy Radau on the reduced ODE gets >= 8 significant digits at 4e10."""
    ode = prob.ode_form()
    sol = solve_ivp(ode.fun, (0.0, prob.reference.t_end), ode.z0, method="Radau", jac=ode.jac,
                    rtol=1e-10, atol=np.array([1e-14, 1e-20]))
    assert sol.success
    y = ode.to_y(sol.t[-1], sol.y[:, -1])
    assert scd(y, prob.reference.y) > 8.0
    # and the DAE residual (with y' from the ODE) vanishes along the way
    yp = np.r_[ode.fun(0, sol.y[:, -1]), 0.0]
    yp[2] = -yp[0] - yp[1]
    assert np.max(np.abs(prob.residual(sol.t[-1], y, yp))) < 1e-12
