"""Every bad model gets an error that names the component, port or parameter."""

import pytest

from bondflow import Component, Model, ModelError, One, Power, State, StructuralError, UnitError, Zero
from bondflow.elements import C, GY, I, R, SE, SF


def test_dangling_port_is_named():
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("r", R(R=1.0))
    j = m.add("j", One())
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.add("c", C(C=1.0))  # never bonded
    with pytest.raises(ModelError, match=r"dangling port: c\.port is not connected"):
        m.compile()


def test_bond_between_different_domains_names_both_ports():
    m = Model("m")
    m.add("v", SE(E=1.0, domain="electrical"))
    m.add("w", I(I=1.0, domain="rotational"))
    m.connect(m.v.port, m.w.port)
    with pytest.raises(ModelError, match=r"different domains: v\.port is electrical, w\.port is rotational"):
        m.compile()


def test_two_effort_sources_on_one_zero_junction_are_named():
    m = Model("m")
    z = m.add("z", Zero(domain="electrical"))
    m.add("s1", SE(E=1.0))
    m.add("s2", SE(E=2.0))
    m.add("r", R(R=1.0))
    for x in ("s1", "s2", "r"):
        m.connect(z, m[x].port)
    with pytest.raises(StructuralError) as err:
        m.compile()
    msg = str(err.value)
    assert "structurally singular" in msg and "s1" in msg and "s2" in msg
    assert err.value.kind == "singular"


def test_two_flow_sources_on_one_one_junction_are_named():
    m = Model("m")
    j = m.add("j", One(domain="translational"))
    m.add("f1", SF(F=1.0))
    m.add("f2", SF(F=2.0))
    m.add("c", C(C=1.0))
    for x in ("f1", "f2", "c"):
        m.connect(j, m[x].port)
    with pytest.raises(StructuralError, match="f1.*f2|f2.*f1"):
        m.compile()


class PositionLock(Component):
    """Holds a position at zero: x' = f, x = 0 (a position-level constraint: index three)."""

    ports = (Power("port", "translational"),)
    states = (State("x", "m"),)

    def equations(self, s):
        return [s.der(s.x) - s.port.f, s.x]


def test_index_above_two_names_the_constraint():
    m = Model("m")
    j = m.add("j", One())
    m.add("push", SE(E=1.0))
    m.add("mass", I(I=1.0))
    m.add("lock", PositionLock())
    for x in ("push", "mass", "lock"):
        m.connect(j, m[x].port)
    with pytest.raises(StructuralError) as err:
        m.compile()
    assert err.value.kind == "index" and err.value.index == 3
    msg = str(err.value)
    assert msg.startswith("index 3: write the constraint at velocity level: the equations of lock must be "
                          "differentiated twice")
    assert "docs/own-dae.md" in msg
    assert "lock (PositionLock: x = 0)" in msg


def test_wrong_unit_names_component_parameter_expected_and_given():
    m = Model("m")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("r", R(R="3 kg"))
    m.connect(m.src.port, m.r.port)
    with pytest.raises(UnitError) as err:
        m.compile()
    msg = str(err.value)
    assert "r: parameter 'R'" in msg and "expected units of V/A" in msg and "'3 kg'" in msg


def test_right_unit_in_other_scale_is_converted():
    m = Model("m")
    m.add("src", SE(E="5 mV", domain="electrical"))
    m.add("r", R(R="2 kohm"))
    m.connect(m.src.port, m.r.port)
    dae = m.compile()
    assert dae.param("r.R") == pytest.approx(2000.0)
    assert dae.param("src.E") == pytest.approx(0.005)


def test_fixed_unit_checked_at_construction():
    class Spring(Component):
        from bondflow import Param

        ports = (Power("port", "translational"),)
        parameters = (Param("k", "N/m", 1.0),)
        states = (State("x", "m"),)

        def equations(self, s):
            return [s.der(s.x) - s.port.f, s.port.e - s.k * s.x]

    sp = Spring(k="3 N/mm")
    sp.check_values()
    with pytest.raises(UnitError, match=r"parameter 'k'.*expected units of N/m.*'3 kg'"):
        Spring(k="3 kg").check_values()


def test_unknown_parameter_suggests_the_right_one():
    with pytest.raises(ModelError, match=r"unknown parameter 'RR' \(did you mean 'R'\?\)"):
        R(RR=1.0)


def test_unknown_effect_is_named():
    with pytest.raises(ModelError, match=r"unknown effect 'damping'"):
        R(effects=["damping"])


def test_port_bonded_twice():
    m = Model("m")
    m.add("a", R(R=1.0, domain="electrical"))
    m.add("b", R(R=1.0))
    m.add("c", R(R=1.0))
    m.connect(m.a.port, m.b.port)
    m.connect(m.a.port, m.c.port)
    with pytest.raises(ModelError, match=r"port a\.port is bonded twice"):
        m.compile()


def test_unbalanced_component_is_reported():
    class Bad(Component):
        ports = (Power("port", "electrical"),)

        def equations(self, s):
            return [s.port.e, s.port.f]

    m = Model("m")
    m.add("bad", Bad())
    m.add("r", R(R=1.0))
    m.connect(m.bad.port, m.r.port)
    with pytest.raises(ModelError, match=r"Bad: 2 equations for 1 unknowns"):
        m.compile()


def test_unconnected_signal_input():
    from bondflow.elements import MSE

    m = Model("m")
    m.add("src", MSE(domain="electrical"))
    m.add("r", R(R=1.0))
    m.connect(m.src.port, m.r.port)
    with pytest.raises(ModelError, match=r"signal input src\.u is not connected"):
        m.compile()


def test_gyrator_between_domains_is_fine():
    m = Model("m")
    m.add("v", SE(E=1.0, domain="electrical"))
    m.add("gy", GY(r=0.1))
    m.add("b", R(R=1.0, domain="rotational"))
    m.connect(m.v.port, m.gy.p1)
    m.connect(m.gy.p2, m.b.port)
    dae = m.compile()
    assert dae.index == 1  # algebraic only
    assert dae.units[dae.lookup("b.port.f")[0]] == "rad/s"


def _source_and_sine():
    from bondflow.elements import MSE
    from bondflow.signals import Sine

    m = Model("m")
    m.add("src", MSE(domain="electrical"))
    m.add("sine", Sine(amplitude=1.0, frequency=1.0))
    m.add("r", R(R=1.0))
    m.connect(m.src.port, m.r.port)
    return m


def test_a_signal_input_linked_twice_is_named():
    from bondflow.signals import Sine

    m = _source_and_sine()
    m.add("sine2", Sine(amplitude=1.0, frequency=2.0))
    m.connect(m.sine.y, m.src.u)
    m.connect(m.sine2.y, m.src.u)
    with pytest.raises(ModelError, match=r"signal input src\.u is linked twice"):
        m.compile()


def test_an_unlinked_signal_input_is_named():
    m = _source_and_sine()
    with pytest.raises(ModelError, match=r"signal input src\.u is not connected"):
        m.compile()


def test_a_power_port_bonded_to_a_word_models_signal_is_named():
    from bondflow.signals import Sine

    class Box(Model):
        def __init__(self, name=None, /):
            super().__init__(name)
            self.add("sine", Sine(amplitude=1.0, frequency=1.0))
            self.expose("out", self.sine.y)

    m = _source_and_sine()
    m.connect(m.sine.y, m.src.u)
    m.add("box", Box())
    m.add("c", C(C=1.0))
    with pytest.raises(ModelError, match=r"cannot connect power port c\.port to signal port box\.out"):
        m.connect(m.c.port, m.box.out)


def test_a_port_of_a_component_never_added_is_named():
    m = Model("m")
    m.add("v", SE(E=1.0, domain="electrical"))
    stray = R(R=1.0)
    m.connect(m.v.port, stray.port)
    with pytest.raises(ModelError, match=r"never added to the model \(use model\.add\)"):
        m.compile()


def test_ports_joined_only_to_generic_elements_are_named():
    m = Model("m")
    m.add("r", R(R=1.0))
    m.add("c", C(C=1.0))
    m.connect(m.r.port, m.c.port)
    with pytest.raises(ModelError, match=r"cannot tell the domain of ports r\.port, c\.port"):
        m.compile()


def test_word_model_ports_resolve_to_the_leaves_behind_them():
    class Stage(Model):
        def __init__(self, name=None, /):
            super().__init__(name)
            node = self.add("node", Zero())
            self.add("c", C(C=2.0))
            self.connect(node, self.c.port)
            self.expose("inlet", node)

    m = Model("m")
    m.add("v", SE(E=3.0, domain="electrical"))
    m.add("stage", Stage())
    m.connect(m.v.port, m.stage.inlet)
    dae = m.compile()
    assert "stage.c.q" in dae.names
