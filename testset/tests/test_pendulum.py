import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import CONSTRAINT, DAE, DIFFERENTIAL, INDEX2
from bondflow_testset import Pendulum, scd
from bondflow_testset.checks import fd_jacobians, jacobian_error, pattern_covers, same_pattern
from bondflow_testset.pendulum import PENDULUM_FULL_STATE_T10


@pytest.fixture
def prob():
    return Pendulum()


def test_protocol_and_kinds(prob):
    assert isinstance(prob, DAE)
    assert list(prob.kinds) == [DIFFERENTIAL] * 4 + [INDEX2]
    assert list(prob.eq_kinds) == [DIFFERENTIAL] * 4 + [CONSTRAINT]


def test_initial_values_consistent(prob):
    assert np.max(np.abs(prob.residual(0.0, prob.y0, prob.yp0))) == 0.0
    # lambda(0) agrees with the differentiated constraint
    assert prob.lambda_from_state(prob.y0) == prob.y0[4]


def test_jacobians_match_finite_differences(prob):
    rng = np.random.default_rng(2)
    first = prob.jacobians(0.0, prob.y0, prob.yp0)
    for _ in range(5):
        y, yp = rng.normal(size=5), rng.normal(size=5)
        assert jacobian_error(prob, 0.3, y, yp) < 1e-7
        jy, jyp = prob.jacobians(0.3, y, yp)
        fy, fyp = fd_jacobians(prob, 0.3, y, yp)
        assert pattern_covers(jy, fy) and pattern_covers(jyp, fyp)
        assert same_pattern(jy, first[0]) and same_pattern(jyp, first[1])


def test_jacobians_with_other_parameters():
    p = Pendulum(m=2.0, L=1.5, g=3.0)
    y, yp = np.array([1.0, -0.5, 0.3, 0.2, 4.0]), np.ones(5)
    assert jacobian_error(p, 0.0, y, yp) < 1e-7
    assert np.max(np.abs(p.residual(0.0, p.y0, p.yp0))) == 0.0


def test_angle_ode_confirms_published_x_and_lambda(prob):
    """Radau at rtol 1e-12 on the angle ODE gives the published x(10) and
    lambda(10) under this module's lambda convention (rod force -lambda (x, y))."""
    ode = prob.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 10.0), ode.z0, method="Radau", jac=ode.jac, rtol=1e-12, atol=1e-12)
    assert sol.success
    y = ode.to_y(10.0, sol.y[:, -1])
    ref = prob.reference
    assert y[0] == pytest.approx(0.2750874625762502, abs=1e-10)
    assert y[4] == pytest.approx(28.294567206066137, abs=1e-9)
    assert scd(ref.select(y), ref.y) > 10.0
    assert np.allclose(y, PENDULUM_FULL_STATE_T10, rtol=0, atol=1e-9)
    # the mapped state satisfies both constraints and the multiplier relation
    assert prob.drift(y) < 1e-14
    assert abs(y[0] * y[2] + y[1] * y[3]) < 1e-12
    assert prob.lambda_from_state(y) == pytest.approx(y[4], rel=1e-12)


def test_dae_residual_vanishes_on_the_angle_solution(prob):
    """The angle solution, mapped to (x, y, u, v, lambda) with y' from the ODE,
    satisfies the index-2 DAE: the DAE and the ODE describe the same motion."""
    ode = prob.ode_form()
    z = np.array([-1.2, 2.5])
    y = ode.to_y(0.0, z)
    zp = ode.fun(0.0, z)
    eps = 1e-7
    yp = (ode.to_y(0.0, z + eps * zp) - ode.to_y(0.0, z - eps * zp)) / (2 * eps)
    assert np.max(np.abs(prob.residual(0.0, y, yp)[:5])) < 1e-6
