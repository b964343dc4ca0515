"""Pass 3, kernels (bondflow.compile.groups.group_kernels): leaves by type, kernels, index arrays, values."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Component, Model, One, Param, Power
from bondflow.components import ModelError
from bondflow.compile.aliases import join_aliases
from bondflow.compile.flatten import flatten
from bondflow.compile.groups import group_kernels
from bondflow.elements import C, I, R, SE

from ..helpers import series_rlc


def passes(model):
    flat = flatten(model)
    ports = join_aliases(flat)
    return flat, ports, group_kernels(flat, ports)


def two_loops() -> Model:
    """Two RC loops on one source: R and C twice, so each type has two instances."""
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    top = m.add("top", One())
    m.connect(m.src.port, top)
    for k in (1, 2):
        m.add(f"r{k}", R(R="2 kohm" if k == 1 else 3.0))
        m.add(f"c{k}", C(C=1e-6 * k, q=f"{k} uC"))
    for x in ("r1", "c1", "r2", "c2"):
        m.connect(top, m[x].port)
    return m


def test_one_group_per_type_in_the_order_of_first_instances():
    flat, ports, gr = passes(two_loops())
    assert [g.kernel.type_name for g in gr.groups] == ["SE", "R", "C"]
    assert [[flat.paths[i] for i in g.leaves] for g in gr.groups] == [["src"], ["r1", "r2"], ["c1", "c2"]]
    # rows: SE 1, R 2 x 1, C 2 x 2, consecutive
    assert [g.row0 for g in gr.groups] == [0, 1, 3] and gr.n_rows == 7


def test_parameters_in_si_given_values_and_defaults():
    _, _, gr = passes(two_loops())
    r, c = gr.groups[1], gr.groups[2]
    assert r.P[r.kernel.params.index("R")].tolist() == [2000.0, 3.0]  # "2 kohm" converted, 3.0 as SI
    assert c.P[c.kernel.params.index("C")].tolist() == pytest.approx([1e-6, 2e-6], rel=1e-15)
    # the charges' initial values, in y0 at their own unknowns
    q = c.L[c.kernel.local.index(next(lv for lv in c.kernel.local if lv.name == "q"))]
    assert gr.y0[q].tolist() == pytest.approx([1e-6, 2e-6], rel=1e-15)


def test_index_arrays_point_at_the_port_unknowns_and_own_unknowns_follow_them():
    flat, ports, gr = passes(series_rlc())
    assert gr.n_var == ports.n_port_vars + 2  # l.p and c.q
    for g in gr.groups:
        k = g.kernel
        n_port = len(k.local) - sum(lv.kind in ("state", "var") for lv in k.local)
        assert (g.L[:n_port] < ports.n_port_vars).all()
        assert (g.L[n_port:] >= ports.n_port_vars).all()
        assert set(np.unique(g.S).tolist()) <= {-1, 1}
    # the one-junction's common flow: every component reads the same unknown
    flows = {int(g.L[g.kernel.local.index(next(lv for lv in g.kernel.local if lv.name == "port.f")), 0])
             for g in gr.groups}
    assert len(flows) == 1
    assert [u for units in gr.own_units for u in units] == ["Wb", "C"]  # l.p in V s, c.q in A s


class Leak(Component):
    """A resistor whose resistance has no default (for the missing-parameter check)."""

    ports = (Power("port"),)
    parameters = (Param("Rl", "{port.e}/{port.f}", None, "resistance"),)

    def equations(self, s):
        return [s.port.e - s.Rl * s.port.f]


def test_a_missing_parameter_and_a_value_out_of_range_name_the_instance():
    m = series_rlc()
    m.c.values["C"] = -1.0
    with pytest.raises(ModelError, match=r"^c: parameter 'C' = -1 F is out of range"):
        passes(m)
    m2 = Model("m")
    m2.add("src", SE(E=1.0, domain="electrical"))
    m2.add("leak", Leak())
    m2.connect(m2.src.port, m2.leak.port)
    with pytest.raises(ModelError, match=r"^leak: parameter 'Rl' has no default and was not given \(expected a "
                                         r"value in V/A\)"):
        passes(m2)
    m3 = Model("m")
    m3.add("src", SE(E=1.0, domain="electrical"))
    m3.add("l", I(I=1.0, p=float("nan")))
    m3.connect(m3.src.port, m3.l.port)
    with pytest.raises(ModelError, match="initial value of 'p'.*not a finite number"):
        passes(m3)
