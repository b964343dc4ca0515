"""Each law against its closed form: cooling through a conductance, a resistance and by convection,
heating by a heat flow source, radiation to a bath at 0 K, and the sensors."""

import math

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_thermal import (Convection, HeatCapacity, HeatFlowSensor, HeatFlowSource, Radiation,
                              TemperatureSensor, TemperatureSource, ThermalConductance, ThermalResistance)

T_ROOM, T_HOT = 293.15, 353.15


def cooling(link, c=800.0):
    """A body at 80 degC losing heat through ``link`` into a room held at 20 degC."""
    m = Model("cup")
    m.add("cup", HeatCapacity(c=c, T0=T_HOT))
    m.add("link", link)
    m.add("room", TemperatureSource(T=T_ROOM))
    m.node(m.cup.port, m.link.a)
    m.node(m.link.b, m.room.port)
    return m


@pytest.mark.parametrize("link, G", [(ThermalConductance(G="2 W/K"), 2.0), (ThermalResistance(R="0.5 K/W"), 2.0),
                                     (Convection(h="8 W/(m**2*K)", A="0.25 m**2"), 2.0)])
def test_cooling_is_exponential(link, G):
    t = np.linspace(0.0, 800.0, 9)
    res = solve(cooling(link).compile(), 800.0, rtol=1e-9, atol=1e-9, t_eval=t)
    exact = T_ROOM + (T_HOT - T_ROOM) * np.exp(-t * G / 800.0)  # tau = c/G = 400 s
    assert np.max(np.abs(res["cup.port.e"] - exact)) < 1e-5  # K
    # the heat leaving the cup is G (T - T_room), carried as the entropy flow Q/T
    T = res["cup.port.e"]
    assert np.allclose(-res["cup.port.f"] * T, G * (T - T_ROOM), rtol=1e-6, atol=1e-9)


def test_heat_flow_source_heats_linearly_and_the_sensors_read_it():
    m = Model("heater")
    m.add("body", HeatCapacity(c="500 J/K", T0="300 K"))
    m.add("heater", HeatFlowSource(Q="25 W"))
    m.add("meter", HeatFlowSensor())
    m.add("thermometer", TemperatureSensor())
    m.node(m.heater.port, m.meter.a)
    m.node(m.meter.b, m.body.port, m.thermometer.port)
    res = solve(m.compile(), 100.0, rtol=1e-10, atol=1e-10, t_eval=np.linspace(0, 100, 5))
    assert np.allclose(res["thermometer.T"], 300.0 + 25.0 * res.t / 500.0, rtol=0, atol=1e-6)  # T0 + Q t / c
    assert np.allclose(res["meter.Q"], 25.0, rtol=1e-9)  # W, from heater to body


def test_radiation_to_a_bath_at_absolute_zero():
    """c T' = -eps sigma A T**4: T = T0 / (1 + 3 eps sigma A T0**3 t / c)**(1/3)."""
    c, eps, A, T0 = 50.0, 0.8, 0.01, 1000.0
    m = Model("glow")
    m.add("body", HeatCapacity(c=c, T0=T0))
    m.add("rad", Radiation(eps=eps, A=A))
    m.add("space", TemperatureSource(T=1e-9))  # (T > 0: a temperature is absolute)
    m.node(m.body.port, m.rad.a)
    m.node(m.rad.b, m.space.port)
    t = np.linspace(0.0, 200.0, 5)
    res = solve(m.compile(), 200.0, rtol=1e-10, atol=1e-10, t_eval=t)
    k = 3 * eps * 5.670374419e-8 * A * T0 ** 3 / c
    assert np.allclose(res["body.port.e"], T0 / (1 + k * t) ** (1 / 3), rtol=1e-7)


def test_entropy_is_produced_where_heat_flows_downhill():
    res = solve(cooling(ThermalConductance(G=2.0)).compile(), 400.0, rtol=1e-9, atol=1e-9,
                t_eval=np.linspace(0, 400, 5))
    produced = res["link.b.f"] * -1 - res["link.a.f"]  # entropy out at b minus entropy in at a [W/K]
    assert np.all(produced[:-1] > 0)
    assert math.isclose(float(produced[0]), 2.0 * 60.0 * (1 / T_ROOM - 1 / T_HOT), rel_tol=1e-6)
