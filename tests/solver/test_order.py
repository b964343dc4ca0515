"""Order of accuracy: error against tolerance, and order k at a fixed step."""

import numpy as np
import pytest

from bondflow.solver import BDF, solve

from .problems import Oscillator


def test_error_falls_with_tolerance():
    """Global error against tolerance for the oscillator with its algebraic
    energy. DASSL controls the error per step, so at order k the global
    error goes as tol^(k/(k+1)): a log-log slope between 2/3 (k = 2) and
    5/6 (k = 5); allow 0.6 to 1.1. And the global error stays below
    10 x (number of steps) x tol, the bound error-per-step control gives."""
    tols = [1e-4, 1e-6, 1e-8, 1e-10]
    errs, steps = [], []
    for tol in tols:
        d = Oscillator(w=2.0)
        r = solve(d, 10.0, rtol=tol, atol=tol)
        assert r.status == "success", r.message
        errs.append(np.max(np.abs(r.y - d.exact(r.t))))
        steps.append(r.stats["steps"])
    slope = np.polyfit(np.log10(tols), np.log10(errs), 1)[0]
    assert 0.6 < slope < 1.1, (slope, errs)
    assert all(e < 10 * n * t for e, n, t in zip(errs, steps, tols)), (errs, steps)
    # variable order: steps grow far slower than the 1/tol^(1/1) of BDF1
    assert steps[-1] < 20 * steps[0], steps


@pytest.mark.parametrize("max_order", [1, 2, 3])
def test_max_order_is_respected_and_costs_steps(max_order):
    d = Oscillator(with_energy=False)
    low = solve(d, 5.0, rtol=1e-6, atol=1e-6, max_order=max_order)
    full = solve(d, 5.0, rtol=1e-6, atol=1e-6)
    assert low.success and full.success
    assert low.stats["steps"] > full.stats["steps"]


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
def test_fixed_order_convergence(k):
    """BDFk at a constant step h from exact starting values: global error
    at t = 1 ~ C h^k (y' = -y, whose past is known exactly)."""
    from bondflow.dae import DAEBase
    import scipy.sparse as sp

    class Decay(DAEBase):
        n = 1
        names = ["d"]
        units = [""]
        kinds = np.zeros(1, dtype=np.int8)
        eq_kinds = np.zeros(1, dtype=np.int8)
        t0 = 0.0
        y0 = np.array([1.0])
        yp0 = np.array([-1.0])

        def residual(self, t, y, yp):
            return yp + y

        def jacobians(self, t, y, yp):
            return sp.identity(1, format="csc"), sp.identity(1, format="csc")

    errs = []
    hs = [0.02, 0.01, 0.005]
    for h in hs:
        b = BDF(Decay(), 0.0, [1.0], [-1.0], 1.0, rtol=1e-13, atol=1e-13, max_order=k)
        past = np.exp(h * np.arange(k + 1))[:, None]  # y(0), y(-h), ..., y(-k h)
        b.set_history(0.0, h, past)
        b.fixed_step = True
        while b.t < 1.0 - 1e-12:
            assert b.step() == 0
            assert b.k_used == k
        errs.append(abs(b.y[0] - np.exp(-1.0)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - k) < 0.25), (k, rates, errs)
