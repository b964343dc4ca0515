"""check_grounded: a circuit part without a ground is named before the solver finds it singular."""

from __future__ import annotations

import pytest

from bondflow import Model, ModelError
from bondflow.solver import solve
from bondflow_electrical import Capacitor, ConstantVoltage, Ground, IdealTransformer, Resistor, check_grounded
from bondflow_electrical import examples


@pytest.mark.parametrize("build", [examples.series_rlc, examples.transistor_amplifier, examples.half_wave_rectifier,
                                   examples.inverting_amplifier, examples.transformer_load,
                                   examples.dc_motor_drive])
def test_example_circuits_are_grounded(build):
    check_grounded(build())


def test_ungrounded_loop_is_named_and_is_really_singular():
    m = Model("rc")
    m.add("src", ConstantVoltage(V=1.0))
    m.add("r", Resistor())
    m.add("c", Capacitor())
    m.connect(m.src.p, m.r.p)
    m.connect(m.r.n, m.c.p)
    m.node(m.c.n, m.src.n)
    with pytest.raises(ModelError, match=r"pins c\.n, c\.p, r\.n, r\.p, src\.n, src\.p has no ground.*ElectricalGround"):
        check_grounded(m)
    res = solve(m.compile(), 1.0)  # what the user would otherwise see
    assert res.status == "failed" and "singular" in res.message


def test_transformer_secondary_needs_its_own_ground():
    m = Model("tr")
    m.add("src", ConstantVoltage(V=10.0))
    m.add("tr", IdealTransformer(n=2.0))
    m.add("load", Resistor(R=5.0))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.tr.p1)
    m.node(m.src.n, m.tr.n1, m.gnd.p)
    m.connect(m.tr.p2, m.load.p)
    m.connect(m.load.n, m.tr.n2)
    with pytest.raises(ModelError, match=r"load\.n, load\.p, tr\.n2, tr\.p2 has no ground"):
        check_grounded(m)
