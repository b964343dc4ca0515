"""Difference-quotient Jacobians (bondflow.solver.differences) for DAEs that give only a residual.

Robertson and the index-2 pendulum are written here from their equations, with ``residual`` only,
and solved to the published references; the detected patterns are compared with the analytic
ones, the column groups are checked on random patterns, and the differences against the analytic
Jacobians of the shipped reference problems.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from bondflow.dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2, EventAction
from bondflow.solver import consistent_init, solve
from bondflow.solver.differences import (CompletedDAE, DifferenceJacobians, as_pattern, check_dae, column_groups,
                                         complete)
from bondflow_testset import CarAxis, Pendulum, Robertson, Transistor

ROBERTSON_Y = np.array([5.2083451767987e-08, 2.0833381779253e-13, 0.99999994791634])  # t = 4e10
PENDULUM_X, PENDULUM_LAMBDA = 0.2750874625762502, 28.294567206066137  # t = 10, m = L = 1, g = 9.81


class RobertsonResidual:
    """Robertson's kinetics (DAE form), residual only; F returned as a list."""

    def __init__(self) -> None:
        self.n = 3
        self.names = ["y1", "y2", "y3"]
        self.units = ["", "", ""]
        self.kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC])
        self.eq_kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC])
        self.t0 = 0.0
        self.y0 = np.array([1.0, 0.0, 0.0])
        self.yp0 = np.array([-0.04, 0.04, 0.0])

    def residual(self, t, y, yp):
        return [yp[0] + 0.04 * y[0] - 1e4 * y[1] * y[2],
                yp[1] - 0.04 * y[0] + 1e4 * y[1] * y[2] + 3e7 * y[1] ** 2,
                y[0] + y[1] + y[2] - 1.0]


class PendulumResidual:
    """The planar pendulum at index 2 (velocity-level constraint x u + y v = 0), residual only,
    released at rest from (1, 0) with y' unknown (guessed 0)."""

    def __init__(self, g: float = 9.81) -> None:
        self.g = g
        self.n = 5
        self.names = ["x", "y", "u", "v", "lambda"]
        self.units = ["m", "m", "m/s", "m/s", "1/s**2"]
        self.kinds = np.array([DIFFERENTIAL] * 4 + [INDEX2])
        self.eq_kinds = np.array([DIFFERENTIAL] * 4 + [CONSTRAINT])
        self.t0 = 0.0
        self.y0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
        self.yp0 = np.zeros(5)

    def residual(self, t, y, yp):
        x, yy, u, v, lam = y
        return np.array([yp[0] - u, yp[1] - v, yp[2] + lam * x, yp[3] + lam * yy + self.g, x * u + yy * v])


class ResidualOf:
    """A shipped reference problem seen through the minimum attributes and its residual only."""

    def __init__(self, problem) -> None:
        self.problem = problem
        for attr in ("n", "names", "units", "kinds", "eq_kinds", "t0", "y0", "yp0"):
            setattr(self, attr, getattr(problem, attr))

    def residual(self, t, y, yp):
        return self.problem.residual(t, y, yp)


def dense_pattern(rows_cols, n):
    return as_pattern(rows_cols, n).toarray() > 0


# --- the reference solutions ---------------------------------------------------------------------

def test_robertson_with_residual_only_reaches_the_reference():
    rtol, atol = 1e-8, 1e-8 * np.array([1e-4, 1e-10, 1e-4])
    r = solve(RobertsonResidual(), 4e10, rtol=rtol, atol=atol, t_eval=[4e10])
    analytic = solve(Robertson(), 4e10, rtol=rtol, atol=atol, t_eval=[4e10])
    assert r.status == "success", r.message
    err = np.abs(r.y[-1] - ROBERTSON_Y) / ROBERTSON_Y
    # 1e-4: the global error over 4e10 s at rtol 1e-8 is ~7e-6 relative in y1, with the analytic Jacobian
    # too (a Jacobian changes the Newton iteration, not the equations solved); y2 ~ 2e-13 lies below
    # its atol 1e-18 * 1e5 of weight and is not asserted
    assert err[0] < 1e-4 and err[2] < 1e-4, err
    assert abs(r.y[-1, 0] - analytic.y[-1, 0]) < 1e-4 * ROBERTSON_Y[0]
    # no more work than the analytic Jacobian's, but for the differences' evaluations
    assert r.stats["steps"] <= 1.1 * analytic.stats["steps"], (r.stats, analytic.stats)
    assert r.stats["jacobian"].startswith("difference quotients: 3 + 1 column groups on a detected pattern of 9 + 2")
    assert analytic.stats["jacobian"] == "analytic" and analytic.stats["nre_jacobian"] == 0


def test_pendulum_index2_with_residual_only_reaches_the_reference():
    r = solve(PendulumResidual(), 10.0, rtol=1e-8, atol=1e-8, t_eval=[10.0])
    assert r.status == "success", r.message
    # x within 1e-5 m (the analytic Jacobian's run: 2e-6), lambda within 1e-3 1/s^2 of 28.29
    assert abs(r["x"][-1] - PENDULUM_X) < 1e-5
    assert abs(r["lambda"][-1] - PENDULUM_LAMBDA) < 1e-3
    # the consistent initialisation found y' from the guess 0: v' = -g, lambda = 0
    (change,) = r.initial[0].changes
    assert change.name == "v" and change.what == "y'" and abs(change.new + 9.81) < 1e-9
    assert "4 + 1 column groups on a detected pattern of 10 + 4 entries" in r.stats["jacobian"]


# --- patterns and groups -------------------------------------------------------------------------

@pytest.mark.parametrize("mine, shipped", [(RobertsonResidual, Robertson), (PendulumResidual, Pendulum)])
def test_detected_patterns_equal_the_analytic_ones(mine, shipped):
    dae, ref = mine(), shipped()
    dq = DifferenceJacobians(dae, atol=1e-8, rtol=1e-8)
    (ry, cy), (rp, cp) = ref.coo_patterns()
    assert np.array_equal(dq.pattern_y.toarray() > 0, dense_pattern((ry, cy), dae.n))
    assert np.array_equal(dq.pattern_yp.toarray() > 0, dense_pattern((rp, cp), dae.n))
    # two points, each: its residual and n columns of y and of y'
    assert dq.nre_detect == dq.nre == 4 * dae.n + 2


def test_an_entry_that_vanishes_at_y0_is_found_at_the_second_point():
    dq = DifferenceJacobians(RobertsonResidual())
    # dF1/dy2 = -1e4 y3 and dF1/dy3 = -1e4 y2 are 0 at y0 = (1, 0, 0)
    jy, _ = Robertson().jacobians(0.0, np.array([1.0, 0, 0]), np.zeros(3))
    assert jy.toarray()[0, 1] == 0.0 and jy.toarray()[0, 2] == 0.0
    assert dq.pattern_y.toarray()[0, 1] and dq.pattern_y.toarray()[0, 2]


@st.composite
def patterns(draw):
    n = draw(st.integers(1, 40))
    density = draw(st.floats(0.0, 0.5))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    return sp.random(n, n, density=density, format="csc", random_state=np.random.default_rng(seed))


@settings(max_examples=60, deadline=None)
@given(patterns())
def test_column_groups_share_no_row(p):
    groups = column_groups(p)
    mask = p.toarray() != 0
    nonempty = mask.any(axis=0)
    assert np.array_equal(groups >= 0, nonempty)  # every column with entries is perturbed, no other
    for g in range(groups.max(initial=-1) + 1):
        assert mask[:, groups == g].sum(axis=1).max() <= 1  # no row is hit twice within a group
    if nonempty.any():
        # at least the longest row's entries (each needs its own group), at most the greedy bound
        neighbours = ((mask.T.astype(int) @ mask.astype(int)) > 0).sum(axis=1) - 1
        assert mask.sum(axis=1).max() <= groups.max() + 1 <= neighbours.max() + 1


def test_a_banded_pattern_needs_its_bandwidth_of_groups_at_any_size():
    for n in (10, 1000):
        band = sp.diags([np.ones(n - 1), np.ones(n), np.ones(n - 1)], [-1, 0, 1], format="csc")
        assert column_groups(band).max() + 1 == 3


class Affine:
    """F = A y + B y' - b(t) with random sparse A, B: the differences are exact up to rounding."""

    def __init__(self, n: int, seed: int) -> None:
        rng = np.random.default_rng(seed)
        self.n = n
        self.names = [f"x{i}" for i in range(n)]
        self.units = [""] * n
        self.kinds = np.zeros(n, dtype=np.int8)
        self.eq_kinds = np.zeros(n, dtype=np.int8)
        self.t0 = 0.0
        self.y0 = rng.standard_normal(n)
        self.yp0 = rng.standard_normal(n)
        self.A = sp.random(n, n, density=0.08, format="csr", random_state=rng) + sp.eye(n)
        self.B = sp.random(n, n, density=0.03, format="csr", random_state=rng) + sp.eye(n)

    def residual(self, t, y, yp):
        return self.A @ y + self.B @ yp - np.sin(t)


def test_differences_of_an_affine_dae_are_its_matrices():
    dae = Affine(80, 3)
    dq = DifferenceJacobians(dae, floor=1.0)  # (the variables' scale: increments >= 1.5e-8)
    y, yp = dae.y0 * 3.0, dae.yp0 - 1.0
    jy, jyp = dq.jacobians(0.3, y, yp)
    # rounding only: uround times a row's terms (~10) over the increment, 2e-16 * 10 / 1.5e-8 ~ 1.5e-7
    assert np.abs(jy.toarray() - dae.A.toarray()).max() < 1e-6
    assert np.abs(jyp.toarray() - dae.B.toarray()).max() < 1e-6
    m = dq.jacobian(0.3, y, yp, 50.0)
    assert np.abs(m.toarray() - (dae.A + 50.0 * dae.B).toarray()).max() < 1e-6 * 50
    assert np.array_equal(dq.iteration_matrix_dense(0.3, y, yp, 50.0), m.toarray())
    # sparse patterns need few groups: far fewer residual evaluations than 2n per Jacobian
    assert dq.n_groups_y + dq.n_groups_yp < 0.5 * dae.n


@pytest.mark.parametrize("problem", [Transistor, CarAxis], ids=["transistor", "car_axis"])
def test_differences_match_the_analytic_jacobians_of_the_reference_problems(problem):
    p = problem()
    dq = DifferenceJacobians(ResidualOf(p), atol=1e-6, rtol=1e-6)
    rng = np.random.default_rng(7)
    (ry, cy), (rp, cp) = p.coo_patterns()
    for y, yp in [(p.y0, p.yp0), (p.y0 * (1 + 0.01 * rng.standard_normal(p.n)), p.yp0 + 0.01 * rng.standard_normal(p.n))]:
        A, B = (m.toarray() for m in p.jacobians(0.05, y, yp))
        a, b = (m.toarray() for m in dq.jacobians(0.05, y, yp))
        # relative to the largest entry: sqrt(uround) increments give ~1e-8 on these problems
        assert np.abs(a - A).max() <= 1e-6 * np.abs(A).max()
        assert np.abs(b - B).max() <= 1e-6 * np.abs(B).max()
        for c in (1e3, 1e5):  # (alpha / h at the steps these problems take, 1e-5 .. 1e-3 s)
            M = A + c * B
            assert np.abs(dq.jacobian(0.05, y, yp, c).toarray() - M).max() <= 1e-6 * np.abs(M).max()
        # detection found every entry that is not identically zero: the analytic patterns declare blocks
        # (CarAxis), whose other entries stay 0
        assert not (A[~(dq.pattern_y.toarray() > 0)]).any() and not (B[~(dq.pattern_yp.toarray() > 0)]).any()
    assert not (dq.pattern_y.toarray() > 0)[~dense_pattern((ry, cy), p.n)].any()
    assert not (dq.pattern_yp.toarray() > 0)[~dense_pattern((rp, cp), p.n)].any()


# --- declared patterns ---------------------------------------------------------------------------

class DeclaredRobertson(RobertsonResidual):
    jacobian_patterns = (np.ones((3, 3), dtype=bool), ([0, 1], [0, 1]))


@pytest.mark.parametrize("form", ["rows_cols", "dense", "sparse"])
def test_a_declared_pattern_is_used_without_detection(form):
    dae = DeclaredRobertson()
    full = np.ones((3, 3), dtype=bool)
    if form == "rows_cols":
        dae.jacobian_patterns = (np.nonzero(full), (np.array([0, 1]), np.array([0, 1])))
    elif form == "sparse":
        stored_zero = sp.csc_matrix(([1.0, 1.0, 0.0], ([0, 1, 2], [0, 1, 2])), shape=(3, 3))  # (a stored 0 counts)
        dae.jacobian_patterns = (sp.csr_matrix(full), stored_zero)
    dq = DifferenceJacobians(dae, atol=1e-8 * np.array([1e-4, 1e-10, 1e-4]), rtol=1e-8)
    assert dq.nre_detect == 0 and dq.nre == 0 and dq.source == "declared"
    assert dq.pattern_y.nnz == 9 and dq.pattern_yp.nnz == (3 if form == "sparse" else 2)
    y, yp = np.array([0.9, 2e-5, 0.1]), np.array([-0.01, 1e-4, 0.01])
    A, B = Robertson().jacobians(0.0, y, yp)
    a, b = dq.jacobians(0.0, y, yp)
    assert np.abs(a.toarray() - A.toarray()).max() < 1e-6 * np.abs(A.toarray()).max()
    # rounding: y2' = 1e-4 gets an increment of 1.5e-12 against terms of ~0.07 in F2, 2e-16 * 0.07 / 1.5e-12 ~ 1e-5
    assert np.abs(b.toarray() - B.toarray()).max() < 1e-4
    assert dq.nre == 1 + dq.n_groups_y + dq.n_groups_yp
    r = solve(dae, 40.0, rtol=1e-6, atol=1e-6 * np.array([1e-4, 1e-10, 1e-4]))
    assert r.success and "declared pattern" in r.stats["jacobian"]


def test_a_bad_declared_pattern_is_named():
    dae = DeclaredRobertson()
    dae.jacobian_patterns = (np.ones((2, 2)), np.eye(3))
    with pytest.raises(ValueError, match=r"jacobian_patterns\[0\].*shape \(2, 2\), expected \(3, 3\)"):
        DifferenceJacobians(dae)


# --- the solver's use ----------------------------------------------------------------------------

def test_stats_count_the_differences_in_nre():
    r = solve(RobertsonResidual(), 40.0, rtol=1e-6, atol=1e-6 * np.array([1e-4, 1e-10, 1e-4]))
    s = r.stats
    assert r.success
    # detection (14) plus 1 + 3 evaluations per iteration matrix and 1 + 3 + 1 per Jacobian pair
    assert 14 + 4 * s["nje"] <= s["nre_jacobian"] <= 14 + 5 * s["nje"]
    assert s["nre"] > s["nre_jacobian"] > 0


def test_complete_keeps_an_analytic_dae_and_wraps_a_residual_only_one():
    rob = Robertson()
    assert complete(rob, 1e-8) is rob
    dae = RobertsonResidual()
    dae.tag = "mine"
    done = complete(dae, 1e-8)
    assert isinstance(done, CompletedDAE) and complete(done) is done
    assert done.tag == "mine" and done.names == dae.names  # every other attribute passes through
    done.y0 = np.array([1.0, 0.0, 0.0])  # and is set on the DAE
    assert dae.y0 is done.y0
    assert done.n_events == 0 and done.event_directions.shape == (0,) and done.events(0, dae.y0, dae.yp0).shape == (0,)
    assert isinstance(done.on_event(0, dae.y0, dae.yp0, np.zeros(0, dtype=bool)), EventAction)
    assert done.mode_state() is None and done.set_mode_state(None) is None
    assert done.residual(0.0, dae.y0, dae.yp0).dtype == float  # (the DAE's list)
    with pytest.raises(AttributeError, match="RobertsonResidual has no attribute 'nothing'"):
        done.nothing  # noqa: B018


def test_consistent_init_takes_a_residual_only_dae():
    dae = PendulumResidual()
    y, yp, rec = consistent_init(dae, 0.0, dae.y0, dae.yp0, rtol=1e-8, atol=1e-8)
    assert abs(yp[3] + 9.81) < 1e-9 and abs(y[4]) < 1e-9
    assert rec.nre >= 4 * 5 + 2  # the detection's evaluations are counted


# --- what a user's DAE must give -------------------------------------------------------------------

@pytest.mark.parametrize("attr", ["n", "names", "units", "kinds", "eq_kinds", "t0", "y0", "yp0", "residual"])
def test_a_missing_attribute_is_named(attr):
    attrs = dict(vars(RobertsonResidual()), residual=RobertsonResidual.residual)
    del attrs[attr]
    dae = type("Incomplete", (), attrs)()
    with pytest.raises(TypeError, match=rf"Incomplete is not a complete DAE: missing '{attr}'"):
        solve(dae, 1.0)


@pytest.mark.parametrize("attr, value, error, match", [
    ("y0", np.zeros(4), ValueError, r"y0 has shape \(4,\), expected \(3,\)"),
    ("yp0", np.array([0.0, np.nan, 0.0]), ValueError, r"yp0 is not finite at \[1\]"),
    ("kinds", np.array([0, 0, 3]), ValueError, r"kinds holds \[0, 3\], expected .*0 DIFFERENTIAL"),
    ("eq_kinds", np.zeros((3, 1)), ValueError, r"eq_kinds has shape \(3, 1\), expected \(3,\)"),
    ("names", ["y1", "y2"], ValueError, r"names has 2 entries, expected n = 3"),
    ("units", ["", "", 1], TypeError, r"units\[2\] is 1, expected a string"),
    ("n", 3.0, TypeError, r"n is 3.0, expected the number of unknowns, an int >= 1"),
    ("t0", "zero", TypeError, r"t0 is 'zero', expected the initial time"),
    ("residual", None, TypeError, r"residual is not callable"),
    ("n_events", 1, TypeError, r"n_events = 1 but no events\(t, y, yp\)"),
])
def test_a_wrong_attribute_is_named(attr, value, error, match):
    dae = RobertsonResidual()
    setattr(dae, attr, value)
    with pytest.raises(error, match=match):
        solve(dae, 1.0)


def test_a_residual_of_the_wrong_shape_is_named():
    dae = RobertsonResidual()
    dae.residual = lambda t, y, yp: np.zeros(2)
    with pytest.raises(ValueError, match=r"residual returned shape \(2,\), expected \(3,\)"):
        solve(dae, 1.0)


def test_check_dae_passes_the_shipped_problems():
    for p in (Robertson(), Pendulum(), Transistor(), CarAxis()):
        check_dae(p)
