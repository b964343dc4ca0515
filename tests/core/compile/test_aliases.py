"""Pass 2, aliases (bondflow.compile.aliases.join_aliases): bond variables joined into signed unknowns."""

from __future__ import annotations

import numpy as np

from bondflow import Model, One, Zero
from bondflow.compile.aliases import SignedUnionFind, eliminate, join_aliases
from bondflow.compile.flatten import flatten
from bondflow.elements import C, R, SE

from ..helpers import series_rlc


def raw_of(flat, ports, path: str, letter: str) -> int:
    """The raw variable of effort ("e") or flow ("f") at the scalar power port ``path``."""
    pid = next(p for p in range(len(flat.pid_leaf)) if flat.port_path(p) == path)
    return int(ports.bond_base[flat.pid_bond[pid]]) + (1 if letter == "f" else 0)


def test_a_one_junction_joins_its_flows_and_keeps_one_balance_of_efforts():
    flat = flatten(series_rlc())
    ports = join_aliases(flat)
    assert ports.n_raw == 8  # 4 bonds x (effort, flow)
    # one common flow and four efforts
    assert ports.n_port_vars == 5
    flows = {int(ports.raw_to_var[raw_of(flat, ports, p, "f")]) for p in ("src.port", "r.port", "l.port", "c.port")}
    assert len(flows) == 1
    # the efforts' balance e_src - e_r - e_l - e_c = 0 is the one row left, four terms of +-1
    rows, var, coeff = ports.kept
    assert len(ports.kept_ids) == 1 and len(rows) == 4
    assert sorted(np.abs(coeff).tolist()) == [1.0] * 4
    assert ports.row_junction[ports.kept_ids].tolist() == [flat.paths.index("j")]


def test_the_canonical_name_is_a_component_port_read_with_sign_plus_one():
    flat = flatten(series_rlc())
    ports = join_aliases(flat)
    best_v, best_q, best_p, best_k = ports.best
    assert len(best_v) == ports.n_port_vars
    # no unknown is named after a junction's port when a component's port carries it
    assert not any(flat.is_junction[flat.pid_leaf[p]] for p in best_p.tolist())
    for v, p, k in zip(best_v.tolist(), best_p.tolist(), best_k.tolist()):
        raw = int(ports.bond_base[flat.pid_bond[p]]) + k
        sign = int(ports.raw_sign[raw]) * (int(ports.pid_sign[p]) if k % 2 else 1)
        assert int(ports.raw_to_var[raw]) == v and sign == 1


def test_two_term_balances_become_signed_aliases():
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    j = m.add("j", One())
    m.add("r", R(R=1.0))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    flat = flatten(m)
    ports = join_aliases(flat)
    # e_src - e_r = 0 makes the efforts one unknown: nothing is left of the junction
    assert ports.n_port_vars == 2 and len(ports.kept_ids) == 0
    e_src, e_r = (raw_of(flat, ports, p, "e") for p in ("src.port", "r.port"))
    assert ports.raw_to_var[e_src] == ports.raw_to_var[e_r]
    assert ports.raw_sign[e_src] == ports.raw_sign[e_r]


def test_a_zero_junction_joins_efforts_and_sums_flows():
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    n = m.add("n", Zero())
    m.add("r", R(R=1.0))
    m.add("c", C(C=1.0))
    m.connect(m.src.port, n)
    m.connect(n, m.r.port)
    m.connect(n, m.c.port)
    flat = flatten(m)
    ports = join_aliases(flat)
    efforts = {int(ports.raw_to_var[raw_of(flat, ports, p, "e")]) for p in ("src.port", "r.port", "c.port")}
    assert len(efforts) == 1 and ports.n_port_vars == 4 and len(ports.kept_ids) == 1


def test_the_signed_union_find_records_and_refuses_contradictions():
    uf = SignedUnionFind(4)
    assert uf.union(0, 1, -1) and uf.union(1, 2, -1)
    rep0, s0 = uf.find(0)
    rep2, s2 = uf.find(2)
    assert rep0 == rep2 and s0 == s2  # 0 = -1 = 2
    assert not uf.union(0, 2, -1)  # 0 = -2 contradicts 0 = 2
    rep, sign = uf.resolve()
    assert rep[3] == 3 and sign[3] == 1


def test_eliminate_keeps_balances_of_more_terms_and_empty_rows():
    # raw 0 = raw 1 (a pair); rows: 0: r0 - r2 = 0 (two terms: alias), 1: r1 + r2 + r3 = 0 (kept),
    # 2: r0 - r1 = 0 (both in one class: 0 = 0, kept as an empty row for the analysis to report)
    pairs = (np.array([0]), np.array([1]))
    rows = (np.array([0, 0, 1, 1, 1, 2, 2]), np.array([0, 2, 1, 2, 3, 0, 1]),
            np.array([1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0]))
    var, sign, kept, kept_ids = eliminate(4, pairs, rows)
    assert var[0] == var[1] == var[2] and sign[0] == sign[2]
    assert sorted(kept_ids.tolist()) == [1, 2]
    k_rows, k_var, k_c = kept
    # row 1 in unknowns: 2 y[a] + y[b] (r1 and r2 are one unknown with sign +1; duplicates sum later)
    summed = np.bincount(k_var[k_rows == 0], weights=k_c[k_rows == 0])
    assert sorted(summed[summed != 0].tolist()) == [1.0, 2.0]
    assert not (k_rows == 1).any()  # row 2 lost every term
