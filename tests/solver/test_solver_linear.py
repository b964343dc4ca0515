"""The iteration matrix's LU (bondflow.solver.linear): dense, banded after reordering, SuperLU."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from bondflow.solver.linear import BAND_MAX, LinearSolver, _matching


def _banded(n: int, offsets: list[int], rng: np.random.Generator) -> sp.csc_matrix:
    """A diagonally dominant matrix with the given diagonals."""
    diags = [rng.uniform(-1, 1, n - abs(o)) + (len(offsets) + 1.0 if o == 0 else 0.0) for o in offsets]
    return sp.diags(diags, offsets, format="csc")


def _check_solves(lin: LinearSolver, a: sp.csc_matrix, rng: np.random.Generator) -> None:
    b = rng.standard_normal(a.shape[0])
    x = lin.solve(b)
    ref = np.linalg.solve(a.toarray(), b)
    assert np.abs(x - ref).max() <= 1e-10 * np.abs(ref).max()


@settings(max_examples=30, deadline=None)
@given(n=st.integers(160, 600), width=st.integers(1, 5), seed=st.integers(0, 2**31 - 1))
def test_a_permuted_band_is_factored_banded_and_solves_like_a_dense_solve(n, width, seed):
    rng = np.random.default_rng(seed)
    offsets = sorted(set(rng.integers(-width, width + 1, 3).tolist()) | {0})
    a = _banded(n, offsets, rng)
    rows, cols = rng.permutation(n), rng.permutation(n)  # equations and unknowns in no common order
    a = sp.csc_matrix(a[rows][:, cols])
    lin = LinearSolver(n, "sparse")
    assert lin.factor(a)
    assert lin.method == "banded"
    assert lin._kl + lin._ku <= 4 * width  # reverse Cuthill-McKee: within a small factor of the true band
    _check_solves(lin, a, rng)
    # new values on the same pattern reuse the plan
    a2 = a.copy()
    a2.data *= rng.uniform(0.5, 1.5, a2.nnz)
    assert lin.factor(a2)
    _check_solves(lin, a2, rng)


def test_a_tridiagonal_matrix_uses_the_tridiagonal_lu():
    rng = np.random.default_rng(1)
    n = 1000
    p = rng.permutation(n)
    a = sp.csc_matrix(_banded(n, [-1, 0, 1], rng)[p][:, p])
    lin = LinearSolver(n, "sparse")
    assert lin.factor(a)
    assert (lin.method, lin._kl, lin._ku) == ("banded", 1, 1)
    _check_solves(lin, a, rng)


def test_a_zero_diagonal_is_matched_before_the_band_is_found():
    # a DAE's shape: unknowns [x (n), z (n)]; rows 0 = z_k - x_(k-1), then 0 = 10 x_k - z_k: the first
    # block has no diagonal entry, so rows and columns must be paired by a matching first
    rng = np.random.default_rng(2)
    n = 300
    eye = sp.eye(n, format="csc")
    shift = sp.diags([np.ones(n - 1)], [-1], format="csc")
    a = sp.csc_matrix(sp.bmat([[-shift, eye], [10.0 * eye, -eye]]))
    assert (a.diagonal()[:n] == 0).all()
    lin = LinearSolver(2 * n, "sparse")
    assert lin.factor(a)
    assert lin.method == "banded" and lin._kl + lin._ku <= 4
    _check_solves(lin, a, rng)


def _is_perfect_matching(a: sp.csc_matrix, match: np.ndarray) -> bool:
    """Every column paired with a row holding one of its entries, every row used once."""
    n = a.shape[0]
    has = {(int(r), int(c)) for r, c in zip(*a.nonzero())}
    return len(set(match.tolist())) == n and all((int(match[c]), c) in has for c in range(n))


def test_a_band_with_tied_entries_is_paired_by_a_matching():
    """Rows and columns permuted and every column's entries of one size: neither the diagonal nor the
    largest entries pair the columns, so the matching does; the band is found after it."""
    rng = np.random.default_rng(7)
    n = 400
    a = sp.diags([np.full(n - 1, -3.0), np.full(n, 3.0), np.full(n - 1, 3.0)], [-1, 0, 1], format="csc")
    rows, cols = rng.permutation(n), rng.permutation(n)
    a = sp.csc_matrix(a[rows][:, cols])
    lin = LinearSolver(n, "sparse")
    assert lin.factor(a)
    assert lin.method == "banded" and lin._kl + lin._ku <= 4
    _check_solves(lin, a, rng)


def test_matching_augments_where_the_greedy_pass_fails():
    """Column j < n - 1 holds rows j and j + 1, the last column row 0 only. The greedy pass gives each
    column j its row j and leaves the last one without a row; the only perfect matching (column j ->
    row j + 1, the last column -> row 0) takes one augmenting path through all n columns."""
    n = 200
    r = [i for j in range(n - 1) for i in (j, j + 1)] + [0]
    c = [j for j in range(n - 1) for _ in (0, 1)] + [n - 1]
    a = sp.csc_matrix((np.ones(len(r)), (r, c)), shape=(n, n))
    m = _matching(a)
    assert m is not None and _is_perfect_matching(a, m)
    assert m.tolist() == list(range(1, n)) + [0]


def test_matching_reports_a_structurally_singular_pattern():
    # columns 0 and 1 hold row 0 only: no perfect matching exists
    a = sp.csc_matrix((np.ones(4), ([0, 0, 1, 2], [0, 1, 2, 2])), shape=(3, 3))
    assert _matching(a) is None


@settings(max_examples=25, deadline=None)
@given(levels=st.integers(5, 60), seed=st.integers(0, 2**31 - 1))
def test_matching_of_a_layered_pattern_is_perfect(levels, seed):
    """The layered shape on which scipy's Hopcroft-Karp takes exponential time (scipy issue #26147):
    each level's two columns hold both rows of their level and of the next, rows and columns permuted."""
    rng = np.random.default_rng(seed)
    n = 2 * levels
    r, c = [], []
    for lev in range(levels):
        for j in (2 * lev, 2 * lev + 1):
            for i in range(2 * lev, min(2 * lev + 4, n)):
                r.append(i)
                c.append(j)
    rows, cols = rng.permutation(n), rng.permutation(n)
    a = sp.csc_matrix((np.ones(len(r)), (rows[r], cols[c])), shape=(n, n))
    m = _matching(a)
    assert m is not None and _is_perfect_matching(a, m)


def test_a_wide_pattern_goes_to_superlu():
    rng = np.random.default_rng(3)
    n = 400
    a = sp.csc_matrix(sp.random(n, n, density=0.02, random_state=4) + 10.0 * sp.eye(n))
    lin = LinearSolver(n, "sparse")
    assert lin.factor(a)
    assert lin.method == "superlu"
    _check_solves(lin, a, rng)


def test_a_pattern_that_leaves_the_band_is_planned_again():
    rng = np.random.default_rng(5)
    n = 500
    a = _banded(n, [-1, 0, 1], rng)
    lin = LinearSolver(n, "sparse")
    assert lin.factor(a) and lin.method == "banded"
    wide = sp.csc_matrix(a + sp.csc_matrix(([0.5], ([0], [n - 1])), shape=(n, n)))  # one far corner entry
    assert lin.factor(wide)
    _check_solves(lin, wide, rng)
    far = _banded(n, [-(BAND_MAX + 5), 0, 3], rng)
    assert lin.factor(far)
    _check_solves(lin, far, rng)


@pytest.mark.parametrize("offsets", [[-1, 0, 1], [-2, 0, 1, 3]])
def test_a_singular_band_is_reported(offsets):
    rng = np.random.default_rng(6)
    n = 300
    a = _banded(n, offsets, rng).tolil()
    a[7, :] = 0.0
    lin = LinearSolver(n, "sparse")
    assert lin.factor(sp.csc_matrix(a)) is False


def test_an_unknown_kind_names_the_choices():
    with pytest.raises(ValueError, match="'auto', 'dense' or 'sparse'"):
        LinearSolver(10, "band")


@pytest.mark.parametrize("eliminate", [False, True])
def test_a_compiled_ladder_solves_banded_as_with_superlu(eliminate, monkeypatch):
    from bondflow.solver import solve
    import bondflow.solver.linear as linear
    from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

    dae = rc_ladder_model(300).compile(eliminate=eliminate)
    banded = solve(dae, 10.0, rtol=1e-6, atol=1e-8)
    monkeypatch.setattr(linear, "BAND_MAX", -1)
    superlu = solve(dae, 10.0, rtol=1e-6, atol=1e-8)
    assert banded.success and superlu.success
    assert banded.stats["lu"] == "banded" and superlu.stats["lu"] == "superlu"
    assert banded.stats["steps"] == superlu.stats["steps"]
    assert np.max(np.abs(banded.y - superlu.y)) < 1e-9
