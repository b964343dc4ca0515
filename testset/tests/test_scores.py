import numpy as np
import pytest

from bondflow_testset.scores import mescd, scd


def test_scd_counts_digits():
    yref = np.array([1.0, -2.0, 1e-8])
    assert scd(yref * (1 + 1e-6), yref) == pytest.approx(6.0)
    assert scd(yref, yref) == np.inf
    assert scd([np.nan, 0, 0], yref) == -np.inf


def test_scd_zero_reference_uses_absolute_error():
    assert scd([1e-9, 1.0], [0.0, 1.0]) == pytest.approx(9.0)


def test_mescd_mixes_absolute_and_relative():
    yref = np.array([1.0, 0.0])
    # the zero component is weighted by atol/rtol = 1e-2
    assert mescd([1.0, 1e-5], yref, rtol=1e-4, atol=1e-6) == pytest.approx(3.0)
    assert mescd([1.0 + 1e-7, 0.0], yref, rtol=1e-4, atol=1e-6) == pytest.approx(7.0 + np.log10(1.01))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match="shape"):
        scd([1.0, 2.0], [1.0])


def test_iteration_matrix_pattern_is_fixed_for_every_problem():
    """jacobian(t, y, yp, c) keeps one pattern even where values are 0, and
    equals dF/dy + c dF/dy'."""
    from bondflow_testset import CarAxis, Pendulum, RCLadder, Robertson, SliderCrank, Transistor
    from bondflow_testset.checks import same_pattern

    rng = np.random.default_rng(7)
    for p in (Robertson(), Pendulum(), Transistor(), SliderCrank(), CarAxis(), CarAxis("velocity"), RCLadder(5)):
        a = p.jacobian(p.t0, p.y0, p.yp0, 0.0)
        y, yp = p.y0 + 0.01 * rng.normal(size=p.n), rng.normal(size=p.n)
        b = p.jacobian(0.01, y, yp, 7.0)
        assert same_pattern(a, b), type(p).__name__
        jy, jyp = p.jacobians(0.01, y, yp)
        assert np.allclose(b.toarray(), (jy + 7.0 * jyp).toarray(), rtol=1e-15, atol=0)
        assert same_pattern(p.iteration_pattern(), a)
