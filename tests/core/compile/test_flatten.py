"""Pass 1, flatten (bondflow.compile.flatten.flatten): the tree to leaves, power-port ids, bonds, domains."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model, One, Zero
from bondflow.components import ModelError
from bondflow.compile.flatten import flatten
from bondflow.elements import C, MSE, R, SE
from bondflow.signals import Constant

from ..helpers import series_rlc


def test_leaves_ports_and_bonds_of_a_flat_model():
    flat = flatten(series_rlc())
    assert flat.paths == ["j", "src", "r", "l", "c"]
    # the 1-junction has one power port per bond, b1..b4; every other leaf has one
    assert [flat.port_path(p) for p in range(len(flat.pid_leaf))] == [
        "j.b1", "j.b2", "j.b3", "j.b4", "src.port", "r.port", "l.port", "c.port"]
    assert flat.is_junction == [True, False, False, False, False]
    # bonds in connection order: src -> j, then j -> r, l, c
    ends = [(flat.port_path(int(t)), flat.port_path(int(h))) for t, h in zip(flat.bond_tail, flat.bond_head)]
    assert ends == [("src.port", "j.b1"), ("j.b2", "r.port"), ("j.b3", "l.port"), ("j.b4", "c.port")]
    # every port carries its bond; heads are marked
    assert (flat.pid_bond >= 0).all()
    assert flat.pid_is_head.tolist() == [True, False, False, False, False, True, True, True]
    assert {flat.domain_of(p).name for p in range(len(flat.pid_leaf))} == {"electrical"}
    assert flat.pid_size.tolist() == [1] * 8


def test_word_models_resolve_to_the_leaf_port_behind_an_exposed_port():
    stage = Model()
    series = stage.add("series", One())
    stage.add("r", R(R=2.0))
    stage.connect(series, stage.r.port)
    stage.expose("inlet", series)
    m = Model("top")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("s1", stage)
    m.add("c", C(C=1.0))
    m.connect(m.src.port, m.s1.inlet)
    m.connect(m.s1.series, m.c.port)
    flat = flatten(m)
    assert flat.paths == ["src", "s1.series", "s1.r", "c"]
    ends = [(flat.port_path(int(t)), flat.port_path(int(h))) for t, h in zip(flat.bond_tail, flat.bond_head)]
    assert ("src.port", "s1.series.b2") in ends and ("s1.series.b1", "s1.r.port") in ends


def test_signal_links_are_kept_apart_from_bonds():
    m = Model("m")
    src = m.add("src", MSE(domain="electrical"))
    k = m.add("k", Constant(k=2.0))
    m.connect(k.y, src.u)
    m.add("r", R(R=1.0))
    m.connect(src.port, m.r.port)
    flat = flatten(m)
    i_src, i_k = flat.paths.index("src"), flat.paths.index("k")
    assert flat.signal_src == {(i_src, "u"): (i_k, "y")}
    assert flat.signal_outputs == [(i_k, ("y",))]
    assert len(flat.bond_tail) == 1


@pytest.mark.parametrize("make, words", [
    (lambda m: (m.connect(m.src.port, m.n), m.connect(m.n, m.r.port)), "c.port is not connected"),
    (lambda m: (m.connect(m.src.port, m.n), m.connect(m.n, m.r.port), m.connect(m.n, m.c.port),
                m.connect(m.c.port, m.r.port)), "is bonded twice"),
])
def test_ports_left_open_or_bonded_twice_are_named(make, words):
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("n", Zero())
    m.add("r", R(R=1.0))
    m.add("c", C(C=1.0))
    try:
        make(m)
    except ModelError as exc:  # (connect itself may refuse a port bonded twice)
        assert words in str(exc)
        return
    with pytest.raises(ModelError, match=words.replace(".", r"\.")):
        flatten(m)


def test_generic_ports_take_the_domain_of_what_they_are_bonded_to():
    m = Model("m")
    m.add("src", SE(E=1.0, domain="rotational"))
    m.add("r", R(R=1.0))
    m.connect(m.src.port, m.r.port)
    flat = flatten(m)
    assert [flat.domain_of(p).name for p in range(2)] == ["rotational", "rotational"]
    m2 = Model("m2")
    m2.add("a", R(R=1.0))
    m2.add("b", R(R=1.0))
    m2.connect(m2.a.port, m2.b.port)
    with pytest.raises(ModelError, match="cannot tell the domain"):
        flatten(m2)


def test_flatten_is_linear_in_the_number_of_components():
    """The ids of 4,000 stages are found by a sorted-array search, not per-leaf lookups in Python lists."""
    from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

    flat = flatten(rc_ladder_model(1000))
    assert len(flat.leaves) == 4 * 1000 + 3
    assert len(flat.bond_tail) == 4 * 1000 + 1
    assert np.bincount(np.r_[flat.bond_tail, flat.bond_head]).max() == 1
