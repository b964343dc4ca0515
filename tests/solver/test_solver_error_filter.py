"""The filtered error estimate (solve(error_filter=True); Shampine 1980, as in RADAU5)."""

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import DIFFERENTIAL, DAEBase

from bondflow.solver import solve
from bondflow.solver.bdf import BDF, OK
from bondflow.solver.vectors import filtered_rows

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


class MassOscillator(DAEBase):
    """M y' = K y with a non-symmetric mass matrix M (so a transposed dF/dy' would show); Jacobians
    as scipy.sparse or as numpy arrays."""

    def __init__(self, dense: bool) -> None:
        self.dense = dense
        self.n = 2
        self.names, self.units = ["m.x", "m.v"], ["m", "m/s"]
        self.kinds = np.array([DIFFERENTIAL, DIFFERENTIAL], dtype=np.int8)
        self.eq_kinds = self.kinds.copy()
        self.M = np.array([[1.0, 0.5], [0.0, 2.0]])
        self.K = np.array([[0.0, 1.0], [-400.0, 0.0]])
        self.t0, self.y0 = 0.0, np.array([1.0, 0.0])
        self.yp0 = np.linalg.solve(self.M, self.K @ self.y0)

    def residual(self, t, y, yp):
        return self.M @ yp - self.K @ y

    def jacobians(self, t, y, yp):
        if self.dense:
            return -self.K, self.M.copy()
        return sp.csc_matrix(-self.K), sp.csc_matrix(self.M)


@pytest.mark.parametrize("dense", [False, True])
def test_filter_with_a_non_symmetric_mass_matrix(dense):
    dae = MassOscillator(dense)
    bdf = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=1e-8, error_filter=True)
    for _ in range(10):
        assert bdf.step() == OK
    e = np.array([2e-6, -7e-5])
    filtered, _ = bdf._filtered(e, bdf.k)
    c = bdf.cjold
    np.testing.assert_allclose(filtered, np.linalg.solve(-dae.K + c * dae.M, c * dae.M @ e), rtol=1e-12)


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


# --- error_filter="auto" (the default where the model does not ask): on once error-test failures come at
# more than one a step in two (bdf.AUTO_FILTER_RATE)

@pytest.mark.parametrize("rtol, max_steps, filter_needed", [(1e-2, 1000, True), (1e-10, 20_000, False)])
def test_auto_filter_breaks_the_transistors_failure_cycle(rtol, max_steps, filter_needed):
    # unfiltered, the transistor amplifier fails every other step at 1e-2 (1,346 steps, 698 failed): "auto"
    # switches the filter on there (597 steps). At 1e-10 it can fall into an order-1 cycle (a grown step's
    # estimate ~60x what its order predicts, a failure, the step shrinks again: 213,367 steps and 400,363
    # LUs in the 21:05 sweep, numpy 2.4); whether it does follows the last bits (numpy 2.5 / scipy 1.18
    # run it without), so there the test asks only that the run is cheap and accurate, as "auto" makes it
    # (11,047 steps with numpy 2.4, the filter on from t = 0.024 s)
    from bondflow_testset import Transistor, scd

    p = Transistor()
    res = solve(p, 0.2, rtol=rtol, atol=rtol, t_eval=[0.2], max_steps=max_steps)
    assert res.success, res.message
    if filter_needed:
        assert res.stats["error_filter"] and res.stats["error_filter_from"] is not None
    assert res.stats["failed_steps"] < 0.2 * res.stats["steps"]
    # as accurate as the tolerance asks (the reference is Radau at rtol 1e-13)
    ref = p.reference
    assert scd(ref.select(res.y[-1]), ref.y) > -np.log10(rtol) - 1.5


@pytest.mark.parametrize("rtol", [1e-4, 1e-8])
def test_auto_filter_stays_off_where_the_error_test_passes(rtol):
    from bondflow_testset import Pendulum, Robertson

    for make in (Robertson, Pendulum):
        auto = solve(make(), 2.0, rtol=rtol, atol=rtol, t_eval=[2.0])
        off = solve(make(), 2.0, rtol=rtol, atol=rtol, t_eval=[2.0], error_filter=False)
        assert auto.stats["error_filter"] is False and auto.stats["error_filter_from"] is None
        for key in ("steps", "failed_steps", "nre", "nlu"):
            assert auto.stats[key] == off.stats[key]
        np.testing.assert_array_equal(auto.y[-1], off.y[-1])


def test_error_filter_takes_only_true_false_auto_or_a_number_of_passes():
    dae = Oscillator(w=1.0, with_energy=False)
    for bad in ("on", 9, 1.5):
        with pytest.raises(ValueError, match="error_filter must be True, False, 'auto' or the number of filter passes"):
            BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, error_filter=bad)


@pytest.mark.parametrize("passes", [2, 5])
def test_the_filter_applied_p_times_is_its_power(passes):
    """P^p v = P (P (... P v)): p passes of the filter on the same matrix."""
    dae = Oscillator(w=3.0)
    runs = {}
    for p in (1, passes):
        b = BDF(dae, 0.0, dae.y0, dae.yp0, 10.0, rtol=1e-6, atol=1e-8, error_filter=p)
        for _ in range(30):
            assert b.step() == 0
        runs[p] = b
    b1, bp = runs[1], runs[passes]
    v = np.random.default_rng(1).standard_normal((3, dae.n))
    bp.lin, bp._jyp, bp._matrix_cj = b1.lin, b1._jyp, b1._matrix_cj  # (the same matrix for both)
    once = v
    for _ in range(passes):
        once = b1._filter(once)
    np.testing.assert_allclose(bp._filter(v), once, rtol=1e-12, atol=1e-14)
    assert b1.filter_passes == 1 and bp.filter_passes == passes


def test_the_filter_skips_the_row_of_an_order_the_step_cannot_rise_to():
    """At the highest order allowed the order selection reads no estimate of order k + 1, so its
    row of the history is not filtered (a solve per pass saved)."""
    assert filtered_rows(2, 5) == [1, 2, 3]
    assert filtered_rows(2, 2) == [1, 2]
    assert filtered_rows(1, 1) == [1]
