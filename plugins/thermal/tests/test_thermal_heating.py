"""The core's thermal effect: a resistor heats a thermal mass (the shipped example scene), and without the
effect nothing changes."""

import math
from pathlib import Path

import numpy as np
import pytest

from bondflow import scenes

EXAMPLE = Path(__file__).parents[1] / "examples" / "resistor_heating.toml"


@pytest.fixture(scope="module")
def heating():
    return scenes.load(EXAMPLE).run()


def test_electrical_power_leaves_as_heat(heating):
    assert heating.status == "success", heating.message
    P_el, Q_heat = heating["P_el"], heating["Q_heat"]
    assert np.allclose(P_el, 24.0, rtol=1e-9)  # V**2/R = 144/6 W
    assert np.allclose(Q_heat, P_el, rtol=1e-9, atol=1e-9)  # W: all of it through the heat port
    assert heating.units[heating.names.index("Q_heat")] == "W"


def test_temperature_follows_the_closed_form(heating):
    t = heating.t
    exact = 293.15 + 48.0 * (1 - np.exp(-t / 100.0))  # Ta + P/G (1 - exp(-t G/c)), K
    assert np.max(np.abs(heating["mass.port.e"] - exact)) < 1e-5
    assert heating["mass.port.e"][-1] == pytest.approx(293.15 + 48.0 * (1 - math.exp(-3.0)), abs=1e-5)


def test_without_the_effect_nothing_changes():
    text = EXAMPLE.read_text()
    electrical = "\n".join(line for line in text.splitlines() if not line.startswith(("on =", "[effects]"))
                           and not any(k in line for k in ("mass", "loss", "ambient", "hot =", "room =",
                                                             "Q_heat", "plot =")))
    electrical = electrical.replace('record = ["mass.port.e"]', 'record = ["r.p.f"]')
    plain = scenes.loads(electrical)
    dae = plain.compile()
    assert not any("heat" in n for n in dae.names)
    resistor = plain.built.leaves["r"]
    assert resistor.active_effects == frozenset() and [p.name for p in resistor.port_specs()] == ["p", "n"]
    heated = scenes.load(EXAMPLE)
    heated.compile()
    assert heated.built.leaves["r"].active_effects == {"thermal"}
    assert [p.name for p in heated.built.leaves["r"].port_specs()] == ["p", "n", "heat"]
    kernels = {g.kernel.type_name: g.kernel.n_eq for g in dae.groups}
    assert kernels["Resistor"] == 2  # the current balance and Ohm's law: no heat-port equation compiled
    assert {g.kernel.type_name: g.kernel.n_eq for g in heated.dae.groups}["Resistor"] == 3
