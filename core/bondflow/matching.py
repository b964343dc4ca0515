"""Maximum-cardinality bipartite matching of equations (rows) against unknowns (columns).

Used by the compiler's structural analysis (:mod:`bondflow.compile.structure`) and by the sparse LU's planning
(:mod:`bondflow.solver.linear`, which pairs the columns of an iteration matrix with rows).

Not scipy's ``maximum_bipartite_matching``: its Hopcroft-Karp depth-first phase never marks dead ends
and takes time exponential in the depth of layered, chain-like patterns (scipy issue #26147, open in
scipy 1.17), the patterns of beam and line-segment chains and RC ladders. Here, for large patterns,
in numpy and scipy's compiled graph searches, with no Python loop along a path:

1. An initial matching by vectorised rounds of the Karp-Sipser rule [KS]: an edge at a vertex of
   degree one belongs to some maximum matching, so all such edges that share no vertex are taken at
   once; the rounds stop when few edges are left at a vertex of degree one. The initial matching is
   thus part of a maximum one (the augmenting phases never have to undo it).
2. Augmenting phases until no augmenting path is left. A phase searches breadth-first (scipy) from
   all free rows at once along alternating paths (row -> any of its columns -> that column's matched
   row) and flips, for every tree of the search forest that reaches a free column, the path to its
   nearest one; the trees share no vertex, so all flips of a phase are done at once in numpy.
3. Should those phases not have finished after 2 log2(V) of them, Hopcroft-Karp phases [HK] follow:
   the same search, but only shortest augmenting paths are flipped (one per tree), and the free rows
   left over are served by depth-first searches along the layers that mark a row whose search
   failed as dead for the phase and resume every row at the arc it had reached, so that the paths of
   a phase are a maximal vertex-disjoint set. A phase costs O(E) and there are O(sqrt V) of them
   [HK]: O(E (sqrt V + log V)) in all, whatever the pattern.

Small patterns (``SMALL``), where numpy's and scipy's per-call costs would dominate, are matched in
plain Python: a greedy matching, then Hopcroft-Karp phases with the same depth-first searches.

[HK] J. E. Hopcroft and R. M. Karp, "An n^(5/2) algorithm for maximum matchings in bipartite
     graphs", SIAM J. Comput. 2(4):225-231, 1973.
[KS] R. M. Karp and M. Sipser, "Maximum matchings in sparse random graphs", Proc. 22nd IEEE FOCS,
     364-375, 1981.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, dijkstra

#: a round of the initial matching is done while at least this share of the remaining edges touch a
#: vertex of degree one
KS_SHARE = 1 / 16
#: patterns of at most this many entries are matched in plain Python
SMALL = 1000
#: the first FOREST_PHASES * log2(V) augmenting phases flip paths of any length; Hopcroft-Karp phases
#: follow
FOREST_PHASES = 2

# A hash of (row, column) that is one-to-one in the row for a fixed column and in the column for a fixed
# row (odd multipliers), so no two candidates for one vertex tie, and orders the rows differently for
# each column.
_LOW = (1 << 40) - 1
_ODD_ROW = 0x9E3779B97F4A7C15 - (1 << 64)  # as a signed 64-bit value; products wrap
_ODD_COL = 0x632BE59BD9B4E019


def maximum_matching(indptr: np.ndarray, indices: np.ndarray, n_cols: int, stats: dict | None = None) -> np.ndarray:
    """A maximum matching of the pattern whose rows are given in CSR form.

    ``indptr``: (n_rows + 1,), ``indices``: (nnz,) the column of each entry (duplicates allowed).
    Returns an (n_rows,) int64 array: each row's matched column, or -1. ``stats``, if given, receives
    counts of the work done: ``rounds`` (of the initial matching), ``phases``, ``forest_paths`` (paths
    flipped from a search forest), ``search_paths`` (found depth-first) and ``arcs`` (arcs looked at
    by the depth-first searches).
    """
    indptr = np.asarray(indptr, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    counts = _counts(stats)
    if len(indices) <= SMALL:
        return _small(indptr.tolist(), indices.tolist(), n_cols, counts)
    row_col, col_row = _initial(indptr, indices, n_cols, counts)
    _augment(indptr, indices, row_col, col_row, counts, None)
    return row_col


def augment(indptr: np.ndarray, indices: np.ndarray, row_col: np.ndarray, col_row: np.ndarray,
            stats: dict | None = None, forest_phases: int | None = None) -> None:
    """Grow a matching, ``row_col`` (n_rows,) and ``col_row`` (n_cols,) int64 (-1: unmatched), in place
    to a maximum one of the pattern ``indptr``, ``indices`` (as in :func:`maximum_matching`).

    ``forest_phases``: how many phases may flip paths of any length before Hopcroft-Karp phases
    (default ``FOREST_PHASES * log2(V)``; 0: Hopcroft-Karp throughout).
    """
    indptr = np.asarray(indptr, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    _augment(indptr, indices, row_col, col_row, _counts(stats), forest_phases)


def _counts(stats: dict | None) -> dict:
    counts = stats if stats is not None else {}
    for key in ("rounds", "phases", "forest_paths", "search_paths", "arcs"):
        counts.setdefault(key, 0)
    return counts


def _initial(indptr: np.ndarray, indices: np.ndarray, n_cols: int, counts: dict) -> tuple[np.ndarray, np.ndarray]:
    """(row_col (n_rows,), col_row (n_cols,)): a matching by rounds of the Karp-Sipser degree-one rule on
    the edges between still unmatched rows and columns."""
    n_rows = len(indptr) - 1
    row_col = np.full(n_rows, -1, dtype=np.int64)
    col_row = np.full(n_cols, -1, dtype=np.int64)
    rows, cols = None, indices
    row_deg, col_deg = np.diff(indptr), np.bincount(cols, minlength=n_cols)
    while np.count_nonzero(row_deg == 1) + np.count_nonzero(col_deg == 1) >= max(KS_SHARE * len(cols), 1):
        counts["rounds"] += 1
        if rows is None:
            rows = np.repeat(np.arange(n_rows, dtype=np.int64), row_deg)
        pick = np.flatnonzero((row_deg[rows] == 1) | (col_deg[cols] == 1))
        r, c = rows[pick], cols[pick]
        k = _disjoint(r, c, (r * _ODD_ROW + c * _ODD_COL) & _LOW, n_rows, n_cols)
        row_col[r[k]] = c[k]
        col_row[c[k]] = r[k]
        keep = (row_col[rows] < 0) & (col_row[cols] < 0)
        rows, cols = rows[keep], cols[keep]
        row_deg, col_deg = np.bincount(rows, minlength=n_rows), np.bincount(cols, minlength=n_cols)
    return row_col, col_row


def _disjoint(a: np.ndarray, b: np.ndarray, priority: np.ndarray, n_a: int, n_b: int) -> np.ndarray:
    """Positions of a subset of the candidate edges (a[k], b[k]) that shares no a and no b: each b keeps
    its candidate of least priority (no two of one b's candidates tie), then each a the least of those
    kept."""
    top = np.iinfo(np.int64).max
    best = np.full(n_b, top, dtype=np.int64)
    np.minimum.at(best, b, priority)
    k = np.flatnonzero(best[b] == priority)
    best = np.full(n_a, top, dtype=np.int64)
    np.minimum.at(best, a[k], priority[k])
    return k[best[a[k]] == priority[k]]


def _augment(indptr: np.ndarray, indices: np.ndarray, row_col: np.ndarray, col_row: np.ndarray, counts: dict,
             forest_phases: int | None) -> None:
    """Augmenting phases on the matching, in place, until it is maximum."""
    if not ((row_col < 0) & (indptr[1:] > indptr[:-1])).any() or not (col_row < 0).any():
        return
    search = _Search(indptr, indices, row_col, col_row)
    if forest_phases is None:
        forest_phases = FOREST_PHASES * int(np.log2(search.source + 2) + 1)
    lists: tuple[list, list] | None = None
    phases = 0
    while search.free_col.any() and (search.slot != search.source).any():
        if phases < forest_phases:
            found = search.forest_phase(row_col, col_row, counts)
        else:
            if lists is None:
                lists = indptr.tolist(), indices.tolist()
            found = search.shortest_phase(row_col, col_row, lists, counts)
        if not found:
            return  # no augmenting path: the matching is maximum
        phases += 1
        counts["phases"] += 1


class _Search:
    """The alternating-path search graph of a matching as CSR, updated in place as the matching grows.

    Nodes: the rows, the columns (node ``n_rows + c``), a source (node ``source``). Arcs: row -> each
    of its columns; column -> its matched row (a free column: itself, a dead end); source -> each free
    row (one slot a row: a matched row's slot holds the source itself).
    """

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, row_col: np.ndarray, col_row: np.ndarray) -> None:
        n_rows, n_cols = len(row_col), len(col_row)
        self.n_rows, self.source = n_rows, n_rows + n_cols
        size, nnz = self.source + 1, int(indptr[-1])
        ptr = np.empty(size + 1, dtype=np.int32)
        ptr[:n_rows + 1] = indptr
        ptr[n_rows + 1:] = nnz + 1 + np.arange(n_cols + 1)
        ptr[-1] = nnz + n_cols + n_rows
        arcs = np.empty(nnz + n_cols + n_rows, dtype=np.int32)
        np.add(indices, n_rows, out=arcs[:nnz], casting="unsafe")
        self.ones = np.ones(max(len(arcs), size + n_cols))
        self.graph = sp.csr_matrix((self.ones[:len(arcs)], arcs, ptr), shape=(size, size))
        self.back = self.graph.indices[nnz:nnz + n_cols]  # views: the arcs column -> row, source -> row
        self.slot = self.graph.indices[nnz + n_cols:]
        self.back[:] = np.where(col_row >= 0, col_row, n_rows + np.arange(n_cols))
        free = (row_col < 0) & (indptr[1:] > indptr[:-1])
        self.slot[:] = np.where(free, np.arange(n_rows), self.source)
        self.free_col = np.zeros(size, dtype=bool)  # by node
        self.free_col[n_rows:self.source] = col_row < 0
        # a search forest: one slot a node (its arc to its predecessor, or to itself), then the source's
        self.up = np.empty(size + n_cols, dtype=np.int32)
        self.up_ptr = np.arange(size + 1, dtype=np.int32)
        self.nodes = np.arange(self.source, dtype=np.int32)

    def flip(self, rows: np.ndarray, cols: np.ndarray, row_col: np.ndarray, col_row: np.ndarray) -> None:
        """Match rows[k] with (column) cols[k]."""
        row_col[rows] = cols
        col_row[cols] = rows
        self.back[cols] = rows
        self.slot[rows] = self.source
        self.free_col[self.n_rows + cols] = False

    def forest_phase(self, row_col: np.ndarray, col_row: np.ndarray, counts: dict) -> int:
        """Flip, for each tree of a breadth-first search from the free rows that reaches a free column, the
        path to the nearest one. Returns the number of paths."""
        order, pred = breadth_first_order(self.graph, self.source, directed=True, return_predecessors=True)
        ends = order[self.free_col[order]]  # nearest first
        found = self._flip_trees(ends, pred, row_col, col_row)[1] if len(ends) else 0
        counts["forest_paths"] += found
        return found

    def shortest_phase(self, row_col: np.ndarray, col_row: np.ndarray, lists: tuple[list, list],
                       counts: dict) -> int:
        """A Hopcroft-Karp phase: a maximal set of vertex-disjoint shortest augmenting paths, flipped.
        ``lists``: the pattern's (indptr, indices) as lists. Returns the number of paths."""
        n_rows = self.n_rows
        dist, pred = dijkstra(self.graph, directed=True, indices=self.source, unweighted=True,
                              return_predecessors=True)
        ends = np.flatnonzero(self.free_col & np.isfinite(dist))
        if not len(ends):
            return 0
        length = dist[ends].min()
        ends = ends[dist[ends] == length]
        path, found = self._flip_trees(ends, pred, row_col, col_row)
        counts["forest_paths"] += found
        if not self.free_col[ends].any():
            return found  # no shortest augmenting path is left for a depth-first search to find
        reached = np.isfinite(dist[:n_rows])
        layer = np.where(reached, (np.where(reached, dist[:n_rows], 1) - 1) // 2, -1).astype(np.int64)
        layer[path[path < n_rows]] = -1  # rows on a flipped path are spent for this phase
        starts = np.flatnonzero(self.slot != self.source)
        flips, arcs = _search(lists[0], lists[1], col_row.tolist(), layer.tolist(), int(length - 2) // 2,
                              starts.tolist())
        self.flip(np.array(flips[0], dtype=np.int64), np.array(flips[1], dtype=np.int64), row_col, col_row)
        counts["search_paths"] += flips[2]
        counts["arcs"] += arcs
        return found + flips[2]

    def _flip_trees(self, ends: np.ndarray, pred: np.ndarray, row_col: np.ndarray,
                    col_row: np.ndarray) -> tuple[np.ndarray, int]:
        """Flip, for each tree of the search forest ``pred`` (the source's arcs left out) that holds some of
        the free columns ``ends`` (nodes), the path to its shallowest one, the first in ``ends`` among
        equals; paths of different trees share no node. Returns (the nodes on the flipped paths, the
        number of paths)."""
        source, up = self.source, self.up
        p = pred[:source]
        up[:source] = np.where((p >= 0) & (p != source), p, self.nodes)
        # climbing from all ends at once, a tree's root is reached first from its shallowest end
        up[source:source + len(ends)] = ends
        order, climb = breadth_first_order(self._forest(len(ends)), source, directed=True, return_predecessors=True)
        reached = order[1:]
        roots = reached[p[reached] == source]
        # the paths: what the roots reach going back down the climb
        c = climb[:source]
        up[:source] = np.where((c >= 0) & (c != source), c, self.nodes)
        up[source:source + len(roots)] = roots
        path = breadth_first_order(self._forest(len(roots)), source, directed=True, return_predecessors=False)[1:]
        cols = path[path >= self.n_rows].astype(np.int64)
        self.flip(pred[cols].astype(np.int64), cols - self.n_rows, row_col, col_row)  # each row takes the next column
        return path, len(roots)

    def _forest(self, n_source_arcs: int) -> sp.csr_matrix:
        """The graph of the arcs in ``up`` as CSR: one a node, then the source's first ``n_source_arcs``."""
        size = self.source + 1
        self.up_ptr[-1] = self.source + n_source_arcs
        m = self.up_ptr[-1]
        return sp.csr_matrix((self.ones[:m], self.up[:m], self.up_ptr.copy()), shape=(size, size))


def _small(indptr: list, indices: list, n_cols: int, counts: dict) -> np.ndarray:
    """:func:`maximum_matching` on lists: a greedy matching, then Hopcroft-Karp phases."""
    n_rows = len(indptr) - 1
    row_col, col_row = [-1] * n_rows, [-1] * n_cols
    for r in range(n_rows):
        for k in range(indptr[r], indptr[r + 1]):
            c = indices[k]
            if col_row[c] < 0:
                row_col[r], col_row[c] = c, r
                break
    while True:
        starts = [r for r in range(n_rows) if row_col[r] < 0 and indptr[r] < indptr[r + 1]]
        layer, last = _layers(indptr, indices, col_row, starts)
        if last < 0:
            return np.array(row_col, dtype=np.int64)
        (rows, cols, found), arcs = _search(indptr, indices, col_row, layer, last, starts)
        for r, c in zip(rows, cols):
            row_col[r] = c
        counts["phases"] += 1
        counts["search_paths"] += found
        counts["arcs"] += arcs


def _layers(indptr: list, indices: list, col_row: list, starts: list) -> tuple[list, int]:
    """Breadth-first layers of the rows from the free rows ``starts`` (layer 0) along alternating paths,
    up to the first layer with a row next to a free column: (layer of each row, -1 if not reached;
    that last layer, -1 if there is none)."""
    layer = [-1] * (len(indptr) - 1)
    for r in starts:
        layer[r] = 0
    queue, last = list(starts), -1
    for r in queue:  # grows while it is read
        if last >= 0:
            break  # all rows up to the last layer have theirs
        d = layer[r] + 1
        for k in range(indptr[r], indptr[r + 1]):
            r2 = col_row[indices[k]]
            if r2 < 0:
                last = d - 1
            elif layer[r2] < 0:
                layer[r2] = d
                queue.append(r2)
    return layer, last


def _search(indptr: list, indices: list, col_row: list, layer: list, last: int,
            starts: list) -> tuple[tuple[list, list, int], int]:
    """Depth-first searches from the free rows ``starts`` along the layers ``layer`` (-1: dead, updated)
    for vertex-disjoint augmenting paths whose last row is at layer ``last``; ``col_row`` is kept up to
    date. Returns ((rows, their new columns, paths found), arcs looked at)."""
    at: dict[int, int] = {}  # the next arc of each row entered: no arc is looked at twice a phase
    new_rows: list[int] = []
    new_cols: list[int] = []
    found = arcs = 0
    for start in starts:
        if layer[start] != 0:
            continue
        stack, via = [start], []
        while stack:
            r = stack[-1]
            d = layer[r]
            k0 = k = at.get(r, indptr[r])
            end, nxt = indptr[r + 1], -1
            while k < end:
                c = indices[k]
                k += 1
                r2 = col_row[c]
                if r2 < 0:
                    if d == last:
                        nxt = -2
                        break
                elif d < last and layer[r2] == d + 1:
                    nxt = r2
                    break
            arcs += k - k0
            at[r] = k
            if nxt == -1:  # a dead end: never entered again this phase
                layer[r] = -1
                stack.pop()
                if via:
                    via.pop()
                continue
            via.append(c)
            if nxt == -2:  # a free column: flip the path
                for rr, cc in zip(stack, via):
                    col_row[cc] = rr
                    layer[rr] = -1
                new_rows += stack
                new_cols += via
                found += 1
                break
            stack.append(nxt)
    return (new_rows, new_cols, found), arcs
