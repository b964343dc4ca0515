"""Ideal transformer ratio, ideal op-amp gain, Shockley diode operating point, switches, sensors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from bondflow import Model
from bondflow.signals import Sine
from bondflow.solver import solve
from bondflow_electrical import (Capacitor, ConstantVoltage, CurrentSensor, Ground, IdealSwitch, Resistor,
                                 ShockleyDiode, TimedSwitch, VoltageSensor)
from bondflow_electrical.examples import inverting_amplifier, transformer_load

from .helpers_electrical import value


def static(model: Model):
    dae = model.compile()
    res = solve(dae, 1e-3, rtol=1e-10, atol=1e-12, t_eval=[1e-3])
    assert res.success, res.message
    return dae, res


@pytest.mark.parametrize("n", [10.0, 0.25])
def test_ideal_transformer_ratio(n):
    Vp, R = 230.0, 50.0
    dae, res = static(transformer_load(V=Vp, n=n, R=R))
    v2 = value(dae, res, "load.p.e")[-1] - value(dae, res, "load.n.e")[-1]
    i1 = value(dae, res, "tr.p1.f")[-1]
    i2 = value(dae, res, "tr.p2.f")[-1]
    assert v2 == pytest.approx(Vp / n, rel=1e-12)
    assert i1 == pytest.approx(Vp / (n**2 * R), rel=1e-12)  # the load seen from the primary: n^2 R
    assert i2 == pytest.approx(-n * i1, rel=1e-12)
    assert Vp * i1 == pytest.approx(-v2 * i2, rel=1e-12)  # lossless


@pytest.mark.parametrize("R1,R2", [(1e3, 4.7e3), (2.2e3, 1e3)])
def test_inverting_amplifier_gain(R1, R2):
    Vin = 0.5
    dae, res = static(inverting_amplifier(V=Vin, R1=R1, R2=R2))
    assert value(dae, res, "r2.n.e")[-1] == pytest.approx(-R2 / R1 * Vin, rel=1e-12)
    assert abs(value(dae, res, "amp.in_n.e")[-1]) < 1e-12  # virtual ground
    assert abs(value(dae, res, "amp.in_n.f")[-1]) < 1e-15


def test_shockley_diode_operating_point():
    """5 V -> 1 kOhm -> diode: i = Is (exp(v / (N Vt)) - 1) and 5 = R i + v, solved by brentq."""
    Is, N, Vt = 1e-12, 1.5, 0.025852
    m = Model("dr")
    m.add("src", ConstantVoltage(V="5 V"))
    m.add("r", Resistor(R="1 kohm"))
    m.add("d", ShockleyDiode(Is=Is, N=N, Vt=Vt))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r.p)
    m.connect(m.r.n, m.d.p)
    m.node(m.src.n, m.d.n, m.gnd.p)
    m.r.values  # noqa: B018 - the resistor keeps its given value
    dae, res = static(m)
    v = brentq(lambda v: 5.0 - 1e3 * Is * (math.exp(v / (N * Vt)) - 1) - v, 0.0, 5.0, xtol=1e-15)
    assert value(dae, res, "d.p.e")[-1] == pytest.approx(v, rel=1e-9)


def _rc_switched(switch, control=None):
    m = Model("sw")
    m.add("src", ConstantVoltage(V="10 V"))
    m.add("s", switch)
    m.add("r", Resistor(R="100 ohm"))
    m.add("c", Capacitor(C="1 mF"))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.s.p)
    m.connect(m.s.n, m.r.p)
    m.connect(m.r.n, m.c.p)
    m.node(m.src.n, m.c.n, m.gnd.p)
    if control is not None:
        m.add("ctl", control)
        m.connect(m.ctl.y, m.s.control)
    return m


def test_timed_switch_closes_and_opens_as_events():
    """Closed from 0.05 s to 0.15 s: v_C = 10 (1 - exp(-(t - 0.05)/0.1)), then held."""
    m = _rc_switched(TimedSwitch(t_close="50 ms", t_open="150 ms"))
    dae = m.compile()
    t = np.linspace(0, 0.3, 61)
    res = solve(dae, 0.3, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.success, res.message
    tau = 0.1
    held = 10 * (1 - math.exp(-0.1 / tau))
    expected = np.where(t < 0.05, 0.0, np.where(t < 0.15, 10 * (1 - np.exp(-(t - 0.05) / tau)), held))
    np.testing.assert_allclose(res["c.v"], expected, atol=1e-7)
    np.testing.assert_allclose([e.t for e in res.events], [0.05, 0.15], atol=1e-9)


def test_signal_switch_follows_its_control_level():
    """Control sin(2 pi 5 t): closed while it is above 0.5, i.e. for 5 t in (1/12, 5/12) + k.
    v_C charges towards 10 V with tau = 0.1 s while closed and is held while open."""
    m = _rc_switched(IdealSwitch(threshold=0.5), Sine(amplitude=1.0, frequency=5.0))
    dae = m.compile()
    t = np.linspace(0, 0.5, 101)
    res = solve(dae, 0.5, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.success, res.message
    edges = sorted([(k + 1 / 12) / 5 for k in range(3)] + [(k + 5 / 12) / 5 for k in range(3)])
    edges = [e for e in edges if e < 0.5]
    np.testing.assert_allclose([e.t for e in res.events], edges, atol=1e-9)
    tau, v, exact = 0.1, 0.0, np.zeros_like(t)
    bounds = [0.0, *edges, 0.5]
    for k in range(len(bounds) - 1):
        a, b = bounds[k], bounds[k + 1]
        sel = (t >= a) & (t <= b)
        closed = k % 2 == 1
        exact[sel] = 10 + (v - 10) * np.exp(-(t[sel] - a) / tau) if closed else v
        v = 10 + (v - 10) * math.exp(-(b - a) / tau) if closed else v
    np.testing.assert_allclose(res["c.v"], exact, atol=1e-6)


def test_sensors_read_voltage_and_current():
    m = Model("meter")
    m.add("src", ConstantVoltage(V="3 V"))
    m.add("am", CurrentSensor())
    m.add("r", Resistor(R="1.5 ohm"))
    m.add("vm", VoltageSensor())
    m.add("gnd", Ground())
    m.connect(m.src.p, m.am.p)
    m.node(m.am.n, m.r.p, m.vm.p)
    m.node(m.src.n, m.r.n, m.vm.n, m.gnd.p)
    dae, res = static(m)
    assert value(dae, res, "am.i")[-1] == pytest.approx(2.0, rel=1e-12)
    assert value(dae, res, "vm.v")[-1] == pytest.approx(3.0, rel=1e-12)
