"""Index-2 problems: pendulum, slider crank, car axis (Hairer & Wanner II, VII.1; the Test Set for IVP Solvers, Mazzia & Magherini, release 2.4)."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset import scd
from bondflow_testset.car_axis import CarAxis
from bondflow_testset.pendulum import PENDULUM_FULL_STATE_T10, Pendulum
from bondflow_testset.slider_crank import SliderCrank

X_REF, LAM_REF = 0.2750874625762502, 28.294567206066137


@pytest.mark.parametrize("index2", ["exclude", "scale"])
def test_pendulum_index2_at_1e7(index2):
    """IDAS with lambda excluded, tol 1e-7: 1849 steps, position error 2.0e-6,
    drift 7.7e-7 (Hairer & Wanner II, VII.1; the Test Set for IVP Solvers, Mazzia & Magherini, release 2.4)."""
    r = solve(Pendulum(), 10.0, rtol=1e-7, atol=1e-7, index2=index2)
    assert r.status == "success", r.message
    x, y, u, v, lam = r.y[-1]
    # the end error is sensitive to the step sequence (1e-6 .. 3e-5 seen at 1e-7)
    assert abs(x - X_REF) < 5e-5
    assert abs(lam - LAM_REF) < 1e-3
    assert np.max(np.abs(r.y[-1, :4] - PENDULUM_FULL_STATE_T10[:4])) < 2e-4
    drift = np.abs(r["x"] ** 2 + r["y"] ** 2 - 1.0)
    assert drift.max() < 1e-5
    # the velocity constraint itself holds at every step (Newton tolerance)
    assert np.max(np.abs(r["x"] * r["u"] + r["y"] * r["v"])) < 1e-6
    if index2 == "exclude":
        assert r.stats["steps"] <= 1849


def test_pendulum_error_and_drift_fall_with_tolerance():
    errs, drifts = [], []
    for tol in (1e-5, 1e-7, 1e-9):
        r = solve(Pendulum(), 10.0, rtol=tol, atol=tol)
        assert r.status == "success", r.message
        errs.append(abs(r["x"][-1] - X_REF))
        drifts.append(abs(r["x"][-1] ** 2 + r["y"][-1] ** 2 - 1))
    # monotone, and by more than 100x over the four decades (the middle ratio is not: since Newton no
    # longer accepts a first iteration on a rate estimate from an earlier step's matrix, the end error at
    # 1e-5 fell from 2.4e-3 to 1.0e-4, while 1e-7 gives 3.2e-5 (2.2e-5 before) and 1e-9 5.5e-7)
    assert errs[0] > errs[1] > errs[2] and errs[0] > 100 * errs[2], errs
    assert drifts[0] > 5 * drifts[1] and drifts[1] > 5 * drifts[2], drifts


def test_pendulum_lambda_in_error_test_costs_more():
    """Scaling lambda's error by h keeps it in the test: it must still
    succeed, and excluding it must not need more steps."""
    ex = solve(Pendulum(), 10.0, rtol=1e-6, atol=1e-6, index2="exclude")
    sc = solve(Pendulum(), 10.0, rtol=1e-6, atol=1e-6, index2="scale")
    assert ex.success and sc.success
    assert ex.stats["steps"] <= sc.stats["steps"]


def test_slider_crank_first_step_and_end_values():
    """IDA, DASSL and DASKR fail at the first step (Hairer & Wanner II, VII.1; the Test Set for IVP Solvers, Mazzia & Magherini, release 2.4)."""
    d = SliderCrank()
    first = solve(d, 1e-6, rtol=1e-6, atol=1e-6)
    assert first.status == "success", first.message
    assert first.stats["steps"] >= 1
    r = solve(SliderCrank(), 0.1, rtol=1e-6, atol=1e-6)
    assert r.status == "success", r.message
    # positions at t = 0.1: phi1, phi2, x3 to 5 digits, the small elastic modes to ~3
    assert scd(r.y[-1, :3], d.reference.y[:3]) > 4.0
    assert scd(r.y[-1, :7], d.reference.y) > 2.5


def test_slider_crank_tight_tolerance():
    """At 1e-8 the start needs steps of ~1e-15, where the index-2 Newton
    corrections carry roundoff ~ uround / h^2: the solver must get through
    (it relaxes the index-2 Newton weights after such a failure)."""
    d = SliderCrank()
    r = solve(d, 0.1, rtol=1e-8, atol=1e-8)
    assert r.status == "success", r.message
    assert scd(r.y[-1, :7], d.reference.y) > 3.0


def test_car_axis():
    d = CarAxis()
    # at 5e-7: 2.60 digits in 1,084 steps (at 1e-6 2.36 in 951 steps; 2.76 in 1,253 steps before
    # Newton stopped accepting first iterations on an earlier step's rate estimate: the same
    # work-precision curve, shifted along the tolerance)
    r = solve(d, 3.0, rtol=5e-7, atol=5e-7)
    assert r.status == "success", r.message
    assert scd(r.y[-1, d.reference.indices], d.reference.y) > 2.5
