import numpy as np
import pytest

from bondflow.reference.scores import mescd, scd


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
