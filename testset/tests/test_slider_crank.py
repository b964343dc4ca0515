import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.dae import ALGEBRAIC, CONSTRAINT, DAE, DIFFERENTIAL, INDEX2
from bondflow_testset import SliderCrank, scd
from bondflow_testset.checks import fd_jacobians, pattern_covers, same_pattern
from bondflow_testset.slider_crank import CRANK_REFERENCE_FULL

OPTIONS = [{}, {"nonlinear_stiffness": True, "damping": True, "grav": 9.81}]


def test_protocol_and_kinds():
    p = SliderCrank()
    assert isinstance(p, DAE) and p.n == 24
    assert list(p.kinds) == [DIFFERENTIAL] * 14 + [INDEX2] * 10
    assert list(p.eq_kinds) == [DIFFERENTIAL] * 14 + [ALGEBRAIC] * 7 + [CONSTRAINT] * 3
    assert np.array_equal(p.reference.y, CRANK_REFERENCE_FULL[:7])


def test_initial_values_consistent_to_printed_digits():
    """The test set prints y0 to 9 digits: the residual is ~1e-7 against
    forces of order 1e2 (lambda2 = 382 N), and the position constraints hold to 1e-9."""
    p = SliderCrank()
    r = p.residual(0.0, p.y0, p.yp0)
    assert np.all(r[:14] == 0.0)
    assert np.max(np.abs(r)) < 1e-6
    assert np.max(np.abs(p.position_constraints(0.0, p.y0))) < 1e-9
    # and (w, lambda) solve the acceleration-level system to the printed digits
    w, lam = p.accelerations(0.0, p.y0)
    assert np.allclose(w, p.y0[14:21], rtol=1e-6, atol=1e-6)
    assert np.allclose(lam, p.y0[21:24], rtol=1e-6, atol=1e-7)


def test_second_initial_set():
    p = SliderCrank(initial=2)
    assert p.y0[7] == 150.0 and np.all(p.residual(0.0, p.y0, p.yp0)[:14] == 0.0)
    with pytest.raises(ValueError, match="initial"):
        SliderCrank(initial=3)


@pytest.mark.parametrize("opts", OPTIONS)
def test_jacobians_match_finite_differences(opts):
    """Entrywise at realistic random points (elastic coordinates ~1e-5, so
    that the 1e8 stiffness does not drown the other entries in rounding)."""
    p = SliderCrank(**opts)
    rng = np.random.default_rng(5)
    first = p.jacobians(0.0, p.y0, p.yp0)
    for _ in range(3):
        y = p.y0 * (1 + 0.3 * rng.normal(size=24)) + 1e-6 * rng.normal(size=24)
        y[0], y[1] = rng.uniform(-3, 3, 2)
        yp = rng.normal(size=24)
        jy, jyp = p.jacobians(0.02, y, yp)
        fy, fyp = fd_jacobians(p, 0.02, y, yp, rel=1e-5)
        a = jy.toarray()
        assert np.max(np.abs(a - fy) / (np.abs(a) + 1e-3)) < 1e-4
        assert np.allclose(jyp.toarray(), fyp, rtol=0, atol=1e-6)
        assert pattern_covers(jy, fy, tol=1e-6)
        assert same_pattern(jy, first[0]) and same_pattern(jyp, first[1])


def _solve(rtol):
    p = SliderCrank()
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, 0.1), ode.z0, method="Radau", rtol=rtol, atol=rtol)
    assert sol.success
    return p, ode.to_y(0.1, sol.y[:, -1])


def test_acceleration_ode_reproduces_reference():
    """scipy Radau on the acceleration-level ODE, rtol = atol = 1e-6 (a few s):
    the positions agree to > 3 digits, and positions and velocities (14)
    with the test set's values to 1e-2 mixed error (the elastic
    accelerations oscillate fast and need far tighter tolerances)."""
    p, y = _solve(1e-6)
    assert scd(p.reference.select(y), p.reference.y) > 3.0
    ref = CRANK_REFERENCE_FULL[:14]
    assert np.max(np.abs(y[:14] - ref) / (np.abs(ref) + 1.0)) < 1e-2
    assert np.max(np.abs(p.position_constraints(0.1, y))) < 1e-7
    # the DAE residual (y' from the ODE) vanishes at the end state
    yp = np.r_[y[7:21], np.zeros(10)]
    r = p.residual(0.1, y, yp)
    assert np.max(np.abs(r[:21])) < 1e-8 and np.max(np.abs(r[21:])) < 1e-6


@pytest.mark.slow
def test_acceleration_ode_reproduces_reference_tight():
    """rtol = 1e-8: > 5.5 digits on the positions (about 30 s)."""
    p, y = _solve(1e-8)
    assert scd(p.reference.select(y), p.reference.y) > 5.5


@pytest.mark.parametrize("opts", OPTIONS)
def test_casadi_form_on_floats_equals_residual(opts):
    p = SliderCrank(**opts)
    rng = np.random.default_rng(9)
    y = p.y0 * (1 + 0.3 * rng.normal(size=24)) + 1e-6 * rng.normal(size=24)
    yp = rng.normal(size=24)
    r = p.residual(0.03, y, yp)
    assert np.allclose(p.casadi_residual(0.03, y, yp), r, rtol=1e-12, atol=1e-12 * np.max(np.abs(r)))
