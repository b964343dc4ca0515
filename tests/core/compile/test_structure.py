"""Pass 5, structure and index (bondflow.compile.structure.classify): kinds, equation kinds, index, errors."""

from __future__ import annotations

import pytest

from bondflow import Model, One, Zero
from bondflow.compile.aliases import join_aliases
from bondflow.compile.assemble import assemble
from bondflow.compile.flatten import flatten
from bondflow.compile.groups import group_kernels
from bondflow.compile.structure import StructuralError, classify
from bondflow.dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2
from bondflow.elements import C, I, R, SE, SF, TF

from ..helpers import series_rlc


def classified(model):
    flat = flatten(model)
    ports = join_aliases(flat)
    return classify(assemble(flat, ports, group_kernels(flat, ports)))


def test_states_are_differential_port_variables_algebraic_index_one():
    dae = classified(series_rlc())
    kinds = dict(zip(dae.names, dae.kinds.tolist()))
    assert kinds["l.p"] == kinds["c.q"] == DIFFERENTIAL
    assert {k for n, k in kinds.items() if n not in ("l.p", "c.q")} == {ALGEBRAIC}
    assert dae.index == 1


def test_two_inertias_on_a_rigid_gear_are_index_two():
    m = Model("gears")
    m.add("src", SE(E=1.0, domain="rotational"))
    a, b = m.add("a", One()), m.add("b", One(domain="rotational"))
    m.add("J1", I(I=1.0))
    m.add("J2", I(I=2.0))
    m.add("tf", TF(m=3.0))
    m.connect(m.src.port, a)
    m.connect(a, m.J1.port)
    m.connect(a, m.tf.p1)
    m.connect(m.tf.p2, b)
    m.connect(b, m.J2.port)
    dae = classified(m)
    assert dae.index == 2
    kinds = dict(zip(dae.names, dae.kinds.tolist()))
    assert kinds["J1.p"] == kinds["J2.p"] == DIFFERENTIAL
    # the inertias' efforts are fixed only through the constraint w2 = w1 / 3, differentiated once
    assert kinds["J1.port.e"] == kinds["J2.port.e"] == INDEX2
    assert (dae.eq_kinds == CONSTRAINT).sum() >= 1


def test_a_singular_model_names_its_components():
    m = Model("m")
    m.add("a", SE(E=5.0, domain="electrical"))
    m.add("b", SE(E=3.0, domain="electrical"))
    n = m.add("node", Zero())
    m.add("load", R(R=1.0))
    m.connect(m.a.port, n)
    m.connect(m.b.port, n)
    m.connect(n, m.load.port)
    with pytest.raises(StructuralError, match="structurally singular.*around a, b, node") as info:
        classified(m)
    assert info.value.kind == "singular" and info.value.rows


def test_a_flow_source_into_a_capacitor_chain_is_index_one():
    m = Model("m")
    m.add("src", SF(F=1.0, domain="electrical"))
    n = m.add("n", Zero())
    m.add("c", C(C=1.0))
    m.add("r", R(R=1.0))
    m.connect(m.src.port, n)
    m.connect(n, m.c.port)
    m.connect(n, m.r.port)
    dae = classified(m)
    assert dae.index == 1 and dict(zip(dae.names, dae.kinds.tolist()))["c.q"] == DIFFERENTIAL
