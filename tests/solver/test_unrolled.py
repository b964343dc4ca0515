"""The generated stepper of small systems (bondflow.solver.unrolled) against the numpy one.

Both run BDF's rules; only the vector operations differ (straight-line float code against numpy
calls), so on problems whose step sequence does not hinge on the last bits the two take the same
steps, residuals, matrices and LUs and reach the same values to roundoff. Checked on an index-1
oscillator, the index-2 pendulum (INDEX2 excluded and h-scaled), the error filter, the transistor
amplifier (n = 8, the largest with written-out substitutions), the car axis (n = 12) and fixed
steps; and that solve() picks the generated stepper for small dense systems only. The LU that it
writes out for up to LU_FLOATS_MAX_N unknowns factors with partial pivoting as LAPACK's getrf does."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bondflow.dae import INDEX2
from bondflow.reference import CarAxis, Pendulum, Robertson, Transistor
from bondflow.solver import BDF, solve
from bondflow.solver.unrolled import LU_FLOATS_MAX_N, UNROLLED_MAX_N, unrolled_bdf

from .problems import Oscillator


def _run(cls, dae, t_end, **kw):
    s = cls(dae, dae.t0, dae.y0, dae.yp0, t_end, **kw)
    while s.t < t_end:
        assert s.step() == 0, s.message
    return s


def _counters(s):
    return s.nst, s.nre, s.nje, s.nlu, s.netf, s.ncfn, s.nni


CASES = {
    "oscillator": (lambda: Oscillator(w=2.0), 10.0, {"rtol": 1e-6, "atol": 1e-8}),
    "pendulum, INDEX2 excluded": (Pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6}),
    "pendulum, INDEX2 scaled by h": (Pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6, "index2": "scale"}),
    "oscillator, filtered estimate": (lambda: Oscillator(w=2.0), 10.0, {"rtol": 1e-6, "atol": 1e-8,
                                                                       "error_filter": True}),
    "transistor (n = 8)": (Transistor, 0.01, {"rtol": 1e-5, "atol": 1e-6}),
    "car axis (n = 12: LAPACK's substitutions)": (CarAxis, 0.5, {"rtol": 1e-5, "atol": 1e-6}),
    "oscillator, order <= 2, max step": (lambda: Oscillator(w=1.0, with_energy=False), 5.0,
                                         {"rtol": 1e-5, "atol": 1e-7, "max_order": 2, "max_step": 0.05}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_same_steps_and_values_as_the_numpy_stepper(case):
    make, t_end, kw = CASES[case]
    dae = make()
    a = _run(BDF, dae, t_end, **kw)
    b = _run(unrolled_bdf(dae.n), make(), t_end, **kw)
    assert type(b).__name__ == f"UnrolledBDF{dae.n}"
    assert _counters(b) == _counters(a)
    # values to roundoff; an INDEX2 variable (outside the error control) and every y' to roundoff
    # amplified by the conditioning (~1/h for index 2)
    keep = np.asarray(dae.kinds) != INDEX2
    assert np.all(np.abs(b.y - a.y)[keep] <= 1e-9 * np.abs(a.y[keep]) + 1e-12)
    assert np.all(np.abs(b.y - a.y)[~keep] <= 1e-6 * np.abs(a.y[~keep]) + 1e-9)
    assert np.all(np.abs(b.yp - a.yp)[keep] <= 1e-8 * np.abs(a.yp[keep]) + 1e-10)
    # the history and the dense output match too
    assert b.phi.shape == a.phi.shape
    ts = np.linspace(a.t - a.h_used, a.t, 5)
    (ya, _), (yb, _) = a.interpolate(ts), b.interpolate(ts)
    assert np.allclose(yb[:, keep], ya[:, keep], rtol=1e-9, atol=1e-12)
    assert np.allclose(yb[:, ~keep], ya[:, ~keep], rtol=1e-6, atol=1e-9)


def test_fixed_order_history_is_the_numpy_steppers():
    """set_history and fixed steps (the order tests' diagnostics) on the generated stepper."""
    dae = Oscillator(with_energy=False)
    h, k = 0.01, 3
    ts = -h * np.arange(k + 1)
    past = np.stack([np.cos(ts), -np.sin(ts)], axis=1)
    runs = []
    for cls in (BDF, unrolled_bdf(2)):
        s = cls(dae, 0.0, past[0], [0.0, -1.0], 1.0, rtol=1e-12, atol=1e-12, max_order=k)
        s.set_history(0.0, h, past)
        s.fixed_step = True
        for _ in range(50):
            assert s.step() == 0 and s.k_used == k
        runs.append(s.y)
    assert np.allclose(runs[0], runs[1], rtol=1e-12, atol=1e-14)
    assert abs(runs[1][0] - np.cos(0.5)) < 1e-6  # (BDF3 at h = 0.01: ~1e-7)


def test_a_zero_weight_denominator_gives_an_infinite_weight_as_numpy_does():
    dae = Oscillator(with_energy=False)  # v(0) = 0 with atol 0: rtol |v| + atol = 0
    with np.errstate(divide="ignore"):
        a = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=0.0)
    b = unrolled_bdf(2)(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=0.0)
    assert np.array_equal(a.iw, b.iw) and np.isinf(b.iw[1])


def test_solve_picks_the_generated_stepper_for_small_dense_systems():
    assert solve(Oscillator(), 1.0).stats["stepper"] == "unrolled"
    assert solve(Oscillator(), 1.0, linear_solver="sparse").stats["stepper"] == "numpy"
    big = Transistor()
    assert big.n <= UNROLLED_MAX_N
    assert solve(big, 1e-3, rtol=1e-4, atol=1e-6).stats["stepper"] == "unrolled"


class _ArraysOnly:
    """A DAE seen without its optional residual on floats (DAE protocol item 12)."""

    def __init__(self, dae):
        self._dae = dae

    def __getattr__(self, name):
        if name == "residual_floats":
            raise AttributeError(name)
        return getattr(self._dae, name)


@pytest.mark.parametrize("make", [Robertson, Pendulum, Transistor, CarAxis])
def test_the_residual_on_floats_is_the_residual_and_the_stepper_uses_it(make):
    dae = make()
    rng = np.random.default_rng(3)
    for _ in range(5):
        y, yp = dae.y0 + rng.normal(size=dae.n) * 0.1, dae.yp0 + rng.normal(size=dae.n)
        assert np.array_equal(np.array(dae.residual_floats(0.37, y.tolist(), yp.tolist())), dae.residual(0.37, y, yp))
    t_end = min(float(dae.reference.t_end), {"Robertson": 40.0}.get(make.__name__, 1e9))
    a = _run(unrolled_bdf(dae.n), dae, t_end, rtol=1e-5, atol=1e-7)
    b = _run(unrolled_bdf(dae.n), _ArraysOnly(make()), t_end, rtol=1e-5, atol=1e-7)
    # (a calls the DAE's own; b, a wrapper of the residual on arrays, a plain function)
    assert a._res_floats == dae.residual_floats and getattr(b._res_floats, "__self__", None) is None
    assert _counters(a) == _counters(b) and np.array_equal(a.y, b.y)


# --- the LU of small matrices in float code (LU_FLOATS_MAX_N) ---------------------------------
def _lu_of(a: np.ndarray):
    n = a.shape[0]
    return unrolled_bdf(n)._lu_floats(None, a.ravel(order="F").tolist())


def _factors(entries: list, n: int):
    """(row order, L, U) from the LU's entries as the step's code reads them (_lu_names)."""
    order, rest = entries[:n], entries[n:]
    low, up = rest[: n * (n - 1) // 2], rest[n * (n - 1) // 2:]
    L, U = np.eye(n), np.zeros((n, n))
    k = 0
    for i in range(n):
        for j in range(i):
            L[i, j] = low[k]
            k += 1
    k = 0
    for i in range(n):
        for j in range(i, n):
            U[i, j] = up[k]
            k += 1
    return order, L, U


@given(st.integers(1, LU_FLOATS_MAX_N).flatmap(lambda n: st.lists(
    st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False), min_size=n * n, max_size=n * n)))
def test_the_float_lu_factors_with_partial_pivoting(values):
    n = int(round(len(values) ** 0.5))
    a = np.array(values).reshape((n, n), order="F")
    entries = _lu_of(a)
    if entries is None:  # a zero pivot: only a singular (or numerically singular) matrix
        assert np.linalg.matrix_rank(a) < n or np.linalg.cond(a) > 1e12
        return
    order, L, U = _factors(entries, n)
    assert sorted(order) == list(range(n))
    # P A = L U to roundoff, and partial pivoting's multipliers are at most 1 in magnitude
    assert np.allclose(a[order], L @ U, rtol=0, atol=1e-12 * max(1.0, np.abs(a).max()) * n)
    assert np.all(np.abs(L) <= 1.0)


def test_the_float_lu_pivots_as_lapack_and_refuses_singular_or_non_finite_matrices():
    from scipy.linalg.lapack import dgetrf

    rng = np.random.default_rng(7)
    for n in range(1, LU_FLOATS_MAX_N + 1):
        for _ in range(20):
            a = rng.standard_normal((n, n))
            order, L, U = _factors(_lu_of(a), n)
            lu, piv, _ = dgetrf(a)
            o = list(range(n))
            for i, j in enumerate(piv[: n - 1]):
                o[i], o[j] = o[j], o[i]
            assert order == o
            assert np.allclose(np.tril(lu, -1) + np.eye(n), L, rtol=1e-12, atol=1e-14)
            assert np.allclose(np.triu(lu), U, rtol=1e-12, atol=1e-14)
    # of two rows with equal |pivot| the first stays (as idamax picks it)
    assert _factors(_lu_of(np.array([[2.0, 1.0], [-2.0, 3.0]])), 2)[0] == [0, 1]
    assert _lu_of(np.array([[1.0, 2.0], [2.0, 4.0]])) is None  # singular
    assert _lu_of(np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 1.0], [0.0, 0.0, 3.0]])) is None  # zero column
    for bad in (np.nan, np.inf):
        a = rng.standard_normal((4, 4))
        a[3, 1] = bad
        assert _lu_of(a) is None
