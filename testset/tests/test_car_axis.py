import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import CONSTRAINT, DAE, DIFFERENTIAL, INDEX2
from bondflow_testset import CarAxis, scd
from bondflow_testset.checks import fd_jacobians, jacobian_error, pattern_covers, same_pattern

FORMS = ["ggl", "velocity"]


@pytest.mark.parametrize("form", FORMS)
def test_protocol_and_kinds(form):
    p = CarAxis(form)
    assert isinstance(p, DAE) and p.n == (12 if form == "ggl" else 10)
    assert list(p.kinds) == [DIFFERENTIAL] * 8 + [INDEX2] * (p.n - 8)
    assert list(p.eq_kinds) == [DIFFERENTIAL] * 8 + [CONSTRAINT] * (p.n - 8)
    assert p.names[:10] == ["xl", "yl", "xr", "yr", "ul", "vl", "ur", "vr", "lambda1", "lambda2"]
    with pytest.raises(ValueError, match="formulation"):
        CarAxis("index3")


@pytest.mark.parametrize("form", FORMS)
def test_initial_values_consistent(form):
    p = CarAxis(form)
    assert np.max(np.abs(p.residual(0.0, p.y0, p.yp0))) < 1e-15
    assert p.position_drift(0.0, p.y0) == 0.0
    # the test set's initial values: lambda(0) = 0, u'(0) = (0, -g, 0, -g)
    assert np.allclose(p.y0[8:10], 0.0, atol=1e-15)
    assert np.allclose(p.yp0[4:8], [0.0, -1.0, 0.0, -1.0], atol=1e-12)


@pytest.mark.parametrize("form", FORMS)
def test_jacobians_match_finite_differences(form):
    p = CarAxis(form)
    rng = np.random.default_rng(6)
    first = p.jacobians(0.0, p.y0, p.yp0)
    for _ in range(5):
        y = p.y0 + 0.1 * rng.normal(size=p.n)
        yp = rng.normal(size=p.n)
        t = rng.uniform(0, 3)
        assert jacobian_error(p, t, y, yp) < 1e-8
        jy, jyp = p.jacobians(t, y, yp)
        fy, fyp = fd_jacobians(p, t, y, yp)
        assert pattern_covers(jy, fy) and pattern_covers(jyp, fyp)
        assert same_pattern(jy, first[0]) and same_pattern(jyp, first[1])


@pytest.mark.parametrize("form", FORMS)
def test_dae_residual_vanishes_on_the_exact_solution(form):
    """Along the ODE solution (which satisfies both constraints) the index-2
    residual vanishes (GGL: with mu = 0)."""
    p = CarAxis(form)
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 0.3), ode.z0, method="Radau", rtol=1e-9, atol=1e-9)
    z = sol.y[:, -1]
    y = ode.to_y(0.3, z)
    yp = np.zeros(p.n)
    yp[:8] = ode.fun(0.3, z)
    assert np.max(np.abs(p.residual(0.3, y, yp))) < 1e-7


def _solve(rtol):
    p = CarAxis()
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 3.0), ode.z0, method="Radau", rtol=rtol, atol=rtol)
    assert sol.success
    return p, ode.to_y(3.0, sol.y[:, -1])


def test_acceleration_ode_reproduces_reference():
    """scipy Radau, rtol = atol = 1e-6 (about 2 s): positions to > 6 digits,
    all 10 test-set variables to > 4.5."""
    p, y = _solve(1e-6)
    ref = p.reference
    assert scd(y[:4], ref.y[:4]) > 6.0
    assert scd(ref.select(y), ref.y) > 4.5


@pytest.mark.slow
def test_acceleration_ode_reproduces_reference_tight():
    """rtol = 1e-9 (about 9 s): positions > 10 digits, all > 8."""
    p, y = _solve(1e-9)
    ref = p.reference
    assert scd(y[:4], ref.y[:4]) > 10.0
    assert scd(ref.select(y), ref.y) > 8.0


@pytest.mark.parametrize("form", FORMS)
def test_casadi_form_on_floats_equals_residual(form):
    p = CarAxis(form)
    rng = np.random.default_rng(8)
    y, yp = p.y0 + 0.1 * rng.normal(size=p.n), rng.normal(size=p.n)
    assert np.allclose(p.casadi_residual(0.7, y, yp), p.residual(0.7, y, yp), rtol=1e-13, atol=1e-15)
