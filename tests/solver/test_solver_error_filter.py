"""The filtered error estimate (solve(error_filter=True); Shampine 1980, as in RADAU5)."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow.solver.bdf import BDF, OK

from .problems import Oscillator


def test_filtered_estimate_is_the_iteration_matrix_applied_to_the_correction():
    # P e = (dF/dy + cj dF/dy')^-1 cj dF/dy' e, checked against a dense solve of its own
    dae = Oscillator(w=50.0, with_energy=False)
    bdf = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=1e-8, error_filter=True)
    for _ in range(20):
        assert bdf.step() == OK
    e = np.array([1e-6, -3e-5])
    filtered, fphi = bdf._filtered(e, bdf.k)
    jy, jyp = (m.toarray() for m in dae.jacobians(bdf.t, bdf.y, bdf.yp))
    c = bdf.cjold
    np.testing.assert_allclose(filtered, np.linalg.solve(jy + c * jyp, c * jyp @ e), rtol=1e-12, atol=1e-20)
    for j, v in fphi.items():
        np.testing.assert_allclose(v, np.linalg.solve(jy + c * jyp, c * jyp @ bdf.phi[j]), rtol=1e-10,
                                   atol=1e-14 * np.abs(bdf.phi[j]).max())


def test_filter_shrinks_only_the_stiff_part():
    # y' = lambda y: P = cj / (cj - lambda); near 1 for h |lambda| << 1, ~ 1 / (h |lambda|) when stiff
    dae = Oscillator(w=1.0, with_energy=False)
    bdf = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, error_filter=True)
    assert bdf.step() == OK
    c = bdf.cjold
    filtered, _ = bdf._filtered(np.array([1.0, 0.0]), bdf.k)
    # eigenvalues +-i: |P| = c / |c - i| on each mode
    assert np.linalg.norm(filtered) == pytest.approx(c / abs(c - 1j), rel=1e-9)


@pytest.mark.parametrize("error_filter", [False, True])
def test_filtered_run_is_as_accurate_on_a_resolved_oscillation(error_filter):
    # x = cos(w t): nothing here is stiff, so the filter changes nothing the tolerance cares about
    dae = Oscillator(w=2.0, with_energy=True)
    res = solve(dae, 10.0, rtol=1e-7, atol=1e-9, error_filter=error_filter)
    assert res.success, res.message
    assert res.stats["error_filter"] is error_filter
    assert np.abs(res.y - dae.exact(res.t)).max() < 1e-4
