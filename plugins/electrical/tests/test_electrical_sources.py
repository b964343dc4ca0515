"""The waveforms of the sources, each integrated by a capacitor and compared with the exact charge."""

from __future__ import annotations

import numpy as np
import pytest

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


def _trapezoid_charge(t, amp, start, rise, width, fall, period):
    """The exact integral of a trapezoidal pulse from 0 to each t (numbers)."""
    def one(tt):
        if tt <= start:
            return 0.0
        k, tau = divmod(tt - start, period)
        area = amp * (rise / 2 + width + fall / 2)
        if tau < rise:
            part = amp * tau**2 / (2 * rise)
        elif tau < rise + width:
            part = amp * (rise / 2 + tau - rise)
        elif tau < rise + width + fall:
            x = tau - rise - width
            part = amp * (rise / 2 + width + x - x**2 / (2 * fall))
        else:
            part = area
        return k * area + part
    return np.array([one(x) for x in np.atleast_1d(t)])


def test_trapezoidal_pulse_current_integrates_exactly_and_lands_on_every_corner():
    """SPICE's PULSE with rise and fall times (1 A, start 0.5 s, rise 0.1 s, width 0.2 s, fall 0.3 s,
    period 1 s) into 2 F: v_C is the exact integral of the trapezoid / C to 1e-9 V; the source's corners are
    its stop times, and a step ends on each of them (to the bit)."""
    src = PulseCurrent(I="1 A", start="0.5 s", rise="0.1 s", width="0.2 s", fall="0.3 s", period="1 s")
    dae = _capacitor_fed_by(src).compile()
    corners = [0.5 + k + c for k in range(3) for c in (0.0, 0.1, 0.3, 0.6)]
    assert dae.stop_times(0.0, 3.0) == pytest.approx(sorted(c for c in corners if c <= 3.0), abs=1e-15)
    res = solve(dae, 3.0, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    assert res.stats["stops"] == len([c for c in corners if c < 3.0])
    for c in corners:
        if c < 3.0:
            assert np.any(np.abs(res.t - c) <= 1e-15 * c), c
    want = _trapezoid_charge(res.t, 1.0, 0.5, 0.1, 0.2, 0.3, 1.0) / 2.0
    np.testing.assert_allclose(res["c.v"], want, atol=1e-9)


def test_pwl_breakpoints_are_stop_times():
    """A PWL table's breakpoints are stop times: the steps land on each (1 s, 2 s, 3 s)."""
    times, vals = [0.0, 1.0, 2.0, 2.0, 3.0], [0.0, 2.0, 2.0, -1.0, 0.0]
    dae = _capacitor_fed_by(PWLCurrent(times=times, values=vals)).compile()
    assert dae.stop_times(0.0, 4.0) == [1.0, 2.0, 3.0]
    res = solve(dae, 4.0, rtol=1e-9, atol=1e-11)
    assert res.success, res.message
    for tk in (1.0, 2.0, 3.0):
        assert np.any(res.t == tk), tk
