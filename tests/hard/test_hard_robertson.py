"""Robertson's DAE (Robertson 1966; Hairer & Wanner II, IV.1) over [0, 4e10]: stiffness, a huge
time span, and the atol trap."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset import Robertson, mescd

from .checks import assert_finished, assert_steps_sound

T_END = 4e10


@pytest.mark.parametrize("rtol", [1e-4, 1e-6, pytest.param(1e-8, marks=pytest.mark.slow)])
def test_robertson_error_scales_with_the_tolerance(rtol):
    p = Robertson()
    atol = rtol * np.array([1e-4, 1e-10, 1e-4])  # the test set's weights
    res = solve(p, T_END, rtol=rtol, atol=atol)
    assert_finished(res)
    # mixed error |y - yref| / (atol/rtol + |yref|) within 10 rtol: mescd >= digits - 1
    assert mescd(res.y[-1], p.reference.y, rtol, atol) >= -np.log10(rtol) - 1.0
    # the first step is tiny (y2' is huge relative to atol(y2)); from there h only grows
    assert_steps_sound(res, floor=1e-16)
    assert np.all(res.y >= -10 * atol), "a concentration went negative beyond atol"
    # mass conservation y1 + y2 + y3 = 1 is an equation of the DAE: it holds at every step
    # to the Newton tolerance (a fraction of the error weight rtol |y3| + atol(y3))
    assert np.abs(res.y.sum(axis=1) - 1.0).max() <= rtol


@pytest.mark.parametrize("rtol", [1e-4, 1e-6])
def test_robertson_atol_trap_is_survived(rtol):
    """atol = 1e-6 for every component: y2 (at most 3.7e-5, 2e-13 at the end)
    and y1 (5e-8 at the end) are barely or not controlled. A solver with a
    finite-difference Jacobian crawls (about 51,600 steps) and ends with
    y1 near 8.7e-6; a sound one stays within its tolerance of the reference."""
    p = Robertson()
    res = solve(p, T_END, rtol=rtol, atol=1e-6)
    assert_finished(res)
    err = np.abs(res.y[-1] - p.reference.y)
    assert np.all(err <= 10 * (rtol * np.abs(p.reference.y) + 1e-6)), err
    assert abs(res.y[-1, 0] - 8.7e-6) > 1e-6  # not the trapped answer
    assert res.stats["steps"] < 5000, res.stats  # no crawl
    assert np.all(res.y >= -10e-6)
    assert_steps_sound(res, floor=1e-9)


def test_robertson_atol_trap_on_y2_alone_warns_or_copes():
    """atol(y2) = 1e-6 alone, the others at the test set's weights: y1 and y3
    stay controlled; y2 is not, and the solver either gets it right or says so."""
    p = Robertson()
    rtol = 1e-6
    atol = np.array([1e-10, 1e-6, 1e-10])
    res = solve(p, T_END, rtol=rtol, atol=atol)
    assert_finished(res)
    ref = p.reference.y
    ratio = np.abs(res.y[-1] - ref) / (rtol * np.abs(ref) + atol)  # error in units of its weight
    assert ratio[0] <= 100 and ratio[2] <= 100, ratio
    assert ratio[1] <= 100 or "atol is larger than the solution" in res.message, (ratio, res.message)
