"""The stepper specialised to small systems (bondflow.solver.specialise) against the numpy one.

Both run the rules of bondflow.solver.bdf; the specialised one has them inlined with its vectors as
Python floats, so its sums may run in another order than numpy's. The two must take the same steps
within a small tolerance and reach the same solution within the run's own error tolerance. Checked on
an index-1 oscillator, the index-2 pendulum (INDEX2 excluded and h-scaled), the error filter, the
transistor amplifier (n = 8, the largest with written-out substitutions), the car axis (n = 12) and
fixed steps; and that solve() picks the specialised stepper for small dense systems only. The LU that
it writes out for up to LU_FLOATS_MAX_N unknowns factors with partial pivoting as LAPACK's getrf
does. The specialiser's own rules (one return per block, vector operations as statements) are
checked on small synthetic rules."""

from __future__ import annotations

import ast
import os
import textwrap

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bondflow.dae import INDEX2
from bondflow.solver import BDF, solve
from bondflow.solver import specialise
from bondflow.solver.specialise import LU_FLOATS_MAX_N, SPECIALISE_MAX_N, specialised_stepper
from bondflow_testset import CarAxis, Pendulum, Robertson, Transistor

from .problems import Oscillator


def _run(cls, dae, t_end, **kw):
    s = cls(dae, dae.t0, dae.y0, dae.yp0, t_end, **kw)
    while s.t < t_end:
        assert s.step() == 0, s.message
    return s


def _close_counts(a: int, b: int) -> bool:
    """Counters of two steppers whose step decisions may differ where an estimate sits at a threshold
    to roundoff: within 2 % (and 2)."""
    return abs(a - b) <= max(2, 0.02 * max(a, b))


def _masked_pendulum() -> Pendulum:
    """The pendulum with its x-velocity left out of the error test (``error_test``)."""
    p = Pendulum()
    p.error_test = np.array([True, True, False, True, True])
    return p


CASES = {
    "oscillator": (lambda: Oscillator(w=2.0), 10.0, {"rtol": 1e-6, "atol": 1e-8}),
    "pendulum, INDEX2 excluded": (Pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6}),
    "pendulum, INDEX2 scaled by h": (Pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6, "index2": "scale"}),
    "pendulum, a mask, INDEX2 excluded": (_masked_pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6}),
    "pendulum, a mask, INDEX2 scaled by h": (_masked_pendulum, 3.0, {"rtol": 1e-5, "atol": 1e-6, "index2": "scale"}),
    "oscillator, filtered estimate": (lambda: Oscillator(w=2.0), 10.0, {"rtol": 1e-6, "atol": 1e-8,
                                                                       "error_filter": True}),
    "transistor (n = 8)": (Transistor, 0.01, {"rtol": 1e-5, "atol": 1e-6}),
    "car axis (n = 12: LAPACK's substitutions)": (CarAxis, 0.5, {"rtol": 1e-5, "atol": 1e-6}),
    "oscillator, order <= 2, max step": (lambda: Oscillator(w=1.0, with_energy=False), 5.0,
                                         {"rtol": 1e-5, "atol": 1e-7, "max_order": 2, "max_step": 0.05}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_same_steps_and_solution_as_the_numpy_stepper(case):
    make, t_end, kw = CASES[case]
    dae = make()
    a = _run(BDF, dae, t_end, **kw)
    b = _run(specialised_stepper(dae.n), make(), t_end, **kw)
    assert type(b).__name__ == f"BDF{dae.n}" and isinstance(b, specialise.FloatBDF)
    for name in ("nst", "nre", "nje", "nlu", "netf", "ncfn", "nni"):
        assert _close_counts(getattr(a, name), getattr(b, name)), name
    # the same solution within the run's error tolerance (both are within it of the true solution);
    # an INDEX2 variable, outside the error control, within the tolerance amplified by ~1/h
    keep = np.asarray(dae.kinds) != INDEX2
    tol = 10 * (kw["rtol"] * np.abs(a.y) + kw["atol"])
    assert np.all(np.abs(b.y - a.y)[keep] <= tol[keep])
    assert np.all(np.abs(b.y - a.y)[~keep] <= 1e3 * tol[~keep])
    # the dense output over the last step, likewise
    assert b.phi.shape == a.phi.shape
    ts = np.linspace(b.t - b.h_used, b.t, 5)
    (ya, _), (yb, _) = a.interpolate(np.clip(ts, a.t - a.h_used, a.t)), b.interpolate(ts)
    assert np.all(np.abs(yb - ya)[:, keep] <= 10 * tol[keep] + 10 * abs(a.t - b.t) * np.abs(a.yp[keep]))


def test_fixed_order_history_matches_the_numpy_stepper():
    """set_history and fixed steps (the order tests' diagnostics) on the specialised stepper."""
    dae = Oscillator(with_energy=False)
    h, k = 0.01, 3
    ts = -h * np.arange(k + 1)
    past = np.stack([np.cos(ts), -np.sin(ts)], axis=1)
    runs = []
    for cls in (BDF, specialised_stepper(2)):
        s = cls(dae, 0.0, past[0], [0.0, -1.0], 1.0, rtol=1e-12, atol=1e-12, max_order=k)
        s.set_history(0.0, h, past)
        s.fixed_step = True
        for _ in range(50):
            assert s.step() == 0 and s.k_used == k
        runs.append(s.y)
    # fixed steps: the same arithmetic up to the order of sums, over 50 steps
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-12, atol=1e-14)
    assert abs(runs[1][0] - np.cos(0.5)) < 1e-6  # (BDF3 at h = 0.01: ~1e-7)


def test_a_zero_weight_denominator_gives_an_infinite_weight_in_both_steppers():
    dae = Oscillator(with_energy=False)  # v(0) = 0 with atol 0: rtol |v| + atol = 0
    with np.errstate(divide="ignore"):
        a = BDF(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=0.0)
    b = specialised_stepper(2)(dae, 0.0, dae.y0, dae.yp0, 1.0, rtol=1e-6, atol=0.0)
    assert np.isinf(a.iw[1]) and np.isinf(b.iw[1])
    np.testing.assert_allclose(b.iw[0], a.iw[0], rtol=1e-15)


def test_solve_picks_the_specialised_stepper_for_small_dense_systems():
    assert solve(Oscillator(), 1.0).stats["stepper"] == "specialised"
    assert solve(Oscillator(), 1.0, linear_solver="sparse").stats["stepper"] == "numpy"
    big = Transistor()
    assert big.n <= SPECIALISE_MAX_N
    assert solve(big, 1e-3, rtol=1e-4, atol=1e-6).stats["stepper"] == "specialised"


class _ArraysOnly:
    """A DAE seen without its fast paths (bondflow.dae.FastPaths): the residual on arrays only."""

    def __init__(self, dae):
        self._dae = dae

    def __getattr__(self, name):
        if name == "fast":
            raise AttributeError(name)
        return getattr(self._dae, name)


@pytest.mark.parametrize("make", [Robertson, Pendulum, Transistor, CarAxis])
def test_the_residual_on_floats_is_the_residual_and_the_stepper_uses_it(make):
    dae = make()
    rng = np.random.default_rng(3)
    for _ in range(5):
        y, yp = dae.y0 + rng.normal(size=dae.n) * 0.1, dae.yp0 + rng.normal(size=dae.n)
        f = dae.residual(0.37, y, yp)
        # (math's and numpy's exp, sin, ... may differ in the last bit)
        np.testing.assert_allclose(dae.residual_floats(0.37, y.tolist(), yp.tolist()), f,
                                   rtol=1e-13, atol=1e-13 * np.abs(f).max())
    t_end = min(float(dae.reference.t_end), {"Robertson": 40.0}.get(make.__name__, 1e9))
    a = _run(specialised_stepper(dae.n), dae, t_end, rtol=1e-5, atol=1e-7)
    b = _run(specialised_stepper(dae.n), _ArraysOnly(make()), t_end, rtol=1e-5, atol=1e-7)
    # (a calls the DAE's own; b a wrapper of the residual on arrays, a plain function)
    assert a._res_floats == dae.residual_floats and getattr(b._res_floats, "__self__", None) is None
    assert _close_counts(a.nst, b.nst)
    keep = np.asarray(dae.kinds) != INDEX2
    np.testing.assert_allclose(b.y[keep], a.y[keep], rtol=1e-4, atol=1e-6)


def test_the_specialised_steppers_are_real_files_for_every_size():
    for n in range(1, SPECIALISE_MAX_N + 1):
        cls = specialised_stepper(n)
        path = cls._steps.__code__.co_filename
        assert os.path.isfile(path), path
        text = open(path, encoding="utf-8").read()
        assert f"class BDF{n}(FloatBDF)" in text and "Generated: do not edit" in text
        ast.parse(text)  # (a module a reader can open)
    # the file holds the rules: their constants and messages, the state as locals
    text = open(specialised_stepper(3)._steps.__code__.co_filename, encoding="utf-8").read()
    assert "st_h = self.h" in text and "fell below the minimum" in text and "self._v_" not in text


# --- the specialiser's conventions -------------------------------------------------------------
def _inline(source: str) -> list[ast.stmt]:
    tree = ast.parse(source)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef))
    return specialise._Inliner({f.name: f for f in cls.body if isinstance(f, ast.FunctionDef)}).body("_steps")


def test_a_block_is_inlined_with_its_parameters_bound_and_its_names_kept_apart(monkeypatch):
    monkeypatch.setattr(specialise, "BLOCKS", ("_twice",))
    body = _inline("""
class R:
    def _steps(self, x):
        y = 1
        z = self._twice(x + y)
        return z + y
    def _twice(self, v):
        y = 2 * v
        return y
""")
    ns: dict = {}
    exec(compile(ast.fix_missing_locations(ast.Module(
        [ast.FunctionDef("f", ast.arguments([], [ast.arg("x")], None, [], [], None, []), body, [])], [])),
        "<test>", "exec"), ns)  # noqa: S102 - the test runs the inlined text it built
    assert ns["f"](3) == 2 * (3 + 1) + 1  # (the block's y did not overwrite the caller's)


@pytest.mark.parametrize("bad, why", [
    ("""
class R:
    def _steps(self):
        a = self._b()
        return a
    def _b(self):
        if self.x:
            return 1
        return 2
""", "one return"),
    ("""
class R:
    def _steps(self):
        return self._b() + 1
    def _b(self):
        return 1
""", "inside expressions"),
])
def test_the_specialiser_refuses_rules_it_cannot_inline(monkeypatch, bad, why):
    monkeypatch.setattr(specialise, "BLOCKS", ("_b",))
    tree = ast.parse(bad)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef))
    monkeypatch.setattr(specialise, "_rules_functions",
                        lambda: {f.name: f for f in cls.body if isinstance(f, ast.FunctionDef)})
    with pytest.raises(SyntaxError, match=why):
        specialise.stepper_source(2)


def test_a_vector_operation_inside_an_expression_is_refused():
    with pytest.raises(SyntaxError, match="statement of its own"):
        specialise._check_operations(ast.parse("x = 1 + self._v_predict(k)").body)


def test_no_method_outside_the_rules_touches_the_rules_state():
    """The vector operations and the steppers' helpers get what they need of the state as arguments:
    the specialised stepper holds the state in locals while it steps."""
    import inspect

    from bondflow.solver import bdf, vectors

    for cls in (vectors.ArrayVectors, specialise.FloatBDF):
        for name, fn in vars(cls).items():
            if not callable(fn) or name in bdf.BLOCKS or name.startswith("__"):
                continue
            src = inspect.getsource(fn)
            used = {a.attr for a in ast.walk(ast.parse(textwrap.dedent(src)))
                    if isinstance(a, ast.Attribute) and isinstance(a.value, ast.Name) and a.value.id == "self"}
            assert not used & set(bdf.STATE), (cls.__name__, name, used & set(bdf.STATE))


# --- the LU of small matrices in float code (LU_FLOATS_MAX_N) ---------------------------------
def _lu_of(a: np.ndarray):
    n = a.shape[0]
    return specialised_stepper(n)._lu_floats(None, a.ravel(order="F").tolist())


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
            np.testing.assert_allclose(L, np.tril(lu, -1) + np.eye(n), rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(U, np.triu(lu), rtol=1e-12, atol=1e-14)
    # of two rows with equal |pivot| the first stays (as idamax picks it)
    assert _factors(_lu_of(np.array([[2.0, 1.0], [-2.0, 3.0]])), 2)[0] == [0, 1]
    assert _lu_of(np.array([[1.0, 2.0], [2.0, 4.0]])) is None  # singular
    assert _lu_of(np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 1.0], [0.0, 0.0, 3.0]])) is None  # zero column
    for bad in (np.nan, np.inf):
        a = rng.standard_normal((4, 4))
        a[3, 1] = bad
        assert _lu_of(a) is None
