"""The contract kit on every registered component, the plugin hook, docstrings and errors."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import bondflow
from bondflow import plugins
from bondflow.testing import check_components
from bondflow_electrical import Capacitor, Resistor
from bondflow_electrical.plugin import COMPONENTS



def test_contract_kit_passes_for_every_component():
    report = check_components(COMPONENTS)  # raises ContractError listing every failure
    # energy bookkeeping is really checked (not skipped) for the storing and dissipating elements
    for name in ("Resistor", "Capacitor", "Inductor", "IdealTransformer", "DCMotor", "Rotor", "EMF",
                 "IdealDiode", "ShockleyDiode", "NPN"):
        assert report.status(name, "energy") == {"ok"}, name


def test_check_plugin_passes_through_the_plugin_manager():
    """check_plugin as a user runs it (installed, or this source tree registered in-process)."""
    from bondflow.testing import check_plugin

    report = check_plugin("bondflow-electrical")
    assert report.ok
    assert {f.component.split("[")[0] for f in report.findings} >= set(COMPONENTS)


def test_entry_points_name_every_component_class():
    from bondflow.testing import entry_point_problems
    from bondflow_electrical import machines, passive, semiconductors, sensors, sources, switches

    pyproject = Path(__file__).parents[1] / "pyproject.toml"
    assert entry_point_problems(pyproject, (passive, sources, switches, semiconductors, machines, sensors),
                                ignore=("VoltageSource", "CurrentSource", "DCMotorModel")) == []
    meta = tomllib.loads(pyproject.read_text())
    assert meta["project"]["entry-points"]["bondflow"] == {"electrical": "bondflow_electrical.plugin"}
    assert meta["project"]["dependencies"] == ["bondflow>=0.1,<0.2"]


def test_components_come_through_the_plugin_manager():
    assert plugins.get_component("Resistor") is Resistor
    assert plugins.get_component("ElectricalGround").__name__ == "Ground"
    assert plugins.provider_of("Resistor").distribution == "bondflow-electrical"
    assert plugins.provider_of(Resistor).distribution == "bondflow-electrical"
    assert plugins.provider_of("Resistor").api == ">=1.0,<2"


@pytest.mark.parametrize("name", sorted(COMPONENTS))
def test_every_parameter_has_a_unit_and_a_documented_default(name):
    cls = COMPONENTS[name]
    doc = cls.__doc__
    for p in cls.parameters:
        assert p.default is not None and p.doc, (name, p.name)
        assert f"{p.name} [" in doc, f"{name}: docstring does not document parameter {p.name}"
    for st in cls.states:
        assert st.unit and st.name in doc, (name, st.name)


def test_wrong_unit_names_the_component_and_parameter():
    with pytest.raises(bondflow.UnitError, match=r"Capacitor: parameter 'C': expected units of F .*'3 ohm'"):
        Capacitor(C="3 ohm").check_values()


def test_unknown_parameter_is_named_with_a_suggestion():
    with pytest.raises(bondflow.ModelError, match=r"Resistor: unknown parameter 'r'; it takes \['R'\]"):
        Resistor(r=3.0)


def test_pwl_table_errors():
    from bondflow_electrical import PWLVoltage

    with pytest.raises(bondflow.ModelError, match="times must not decrease"):
        PWLVoltage(times=[0, 2, 1], values=[0, 1, 2])
    with pytest.raises(bondflow.ModelError, match="equally long"):
        PWLVoltage(times=[0, 1], values=[0])
    with pytest.raises(bondflow.UnitError, match=r"values\[1\]"):
        PWLVoltage(times=["0 s", "1 ms"], values=["0 V", "2 A"])


def test_pulse_width_must_fit_in_the_period():
    from bondflow_electrical import PulseVoltage
    from bondflow_electrical.examples import series_rlc

    m = series_rlc()
    m.add("bad", PulseVoltage(period="1 ms", width="2 ms"))
    m.add("r_bad", Resistor())
    m.connect(m.bad.p, m.r_bad.p)
    m.connect(m.r_bad.n, m.bad.n)
    with pytest.raises(bondflow.ModelError, match=r"bad: expected period > 0, rise, width, fall >= 0 and "
                                                  r"0 < rise \+ width \+ fall <= period, got period = 0.001 s"):
        m.compile()
