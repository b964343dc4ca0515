"""The maximum bipartite matching of the structural analysis (bondflow.matching).

Sizes against scipy's ``maximum_bipartite_matching`` on small random patterns (where scipy is fast),
and on patterns whose maximum is known by construction: the layered pattern on which scipy takes
exponential time (scipy issue #26147), long chains, structurally deficient patterns. Every pattern
of more than ``SMALL`` entries goes through the vectorised path; smaller ones are run through both.
"""

from math import isqrt
from unittest import mock

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.csgraph import maximum_bipartite_matching

from bondflow import matching
from bondflow.matching import augment, maximum_matching
from bondflow.compile.structure import StructuralError, _match, analyse


def _csr(rows, cols, shape) -> tuple[np.ndarray, np.ndarray]:
    """(indptr, indices) of the entries (rows[k], cols[k]), duplicates kept."""
    rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
    order = np.lexsort((cols, rows))
    indptr = np.zeros(shape[0] + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=shape[0]), out=indptr[1:])
    return indptr, cols[order]


def _check(indptr, indices, n_cols, row_col) -> int:
    """Assert that ``row_col`` is a matching of the pattern (each pair an entry, no column twice);
    return its size."""
    assert row_col.dtype == np.int64 and len(row_col) == len(indptr) - 1
    used = row_col[row_col >= 0]
    assert len(np.unique(used)) == len(used) and (used < n_cols).all()
    for r in np.flatnonzero(row_col >= 0):
        assert row_col[r] in indices[indptr[r]:indptr[r + 1]]
    return len(used)


def _col_row(row_col, n_cols) -> np.ndarray:
    col_row = np.full(n_cols, -1, dtype=np.int64)
    col_row[row_col[row_col >= 0]] = np.flatnonzero(row_col >= 0)
    return col_row


def _all_ways(indptr, indices, n_cols, start=None) -> list[tuple[np.ndarray, dict, int]]:
    """Matchings by every path of the module, with their work counts and a bound on their phases:
    plain Python, vectorised, vectorised Hopcroft-Karp only, and that from the matching ``start``."""
    n_rows = len(indptr) - 1
    out = []
    for small in (len(indices), -1):
        stats: dict = {}
        with mock.patch.object(matching, "SMALL", small):
            row_col = maximum_matching(indptr, indices, n_cols, stats)
        forest = 0 if small >= 0 else matching.FOREST_PHASES * int(np.log2(n_rows + n_cols + 2) + 1)
        out.append((row_col, stats, forest))
    for first in [None] if start is None else [None, start]:
        row_col = np.full(n_rows, -1, dtype=np.int64) if first is None else first.copy()
        stats = {}
        augment(indptr, indices, row_col, _col_row(row_col, n_cols), stats, forest_phases=0)
        out.append((row_col, stats, 0))
    return out


def _check_work(stats: dict, forest_phases: int, size: int, nnz: int) -> None:
    """Hopcroft-Karp's bound on the phases (each makes the shortest augmenting path longer), past the
    forest phases; no arc looked at twice a phase by the depth-first searches."""
    assert stats["phases"] <= forest_phases + 2 * isqrt(size) + 2
    assert stats["arcs"] <= max(stats["phases"], 1) * max(nnz, 1)


@settings(max_examples=150, deadline=None)
@given(n_rows=st.integers(0, 25), n_cols=st.integers(0, 25), density=st.floats(0.0, 0.4),
       seed=st.integers(0, 2**31 - 1))
def test_matching_size_equals_scipys_on_random_patterns(n_rows, n_cols, density, seed):
    rng = np.random.default_rng(seed)
    nnz = rng.binomial(n_rows * n_cols, density) if n_rows and n_cols else 0
    rows, cols = rng.integers(0, max(n_rows, 1), nnz), rng.integers(0, max(n_cols, 1), nnz)  # duplicates too
    indptr, indices = _csr(rows, cols, (n_rows, n_cols))
    g = sp.csr_matrix((np.ones(nnz), (rows, cols)), shape=(n_rows, n_cols))
    expected = int((maximum_bipartite_matching(g, perm_type="column") >= 0).sum()) if n_rows and n_cols else 0
    # a start for augment: a random part of a greedy matching
    start = np.full(n_rows, -1, dtype=np.int64)
    taken = set()
    for r in range(n_rows):
        free = [c for c in indices[indptr[r]:indptr[r + 1]] if c not in taken]
        if free and rng.random() < 0.5:
            start[r] = free[0]
            taken.add(free[0])
    for row_col, stats, forest in _all_ways(indptr, indices, n_cols, start):
        assert _check(indptr, indices, n_cols, row_col) == expected
        _check_work(stats, forest, expected, nnz)


def _layered(depth: int, ladder_first: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The layered pattern of scipy issue #26147, with the matching that traps a depth-first search.

    A ladder of ``depth`` levels: rows a_i, b_i both hold columns x_i, y_i and x_(i+1), y_(i+1). A path:
    rows q_0..q_D (D = depth) holding p_i and p_(i+1), q_D holding the column z. A row f holds x_0, y_0
    and p_0. Perfect matching: f-p_0, q_i-p_(i+1), q_D-z, a_i-x_i, b_i-y_i; the trap (the greedy
    matching in this row order, and scipy's first phase): a_i-x_i, b_i-y_i, q_i-p_i, f and z left free.
    Its one augmenting path runs along the path q; a search from f that enters the ladder first meets
    2^depth level-respecting paths to dead ends. ``ladder_first``: f's ladder columns come before p_0
    (first for a search that takes the arcs in order; else last, as for scipy's stack).
    Returns (indptr, indices, the trap as row -> column).
    """
    n_ladder = 2 * depth
    xc = (lambda i: 2 * i) if ladder_first else (lambda i: depth + 1 + 2 * i)
    pc = (lambda i: n_ladder + i) if ladder_first else (lambda i: i)
    z = 3 * depth + 1
    a, b, q, f = (lambda i: 2 * i), (lambda i: 2 * i + 1), (lambda i: n_ladder + i), 3 * depth + 1
    entries, trap = [], {}
    for i in range(depth):
        for r in (a(i), b(i)):
            entries += [(r, xc(i)), (r, xc(i) + 1)] + ([(r, xc(i + 1)), (r, xc(i + 1) + 1)] if i + 1 < depth else [])
        trap[a(i)], trap[b(i)] = xc(i), xc(i) + 1
    for i in range(depth + 1):
        entries += [(q(i), pc(i)), (q(i), pc(i + 1) if i < depth else z)]
        trap[q(i)] = pc(i)
    entries += [(f, xc(0)), (f, xc(0) + 1), (f, pc(0))]
    n = 3 * depth + 2
    rows, cols = np.array(entries).T
    indptr, indices = _csr(rows, cols, (n, n))
    start = np.full(n, -1, dtype=np.int64)
    start[list(trap)] = list(trap.values())
    return indptr, indices, start


@pytest.mark.parametrize("ladder_first", [True, False])
def test_the_layered_pattern_of_scipy_issue_26147_is_matched_with_bounded_work(ladder_first):
    """Depth 40: 2^40 dead-end paths for a search without dead-end marks; scipy is not run on it."""
    depth = 40
    indptr, indices, trap = _layered(depth, ladder_first)
    n, nnz = len(indptr) - 1, len(indices)
    assert nnz <= matching.SMALL  # the plain-Python path, whose greedy matching is the trap
    for row_col, stats, forest in _all_ways(indptr, indices, n, trap):
        assert _check(indptr, indices, n, row_col) == n  # perfect, as built
        _check_work(stats, forest, n, nnz)
    stats = {}
    maximum_matching(indptr, indices, n, stats)
    assert stats["phases"] == 1 and stats["search_paths"] == 1  # the trap, escaped in one phase


def test_a_deep_layered_pattern_is_matched_by_the_vectorised_path():
    indptr, indices, trap = _layered(3000, ladder_first=True)
    n = len(indptr) - 1
    assert len(indices) > matching.SMALL
    for start in (None, trap):
        row_col = np.full(n, -1, dtype=np.int64) if start is None else start.copy()
        augment(indptr, indices, row_col, _col_row(row_col, n))
        assert _check(indptr, indices, n, row_col) == n
    assert _check(indptr, indices, n, maximum_matching(indptr, indices, n)) == n


def _chain(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row i holds columns i - 1 and i (row 0: column n - 1 and 0): the only perfect matching is row i ->
    column i - 1 (row 0 -> n - 1), one augmenting path through all rows away from the diagonal."""
    rows = np.repeat(np.arange(n), 2)
    cols = np.stack([np.arange(n), (np.arange(n) - 1) % n], axis=1).ravel()
    cols[1] = n - 1
    return _csr(rows, cols, (n, n))


@pytest.mark.parametrize("n", [50, 20_000])
def test_a_chain_whose_matching_needs_a_path_through_every_row(n):
    indptr, indices = _chain(n)
    start = np.arange(n, dtype=np.int64)  # the diagonal: perfect too; then drop row 0's column
    start[0] = -1
    row_col = start.copy()
    augment(indptr, indices, row_col, _col_row(row_col, n))
    assert _check(indptr, indices, n, row_col) == n
    assert _check(indptr, indices, n, maximum_matching(indptr, indices, n)) == n


def _deficient(blocks: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Blocks of 5 rows x 5 columns, rows and columns permuted: in each, rows 0-2 hold only columns 0-1
    and rows 3-4 hold columns 1-4, so by Koenig's theorem (columns 0-1 and rows 3-4 cover every entry)
    a block matches 4 rows. Returns (indptr, indices, n_cols, maximum size)."""
    local = [(r, c) for r in range(3) for c in range(2)] + [(r, c) for r in (3, 4) for c in range(1, 5)]
    rows = np.array([5 * k + r for k in range(blocks) for r, _ in local])
    cols = np.array([5 * k + c for k in range(blocks) for _, c in local])
    n = 5 * blocks
    prow, pcol = rng.permutation(n), rng.permutation(n)
    return (*_csr(prow[rows], pcol[cols], (n, n)), n, 4 * blocks)


@pytest.mark.parametrize("blocks", [1, 7, 2_000])
def test_a_structurally_deficient_pattern_gets_the_right_size(blocks):
    indptr, indices, n_cols, size = _deficient(blocks, np.random.default_rng(blocks))
    for row_col, stats, forest in _all_ways(indptr, indices, n_cols):
        assert _check(indptr, indices, n_cols, row_col) == size
        _check_work(stats, forest, size, len(indices))


def test_a_permuted_band_is_matched_perfectly():
    rng = np.random.default_rng(3)
    n = 2000
    g = sp.diags([np.ones(n - abs(o)) for o in range(-3, 4)], list(range(-3, 4)), format="csr")
    g = sp.csr_matrix(g[rng.permutation(n)][:, rng.permutation(n)])
    g.sort_indices()
    assert _check(g.indptr, g.indices, n, maximum_matching(g.indptr, g.indices, n)) == n


def test_structure_match_keeps_its_contract():
    """``_match``: for each row the matched column or -1, int64, for empty and rectangular patterns."""
    for shape in [(0, 3), (3, 0), (0, 0)]:
        out = _match(sp.csr_matrix(shape))
        assert out.dtype == np.int64 and out.tolist() == [-1] * shape[0]
    g = sp.csr_matrix(np.array([[1, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]))
    out = _match(g)
    assert out.dtype == np.int64 and len(out) == 3 and (out >= 0).sum() == 2
    g = sp.csr_matrix(np.array([[1, 0], [1, 1], [0, 1], [1, 1]])).T.tocsr()
    assert (_match(g) >= 0).sum() == 2


def test_a_chain_of_many_stages_with_one_surplus_equation_is_reported_singular():
    """A long chain with one equation too many: the analysis reports it through the maximum matching's
    Dulmage-Mendelsohn sets (the surplus shows in the over-determined part)."""
    n = 3000
    r = np.concatenate([np.arange(n), np.arange(1, n), [n]])  # row n: a second equation on unknown 0
    c = np.concatenate([np.arange(n), np.arange(n - 1), [0]])
    with pytest.raises(StructuralError) as err:
        analyse(n + 1, n, (r, c), (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
    assert err.value.kind == "singular" and n in err.value.rows
