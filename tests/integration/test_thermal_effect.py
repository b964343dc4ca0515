"""The core's cross-domain effect ``thermal`` across the shipped plugins: a mechanical damper and a
hydraulic orifice heat a thermal mass, and what they dissipate arrives as heat."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import scenes

MASS = """
mass = { type = "HeatCapacity", c = "100 J/K", T0 = "300 K" }
"""


def run(components: str, nodes: str, expressions: str, t_end: str = "10 s"):
    text = f"""
[scene]
name = "heat"
[effects]
on = ["thermal"]
[components]
{components}{MASS}
[connections.nodes]
{nodes}
[simulation]
t_end = "{t_end}"
rtol = 1e-9
atol = 1e-10
points = 11
[outputs]
record = ["mass.port.e"]
expressions = {{ {expressions} }}
"""
    result = scenes.loads(text).run()
    assert result.status == "success", result.message
    return result


def test_a_damper_driven_at_constant_speed_heats_the_mass():
    # 2 m/s across 5 N*s/m: P = d v**2 = 20 W, so T = 300 K + 20 W t / 100 J/K
    r = run('drive = { type = "ConstantVelocity", v = "2 m/s" }\nwall = { type = "Fixed" }\n'
            'damper = { type = "Damper", d = "5 N*s/m" }\n',
            'a = ["wall.flange", "damper.a"]\nb = ["damper.b", "drive.flange"]\nhot = ["damper.heat", "mass.port"]',
            'P_mech = "damper.b.e * (damper.b.f - damper.a.f)", Q_heat = "-damper.heat.e * damper.heat.f"')
    assert np.allclose(r["P_mech"], 20.0, rtol=1e-9)
    assert np.allclose(r["Q_heat"], r["P_mech"], rtol=1e-9)
    assert np.allclose(r["mass.port.e"], 300.0 + 0.2 * r.t, rtol=0, atol=1e-6)


def test_an_orifice_turns_the_pressure_drop_into_heat():
    r = run('pump = { type = "PressureSource", p = "10 bar" }\ntank = { type = "Tank" }\n'
            'orifice = { type = "Orifice", A = "1 mm**2" }\n',
            'a = ["pump.port", "orifice.a"]\nb = ["orifice.b", "tank.port"]\nhot = ["orifice.heat", "mass.port"]',
            'P_hyd = "(orifice.a.e - orifice.b.e) * orifice.a.f", Q_heat = "-orifice.heat.e * orifice.heat.f"')
    P = float(r["P_hyd"][0])
    assert P > 0 and np.allclose(r["P_hyd"], P, rtol=1e-9)
    assert np.allclose(r["Q_heat"], P, rtol=1e-9)
    assert np.allclose(r["mass.port.e"], 300.0 + P * r.t / 100.0, rtol=0, atol=1e-6)


def test_the_effect_is_offered_only_to_dissipative_components():
    from bondflow import plugins

    assert "thermal" in plugins.get_component("Resistor").offered_effects()
    assert "thermal" in plugins.get_component("Orifice").offered_effects()
    assert "thermal" not in plugins.get_component("Capacitor").offered_effects()
    assert "thermal" not in plugins.get_component("Mass").offered_effects()
    with pytest.raises(scenes.SceneError, match="unknown effect 'thermal'.*Capacitor offers no effects"):
        scenes.loads('[components]\nc = { type = "Capacitor", effects = ["thermal"] }\n').build()


def test_the_plugins_build_on_the_cores_shared_bases():
    """Issue 26: the two-port and sensor bases were written again in electrical, mechanical and hydraulic."""
    from bondflow.interfaces import AcrossSensor, RelativeSensor, ThroughSensor, TwoPort
    from bondflow_electrical import CurrentSensor, PotentialSensor, TwoPin, VoltageSensor
    from bondflow_hydraulic import PressureSensor, VolumeFlowSensor
    from bondflow_hydraulic.interfaces import TwoPort as HydraulicTwoPort
    from bondflow_mechanical import ForceSensor, SpeedSensor, TorqueSensor, VelocitySensor
    from bondflow_mechanical.interfaces import RotationalTwoFlange, TwoFlange
    from bondflow_thermal import TemperatureSensor

    for base in (TwoPin, HydraulicTwoPort, TwoFlange, RotationalTwoFlange):
        assert issubclass(base, TwoPort) and "equations" not in vars(base), base
    assert issubclass(VoltageSensor, RelativeSensor)
    for cls in (PotentialSensor, PressureSensor, VelocitySensor, SpeedSensor, TemperatureSensor):
        assert issubclass(cls, AcrossSensor) and "equations" not in vars(cls), cls
    for cls in (CurrentSensor, VolumeFlowSensor, ForceSensor, TorqueSensor):
        assert issubclass(cls, ThroughSensor) and "equations" not in vars(cls), cls
