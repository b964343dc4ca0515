"""Robertson DAE (index 1) against its reference at t = 4e10 (the reduced ODE by Radau at rtol 1e-13)."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset import Robertson, scd

WEIGHTS = np.array([1e-4, 1e-10, 1e-4])  # the peer figures' atol = rtol * WEIGHTS
# SUNDIALS IDA (analytic Jacobian), measured by this project on a machine of its kind: rtol -> (steps, Jacobians, scd)
IDA = {1e-4: (506, 75, 1.90), 1e-6: (1110, 100, 3.54), 1e-8: (2108, 156, 5.20), 1e-10: (4677, 197, 6.66)}


def run(rtol, atol=None):
    d = Robertson()
    r = solve(d, d.reference.t_end, rtol=rtol, atol=rtol * WEIGHTS if atol is None else atol)
    return d, r


@pytest.fixture(scope="module")
def sweep():
    return {rtol: run(rtol) for rtol in IDA}


@pytest.mark.parametrize("rtol", sorted(IDA, reverse=True))
def test_reference_and_work(sweep, rtol):
    d, r = sweep[rtol]
    assert r.status == "success", r.message
    assert r.t[-1] == d.reference.t_end
    steps, jacs, ida_scd = IDA[rtol]
    s = scd(r.y[-1], d.reference.y)
    # within 0.4 digits of IDA's accuracy, for no more than 10% more steps and LU
    assert s >= ida_scd - 0.4, s
    assert r.stats["steps"] <= 1.1 * steps, r.stats
    assert r.stats["nlu"] <= 1.1 * jacs, r.stats
    # mass conservation (the algebraic equation) holds at every step, to the Newton tolerance
    assert np.max(np.abs(r.y.sum(axis=1) - 1.0)) < rtol


def test_scd_grows_with_tolerance(sweep):
    digits = [scd(r.y[-1], d.reference.y) for rtol, (d, r) in sorted(sweep.items(), reverse=True)]
    assert all(b > a + 0.8 for a, b in zip(digits, digits[1:])), digits
    # about one correct digit per digit of tolerance, from 1e-4 to 1e-10
    assert 4.0 <= digits[-1] - digits[0] <= 7.0, digits


@pytest.mark.parametrize("rtol", [1e-4, 1e-6])
def test_atol_trap_copes(rtol):
    """atol(y2) = 1e-6, far above y2 itself: with an analytic Jacobian the
    solver must still end near the reference (a finite-difference solver
    ends with y1 near 8.7e-6 after ~51,600 steps)."""
    atol = rtol * WEIGHTS
    atol[1] = 1e-6
    d, r = run(rtol, atol)
    assert r.status == "success", r.message
    assert abs(r["y1"][-1] / d.reference.y[0] - 1) < 0.1, r.y[-1]
    assert r.y[-1, 1] > 0 and abs(r.y[-1, 1] / d.reference.y[1] - 1) < 0.1
    assert r.stats["steps"] < 2000
