"""Pass 2 of the compiler, aliases: the bond variables joined into unknowns by a union-find with signs.

Junction equalities and two-term balances (x + y = 0, x - y = 0) make
variables aliases of one another, x = s * y with s = +1 or -1. Each class of
aliases keeps one representative, which becomes one unknown of the DAE
(:func:`join_aliases`, giving :class:`PortUnknowns`); the balances of more
terms stay as linear junction rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..components import ModelError
from ..junctions import Junction


class SignedUnionFind:
    """Classes of variables 0..n-1 where each member is ``sign * representative``.

    Only variables joined to another are stored (``parent``, ``sign``: dicts of the non-roots; a variable
    absent from them is its own root): a bond graph joins few of its raw variables by two-term balances,
    and lists of all of them took 30 MiB at 100,000 RC cells."""

    def __init__(self, n: int):
        self.n = n
        self.parent: dict[int, int] = {}
        self.sign: dict[int, int] = {}  # sign relative to parent

    def find(self, x: int) -> tuple[int, int]:
        """(representative, s) with x = s * representative."""
        parent, sign = self.parent, self.sign
        path = []
        while x in parent:
            path.append(x)
            x = parent[x]
        root = x
        # compress: accumulate signs from the root down
        acc = 1
        for node in reversed(path):
            acc *= sign[node]
            sign[node] = acc
            parent[node] = root
        if path:
            return root, sign[path[0]]
        return root, 1

    def union(self, a: int, b: int, s: int = 1) -> bool:
        """Record a = s * b. Returns False (and records nothing) if that contradicts what is known."""
        ra, sa = self.find(a)
        rb, sb = self.find(b)
        if ra == rb:
            return sa == s * sb
        # a = sa ra, b = sb rb, a = s b  ->  ra = sa * s * sb * rb
        self.parent[ra] = rb
        self.sign[ra] = sa * s * sb
        return True

    def joined(self) -> list[int]:
        """The variables that are not their own representative, in increasing order."""
        return sorted(self.parent)

    def resolve(self) -> tuple[np.ndarray, np.ndarray]:
        """Arrays (rep, sign) for every variable, after full compression."""
        rep = np.arange(self.n, dtype=np.int64)
        sgn = np.ones(self.n, dtype=np.int8)
        for x in self.joined():
            rep[x], sgn[x] = self.find(x)
        return rep, sgn


def eliminate(n_raw: int, pairs: tuple[np.ndarray, np.ndarray], rows: tuple[np.ndarray, np.ndarray, np.ndarray]
              ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """Join raw variables into unknowns.

    ``pairs`` (a, b): a = b (junction equalities). ``rows`` (row, raw, coeff):
    linear balances sum coeff * raw = 0. Equalities are joined by connected
    components; balances of two terms with equal weights become signed
    aliases; the others are kept.

    Returns (var, sign, kept, kept_rows): raw variable r is sign[r] * y[var[r]];
    ``kept`` = (row, var, coeff) of the remaining balances in unknowns, rows
    renumbered 0..; ``kept_rows[i]`` is the original row id of kept row i.
    """
    a, b = pairs
    g = sp.coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n_raw, n_raw))
    n_lab, label = connected_components(g, directed=False)
    r_row, r_raw, r_c = rows
    lab = label[r_raw]
    key = r_row.astype(np.int64) * n_lab + lab
    ukey, inv = np.unique(key, return_inverse=True)
    coeff = np.bincount(inv, weights=r_c, minlength=len(ukey))
    nz = coeff != 0
    t_row, t_lab, t_c = (ukey // n_lab)[nz], (ukey % n_lab)[nz], coeff[nz]
    # t_row is sorted (ukey is): its runs are the rows
    first = np.flatnonzero(np.r_[True, t_row[1:] != t_row[:-1]]) if len(t_row) else np.zeros(0, dtype=np.int64)
    row_ids, count = t_row[first], np.diff(np.r_[first, len(t_row)])
    uf = SignedUnionFind(n_lab)
    keep_mask = np.ones(len(row_ids), dtype=bool)
    for i in np.flatnonzero(count == 2):
        j = first[i]
        ca, cb = t_c[j], t_c[j + 1]
        if abs(ca) == abs(cb) and uf.union(int(t_lab[j]), int(t_lab[j + 1]), -int(np.sign(ca * cb))):
            keep_mask[i] = False
    # rows that lost every term still count (0 = 0 is a structural defect the analysis reports)
    n_rows = int(r_row.max()) + 1 if len(r_row) else 0
    present = np.bincount(r_row, minlength=n_rows) > 0
    present[row_ids] = False
    empty = np.flatnonzero(present)
    rep, sgn = uf.resolve()
    # unknowns numbered by their representatives in increasing order
    is_rep = rep == np.arange(n_lab)
    var_of_lab = (np.cumsum(is_rep) - 1)[rep]
    var = var_of_lab[label]
    sign = sgn[label]
    kept_ids = np.concatenate([row_ids[keep_mask], empty])
    new_row = -np.ones(n_rows, dtype=np.int64)
    new_row[kept_ids] = np.arange(len(kept_ids))
    sel = new_row[t_row] >= 0
    kept = (new_row[t_row[sel]], var_of_lab[t_lab[sel]], t_c[sel] * sgn[t_lab[sel]])
    return var, sign, kept, kept_ids


@dataclass
class PortUnknowns:
    """What the aliases pass (:func:`join_aliases`) makes of a :class:`~bondflow.compile.flatten.Flat`: the
    raw variables (every effort and flow of every bond, one per signal output) joined into unknowns.

    Layout of the raw variables: bond b's efforts are raw ``bond_base[b] .. + bond_size[b]``, its flows the
    next ``bond_size[b]``; signal outputs follow, ``sig_raw[(leaf, output)]``; a signal input reads its
    source's, ``sig_in[(leaf, input)]``. Raw variable r is ``raw_sign[r] * y[raw_to_var[r]]``, the
    unknowns 0 .. ``n_port_vars`` - 1. ``pid_sign``: +1 at a bond's head, -1 at its tail (n_pid,);
    ``leaf_pid0``: each leaf's first power-port id, -1 for none (n_leaves,). ``kept`` = (row, unknown,
    coefficient) of the junction balances left as equations, ``kept_ids`` their row ids among all
    junction rows, ``row_junction`` the junction leaf of every junction row. ``best_v, best_q, best_p,
    best_k``: the best-named port of each port unknown (unknown, quality, power-port id, 2 k + 0 for an
    effort or 1 for a flow), each unknown oriented so that it reads its name with sign +1.
    """

    bond_size: np.ndarray
    bond_base: np.ndarray
    n_raw: int
    sig_raw: dict[tuple[int, str], int]
    sig_in: dict[tuple[int, str], int]
    pid_sign: np.ndarray
    leaf_pid0: np.ndarray
    raw_to_var: np.ndarray
    raw_sign: np.ndarray
    n_port_vars: int
    kept: tuple[np.ndarray, np.ndarray, np.ndarray]
    kept_ids: np.ndarray
    row_junction: np.ndarray
    best: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def join_aliases(flat: Any) -> PortUnknowns:
    """Pass 2, aliases: a :class:`~bondflow.compile.flatten.Flat` to its :class:`PortUnknowns`.

    Junction equalities (a 0-junction's common effort, a 1-junction's common flow) and the junction
    balances of two terms make raw variables signed aliases of one another (:func:`eliminate`); each
    class becomes one unknown, named after its best port (a component's over a junction's, a bond's
    head over its tail). Raises ModelError for a junction without bonds."""
    layout = _raw_layout(flat)
    pairs, rows, row_junction = _junction_relations(flat, layout)
    raw_to_var, raw_sign, kept, kept_ids = eliminate(layout["n_raw"], pairs, rows)
    n_port_vars = int(raw_to_var.max()) + 1 if layout["n_raw"] else 0
    raw_sign, kept, best = _canonical(flat, layout, raw_to_var, raw_sign.astype(np.int8), kept, n_port_vars)
    return PortUnknowns(raw_to_var=raw_to_var, raw_sign=raw_sign, n_port_vars=n_port_vars, kept=kept,
                        kept_ids=kept_ids, row_junction=row_junction, best=best, **layout)


def _raw_layout(flat: Any) -> dict[str, Any]:
    """The raw variables' layout (the fields of :class:`PortUnknowns` that say where each raw variable is)."""
    sizes_pid = np.asarray(flat.pid_size, dtype=np.int64)
    n_bond = len(flat.bond_tail)
    bond_size = sizes_pid[flat.bond_tail] if n_bond else np.zeros(0, np.int64)
    bond_base = np.concatenate([[0], np.cumsum(2 * bond_size)]).astype(np.int64)
    n_raw = int(bond_base[-1])
    sig_raw: dict[tuple[int, str], int] = {}  # signal outputs get one raw variable each
    for i, outputs in flat.signal_outputs:
        for name in outputs:
            sig_raw[(i, name)] = n_raw
            n_raw += 1
    # signal inputs alias their source output
    sig_in = {key: sig_raw[src] for key, src in flat.signal_src.items()}
    # a leaf's power ports have consecutive ids in the order of its specs: the first one of each leaf
    pid_leaf_a = flat.pid_leaf
    leaf_pid0 = np.full(len(flat.leaves), -1, dtype=np.int64)
    if len(pid_leaf_a):
        starts = np.flatnonzero(np.r_[True, pid_leaf_a[1:] != pid_leaf_a[:-1]])
        leaf_pid0[pid_leaf_a[starts]] = starts
    return {"bond_size": bond_size, "bond_base": bond_base, "n_raw": n_raw, "sig_raw": sig_raw, "sig_in": sig_in,
            "pid_sign": np.where(flat.pid_is_head, 1, -1).astype(np.int8), "leaf_pid0": leaf_pid0}


def _junction_relations(
        flat: Any, layout: dict[str, Any]
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """The junctions' equalities (pairs of raw variables) and balances (row, raw variable, +-1), vectorised
    over all junction ports, and the junction leaf of each balance row."""
    sizes_pid = np.asarray(flat.pid_size, dtype=np.int64)
    leaf_pid0, pid_leaf_a = layout["leaf_pid0"], flat.pid_leaf
    is_j_a = flat.junction_mask
    junctions = np.flatnonzero(is_j_a)
    bare = np.flatnonzero(is_j_a & (leaf_pid0 < 0))
    if len(bare):
        raise ModelError(f"junction {flat.paths[int(bare[0])]} has no bonds")
    junction_of_leaf = np.full(len(flat.leaves), -1, dtype=np.int64)
    junction_of_leaf[junctions] = np.arange(len(junctions))
    jp_pid_a = np.flatnonzero(is_j_a[pid_leaf_a]) if len(pid_leaf_a) else np.zeros(0, dtype=np.int64)
    jp_junc_a = junction_of_leaf[pid_leaf_a[jp_pid_a]]
    e_start_a = layout["bond_base"][flat.pid_bond]
    kind_of_type = {t: (0 if t.kind == "0" else 1) if issubclass(t, Junction) else -1 for t in set(flat.types)}
    j_kind = np.fromiter(map(kind_of_type.__getitem__, flat.types), dtype=np.int64, count=len(flat.types))[junctions]
    j_first = np.zeros(len(junctions), dtype=np.int64)
    if len(jp_junc_a):
        # (a leaf's ports are consecutive and the junctions numbered in leaf order: jp_junc_a is sorted, and
        # each junction's first port is where its number first appears)
        j_first = jp_pid_a[np.flatnonzero(np.r_[True, jp_junc_a[1:] != jp_junc_a[:-1]])]
    j_size = sizes_pid[j_first] if len(junctions) else np.zeros(0, dtype=np.int64)
    j_row0 = np.concatenate([[0], np.cumsum(j_size)]).astype(np.int64)
    pa, pb, r_row, r_raw, r_c = [], [], [], [], []
    size_p = sizes_pid[jp_pid_a] if len(jp_pid_a) else np.zeros(0, dtype=np.int64)
    common_off = j_kind[jp_junc_a] * size_p  # 0-junction: efforts common; 1: flows
    other_off = (1 - j_kind[jp_junc_a]) * size_p
    not_first = jp_pid_a != j_first[jp_junc_a]
    head_c = np.where(flat.pid_is_head[jp_pid_a], 1.0, -1.0)  # bond pointing into the junction counts +
    for k in range(int(size_p.max()) if len(size_p) else 0):
        has = size_p > k
        m_ = has & not_first
        pa.append(e_start_a[jp_pid_a[m_]] + common_off[m_] + k)
        pb.append(e_start_a[j_first[jp_junc_a[m_]]] + common_off[m_] + k)
        r_row.append(j_row0[jp_junc_a[has]] + k)
        r_raw.append(e_start_a[jp_pid_a[has]] + other_off[has] + k)
        r_c.append(head_c[has])
    row_junction = np.repeat(junctions.astype(np.int64), j_size)
    return (_cat(pa, np.int64), _cat(pb, np.int64)), (_cat(r_row, np.int64), _cat(r_raw, np.int64),
                                                      _cat(r_c, float)), row_junction


def _cat(xs: list[np.ndarray], dtype: Any) -> np.ndarray:
    """The arrays joined, of ``dtype`` (one array is not copied twice)."""
    if len(xs) == 1:
        return xs[0].astype(dtype, copy=False)
    return np.concatenate(xs).astype(dtype, copy=False) if xs else np.zeros(0, dtype=dtype)


def _canonical(flat: Any, layout: dict[str, Any], raw_to_var: np.ndarray, raw_sign: np.ndarray,
               kept: tuple[np.ndarray, np.ndarray, np.ndarray], n_port_vars: int
               ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, ...]]:
    """Each port unknown's canonical name: the best of its ports (a component port over a junction's, a
    bond's head over its tail, the first of equals); each unknown is then oriented so that its canonical
    name reads it with sign +1 (value = sign * y). Returns the raw signs and kept balances so oriented and
    (unknown, quality, power-port id, 2 k + 0 effort / 1 flow) of the best port of each.

    The candidates are every port's efforts and flows, in the order (k, effort or flow, port); they are
    taken a chunk of one (k, effort or flow) at a time (not one array of them all: at 100,000 RC cells
    that took 170 MiB)."""
    sizes_pid = np.asarray(flat.pid_size, dtype=np.int64)
    n_pid = len(flat.pid_leaf)
    none = np.zeros(0, dtype=np.int64)
    if not n_pid:
        return raw_sign, kept, (none, none, none, none)
    quality_pid = (2 * flat.junction_mask.astype(np.int8)[flat.pid_leaf]
                   + np.where(flat.pid_is_head, 0, 1).astype(np.int8))
    bond_base = layout["bond_base"]
    chunks = []  # (ports, k, effort 0 / flow 1, first position)
    m = 0
    for k in range(int(sizes_pid.max())):
        has = np.flatnonzero(sizes_pid > k) if k else None  # (None: every port, the common case)
        for off in (0, 1):
            chunks.append((has, k, off, m))
            m += n_pid if has is None else len(has)
    # each variable's candidate of least quality, the first of equals (no sort: a minimum per variable)
    best = np.full(n_port_vars, m * 4, dtype=np.int64)  # quality < 4
    for has, k, off, start in chunks:
        raw = _chunk_raw(flat, bond_base, sizes_pid, has, k, off)
        q = quality_pid if has is None else quality_pid[has]
        np.minimum.at(best, raw_to_var[raw], q.astype(np.int64) * m + (start + np.arange(len(raw))))
    first = best[best < m * 4] % m  # the winning positions, in increasing variable order
    which = np.searchsorted(np.array([c[3] for c in chunks]), first, side="right") - 1
    best_v = np.empty(len(first), dtype=np.int64)
    best_p, best_k = np.empty_like(best_v), np.empty_like(best_v)
    sign = np.empty(len(first), dtype=np.int64)
    for c, (has, k, off, start) in enumerate(chunks):
        at = np.flatnonzero(which == c)
        pid = first[at] - start if has is None else has[first[at] - start]
        raw = bond_base[flat.pid_bond[pid]] + k + off * sizes_pid[pid]
        best_v[at], best_p[at], best_k[at] = raw_to_var[raw], pid, 2 * k + off
        sign[at] = raw_sign[raw].astype(np.int64) * (layout["pid_sign"][pid] if off else 1)
    flip = np.zeros(n_port_vars, dtype=bool)
    flip[best_v[sign < 0]] = True
    raw_sign = np.where(flip[raw_to_var], -raw_sign, raw_sign).astype(np.int8)
    kept = (kept[0], kept[1], np.where(flip[kept[1]], -kept[2], kept[2]))
    return raw_sign, kept, (best_v, quality_pid[best_p].astype(np.int64), best_p, best_k)


def _chunk_raw(flat: Any, bond_base: np.ndarray, sizes_pid: np.ndarray, has: np.ndarray | None, k: int,
               off: int) -> np.ndarray:
    """The raw variable of effort (off 0) or flow (off 1) k of the ports ``has`` (None: every port)."""
    if has is None:
        return bond_base[flat.pid_bond] + k + off * sizes_pid
    return bond_base[flat.pid_bond[has]] + k + off * sizes_pid[has]
