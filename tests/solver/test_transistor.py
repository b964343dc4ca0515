"""Transistor amplifier (index 1, singular mass matrix) vs the test set's reference."""

import pytest

from bondflow.solver import solve
from bondflow_testset import scd
from bondflow_testset.transistor import Transistor


@pytest.mark.parametrize("tol, digits", [(1e-6, 4.0)])
def test_transistor_reference(tol, digits):
    d = Transistor()
    r = solve(d, 0.2, rtol=tol, atol=tol)
    assert r.status == "success", r.message
    assert r.initial[0].changes == []  # the reference's initial values are consistent
    assert scd(r.y[-1], d.reference.y) > digits


@pytest.mark.slow
def test_transistor_tighter():
    d = Transistor()
    r = solve(d, 0.2, rtol=1e-8, atol=1e-8)
    assert r.status == "success", r.message
    # measured 4.85 to 5.05 digits in 29,471 to 78,765 steps: at this
    # tolerance most steps fail the error test and the step sequence is
    # chaotic (roundoff-level code changes move it); SUNDIALS IDA through
    # scikit-sundae: 5.90 digits, 199,468 residual and 93,096 Jacobian evaluations
    assert scd(r.y[-1], d.reference.y) > 4.5
    assert r.stats["steps"] < 100_000
