"""The waveforms of the sources, each integrated by a capacitor and compared with the exact charge."""

from __future__ import annotations

import numpy as np

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import Capacitor, Ground, PulseCurrent, PWLCurrent, SineCurrent


def _capacitor_fed_by(source) -> Model:
    m = Model("feed")
    m.add("src", source)
    m.add("c", Capacitor(C="2 F"))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.c.p)
    m.node(m.src.n, m.c.n, m.gnd.p)
    return m


def test_pwl_current_into_capacitor_integrates_the_table():
    """v_C = (1/C) * integral of the PWL current (trapezoids), with a jump in the table."""
    times, vals = [0.0, 1.0, 2.0, 2.0, 3.0], [0.0, 2.0, 2.0, -1.0, 0.0]
    dae = _capacitor_fed_by(PWLCurrent(times=times, values=vals)).compile()
    t = np.linspace(0, 4, 81)
    res = solve(dae, 4.0, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.success, res.message
    # exact charge of the table: 0..1: i = 2t; 1..2: i = 2; jump to -1 at 2; 2..3: i = -1 + (t - 2); 0 after
    u = np.clip(t - 2, 0, 1)
    charge = np.where(t < 1, t**2, np.where(t < 2, 1 + 2 * (t - 1), 3 - u + u**2 / 2))
    np.testing.assert_allclose(res["c.v"], charge / 2.0, atol=1e-7)
    assert sorted({round(e.t, 9) for e in res.events}) == [1.0, 2.0, 3.0]


def test_pulse_current_charges_in_steps():
    """A 1 A pulse (period 1 s, width 0.25 s, first edge at 0.5 s) into 2 F: +0.125 V per pulse."""
    src = PulseCurrent(I="1 A", period="1 s", width="0.25 s", start="0.5 s")
    dae = _capacitor_fed_by(src).compile()
    t = np.array([0.4, 0.625, 0.8, 1.4, 1.625, 2.9, 3.6])
    res = solve(dae, 4.0, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.success, res.message
    expected = np.array([0.0, 0.0625, 0.125, 0.125, 0.1875, 0.375, 0.425])
    np.testing.assert_allclose(res["c.v"], expected, atol=1e-7)
    edges = [e.t for e in res.events]
    np.testing.assert_allclose(edges, [0.5, 0.75, 1.5, 1.75, 2.5, 2.75, 3.5, 3.75], atol=1e-9)


def test_pulse_starting_at_zero_is_high_from_the_start():
    dae = _capacitor_fed_by(PulseCurrent(I=1.0, period=1.0, width=0.25)).compile()
    res = solve(dae, 2.5, rtol=1e-9, atol=1e-11, t_eval=[0.1, 0.5, 1.1, 2.5])
    assert res.success, res.message
    np.testing.assert_allclose(res["c.v"], np.array([0.1, 0.25, 0.35, 0.75]) / 2.0, atol=1e-8)
    np.testing.assert_allclose([e.t for e in res.events], [0.25, 1.0, 1.25, 2.0, 2.25], atol=1e-9)


def test_pwl_table_starting_at_zero():
    dae = _capacitor_fed_by(PWLCurrent(times=["0 s", "1 s"], values=["1 A", "0 A"])).compile()
    res = solve(dae, 2.0, rtol=1e-9, atol=1e-11, t_eval=[0.5, 2.0])
    assert res.success, res.message
    np.testing.assert_allclose(res["c.v"], np.array([0.375, 0.5]) / 2.0, atol=1e-8)


def test_delayed_sine_is_zero_before_its_start():
    """I = sin(2 pi (t - 0.5)) from 0.5 s: charge (1 - cos(2 pi (t - 0.5))) / (2 pi)."""
    dae = _capacitor_fed_by(SineCurrent(I=1.0, f=1.0, start=0.5)).compile()
    t = np.array([0.4, 0.75, 1.0, 1.5])
    res = solve(dae, 1.5, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.success, res.message
    q = np.where(t < 0.5, 0.0, (1 - np.cos(2 * np.pi * (t - 0.5))) / (2 * np.pi))
    np.testing.assert_allclose(res["c.v"], q / 2.0, atol=1e-8)
