"""RLC step response against its closed form; RC charging by the PWL and pulse sources."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import Capacitor, Ground, PulseCurrent, PWLCurrent, Resistor, StepVoltage
from bondflow_electrical.examples import series_rlc


def rlc_closed_form(t, V, R, L, C):
    """Capacitor voltage of a series RLC after a step V at t = 0 from rest (any damping)."""
    alpha, w0 = R / (2 * L), 1 / np.sqrt(L * C)
    if alpha < w0:
        wd = np.sqrt(w0**2 - alpha**2)
        return V * (1 - np.exp(-alpha * t) * (np.cos(wd * t) + alpha / wd * np.sin(wd * t)))
    s1, s2 = -alpha + np.sqrt(alpha**2 - w0**2), -alpha - np.sqrt(alpha**2 - w0**2)
    return V * (1 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))


@pytest.mark.parametrize("R", [2.0, 6.0], ids=["underdamped", "overdamped"])
def test_series_rlc_step_matches_closed_form(R):
    V, L, C = 1.0, 0.5, 0.1
    dae = series_rlc(V=V, R=R, L=L, C=C).compile()
    t = np.linspace(0.0, 5.0, 101)
    res = solve(dae, 5.0, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    # tolerance: 1e-6 of the step at rtol 1e-8 (the global error of BDF is a few times rtol)
    np.testing.assert_allclose(res["c.v"], rlc_closed_form(t, V, R, L, C), rtol=0, atol=1e-6)
    # the inductor current is C v'
    wd_check = C * np.gradient(rlc_closed_form(t, V, R, L, C), t)
    assert np.max(np.abs(res["l.i"][5:-5] - wd_check[5:-5])) < 5e-3


def test_rc_with_delayed_step_starts_at_the_event():
    """A step at start = 0.1 s into R-C: v = V (1 - exp(-(t - 0.1)/RC)) after, 0 before."""
    m = Model("rc")
    m.add("src", StepVoltage(V="5 V", start="100 ms"))
    m.add("r", Resistor(R="1 kohm"))
    m.add("c", Capacitor(C="100 uF"))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r.p)
    m.connect(m.r.n, m.c.p)
    m.node(m.src.n, m.c.n, m.gnd.p)
    dae = m.compile()
    t = np.linspace(0, 0.5, 51)
    res = solve(dae, 0.5, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    assert [round(e.t, 9) for e in res.events] == [0.1]
    expected = np.where(t < 0.1, 0.0, 5.0 * (1 - np.exp(-(t - 0.1) / 0.1)))
    np.testing.assert_allclose(res["c.v"], expected, atol=1e-6)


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
