"""Half-wave rectifier with the ideal diode: switching times and output voltage against
the piecewise closed-form solution; a pure resistive load switches at the source's zeros."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import Ground, IdealDiode, Resistor, SineVoltage
from bondflow_electrical.examples import half_wave_rectifier

V, F, PHASE, RS, C, R = 10.0, 50.0, -0.5, 1.0, 100e-6, 1000.0
W = 2 * np.pi * F


def vs(t):
    return V * np.sin(W * t + PHASE)


def closed_form_events(t_end: float):
    """Switching times and v_C(t) of the rectifier, piecewise in closed form.

    Off: C v' = -v / R, v = v_off exp(-(t - t_off) / (R C)); turns on when vs(t) = v(t).
    On: C v' = (vs - v) / Rs - v / R, v = v_p(t) + (v_on - v_p(t_on)) exp(-a (t - t_on)) with
    a = (R + Rs) / (R Rs C) and v_p = A sin(w t + phase) + B cos(w t + phase),
    A = g a / (a^2 + w^2), B = -g w / (a^2 + w^2), g = V / (Rs C); turns off when
    the diode current (vs - v) / Rs falls to 0. Roots by brentq on these formulas.
    """
    a = (R + RS) / (R * RS * C)
    g = V / (RS * C)
    A, B = g * a / (a**2 + W**2), -g * W / (a**2 + W**2)

    def vp(t):
        return A * np.sin(W * t + PHASE) + B * np.cos(W * t + PHASE)

    pieces, events = [], []
    t0, v0, on = 0.0, 0.0, False
    while t0 < t_end:
        if on:
            def v(t, t0=t0, v0=v0):
                return vp(t) + (v0 - vp(t0)) * np.exp(-a * (t - t0))

            def h(t, v=v):  # diode current * Rs; falls through 0 at the turn-off
                return vs(t) - v(t)
        else:
            def v(t, t0=t0, v0=v0):
                return v0 * np.exp(-(t - t0) / (R * C))

            def h(t, v=v):  # diode voltage; rises through 0 at the turn-on
                return vs(t) - v(t)
        grid = np.linspace(t0 + 1e-7, t0 + 1.5 / F, 30001)
        hv = h(grid)
        k = np.flatnonzero((hv[:-1] > 0) & (hv[1:] <= 0)) if on else np.flatnonzero((hv[:-1] < 0) & (hv[1:] >= 0))
        t1 = brentq(h, grid[k[0]], grid[k[0] + 1], xtol=1e-15, rtol=1e-15)
        pieces.append((t0, t1, v))
        events.append(t1)
        t0, v0, on = t1, v(t1), not on
    return [e for e in events if e < t_end], pieces


@pytest.fixture(scope="module")
def run():
    dae = half_wave_rectifier(V=V, f=F, phase=PHASE, Rs=RS, C=C, R=R).compile()
    t_end = 0.06
    t = np.linspace(0, t_end, 601)
    res = solve(dae, t_end, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    return res, t, t_end


def test_diode_switching_times_match_closed_form(run):
    res, t, t_end = run
    expected, _ = closed_form_events(t_end)
    got = [e.t for e in res.events]
    assert len(got) == len(expected), (got, expected)
    # on at the source's rise above v_C, off when the current returns to zero: to 1e-7 s
    # (the event is located on the dense output, whose error at rtol 1e-8 is ~1e-8 V against
    # slopes of ~10^3 V/s)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-7)


def test_output_voltage_matches_closed_form(run):
    res, t, t_end = run
    _, pieces = closed_form_events(t_end)
    exact = np.empty_like(t)
    for a, b, f in pieces:
        sel = (t >= a) & (t <= b)
        exact[sel] = f(t[sel])
    np.testing.assert_allclose(res["c.v"], exact, rtol=0, atol=1e-5)
    # ripple: the output never goes negative and stays below the peak
    assert res["c.v"].min() >= -1e-9 and res["c.v"].max() < V


def test_resistive_load_switches_at_the_source_zeros():
    """Sine -> ideal diode -> R: on when the source rises through 0, off when it falls through 0."""
    m = Model("hw")
    m.add("src", SineVoltage(V=5.0, f=10.0, phase=-1.0))
    m.add("d", IdealDiode())
    m.add("load", Resistor(R=100.0))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.d.p)
    m.connect(m.d.n, m.load.p)
    m.node(m.src.n, m.load.n, m.gnd.p)
    dae = m.compile()
    t = np.linspace(0, 0.3, 301)
    res = solve(dae, 0.3, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    w = 2 * np.pi * 10.0
    expected = sorted([(1.0 + 2 * np.pi * k) / w for k in range(3)] + [(1.0 + np.pi + 2 * np.pi * k) / w
                                                                       for k in range(3)])
    np.testing.assert_allclose([e.t for e in res.events], expected, atol=1e-9)
    src = 5.0 * np.sin(w * t - 1.0)
    np.testing.assert_allclose(res["load.p.e"], np.maximum(src, 0.0), atol=1e-7)


def bridge_rectifier():
    from bondflow_electrical import Capacitor

    m = Model("bridge")
    m.add("src", SineVoltage(V=10.0, f=50.0, phase=-0.3))
    m.add("rs", Resistor(R=0.5))
    for k in range(1, 5):  # a tiny off-conductance keeps the source's potential defined when all are off
        m.add(f"d{k}", IdealDiode(Goff=1e-9))
    m.add("c", Capacitor(C=220e-6))
    m.add("load", Resistor(R=500.0))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.rs.p)
    m.node(m.rs.n, m.d1.p, m.d3.n, name="a")
    m.node(m.src.n, m.d2.p, m.d4.n, name="b")
    m.node(m.d1.n, m.d2.n, m.c.p, m.load.p, name="plus")
    m.node(m.d3.p, m.d4.p, m.c.n, m.load.n, m.gnd.p, name="minus")
    return m


BRIDGE = dict(V=10.0, f=50.0, phase=-0.3, Rs=0.5, C=220e-6, R=500.0)


def bridge_closed_form(t_end: float, V=10.0, f=50.0, phase=-0.3, Rs=0.5, C=220e-6, R=500.0):
    """Switching times of the ideal bridge (Goff -> 0) in closed form, as for the half wave
    with |vs| for vs: a pair conducts while |vs| > v_C, with s = sign(vs) fixed over the
    interval, C v' = (s vs - v) / Rs - v / R, so v = s v_p(t) + (v_on - s v_p(t_on)) e^(-a (t - t_on));
    off, v = v_off e^(-(t - t_off) / (R C)). At t = 0, vs = V sin(phase) < 0 and v_C = 0: d2 and
    d3 conduct from the start. Returns [(t, "on" | "off", s)] and the pieces (t0, t1, v(t))."""
    w = 2 * np.pi * f
    a = (R + Rs) / (R * Rs * C)
    g = V / (Rs * C)
    A, B = g * a / (a**2 + w**2), -g * w / (a**2 + w**2)

    def vs(t):
        return V * np.sin(w * t + phase)

    def vp(t):
        return A * np.sin(w * t + phase) + B * np.cos(w * t + phase)

    events, pieces = [(0.0, "on", -1.0)], []
    t0, v0, on, sgn = 0.0, 0.0, True, -1.0
    while t0 < t_end:
        if on:
            def v(t, t0=t0, v0=v0, sgn=sgn):
                return sgn * vp(t) + (v0 - sgn * vp(t0)) * np.exp(-a * (t - t0))

            def h(t, v=v, sgn=sgn):  # the pair's current * Rs: falls through 0 at the turn-off
                return sgn * vs(t) - v(t)
        else:
            def v(t, t0=t0, v0=v0):
                return v0 * np.exp(-(t - t0) / (R * C))

            def h(t, v=v):  # the larger pair voltage: rises through 0 at the turn-on
                return np.abs(vs(t)) - v(t)
        grid = np.linspace(t0 + 1e-7, t0 + 1.0 / f, 20001)
        hv = h(grid)
        k = np.flatnonzero((hv[:-1] > 0) & (hv[1:] <= 0)) if on else np.flatnonzero((hv[:-1] < 0) & (hv[1:] >= 0))
        t1 = brentq(h, grid[k[0]], grid[k[0] + 1], xtol=1e-15, rtol=1e-15)
        pieces.append((t0, t1, v))
        if not on:
            sgn = float(np.sign(vs(t1)))
        on = not on
        events.append((t1, "on" if on else "off", sgn))
        t0, v0 = t1, v(t1)
    return [e for e in events if e[0] < t_end], pieces


def test_bridge_rectifier_switches_diodes_in_pairs():
    """Ideal bridge (Goff = 1e-9 S), source 10 V sin(2 pi 50 t - 0.3), Rs = 0.5 Ohm, C = 220 uF,
    R = 500 Ohm. The two diodes of a pair reach zero current at the same instant; both must turn
    off there (one event), and d2 + d3, forward biased at the start, turn on at t = 0. Checked:
    every event switches one whole pair, alternately d2 + d3 (vs < 0) and d1 + d4 (vs > 0);
    event times against the closed form to 1e-8 s (measured 3e-10 s); v_C to 1e-5 V (measured
    4e-7 V; the leak Goff |v| ~ 1e-8 A against a 20 mA load is not in the closed form)."""
    t_end = 0.06
    dae = bridge_rectifier().compile()
    t = np.linspace(0, t_end, 601)
    res = solve(dae, t_end, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    expected, pieces = bridge_closed_form(t_end)
    # event function w of diode j (j = 0..3) is number 1 + 4 k + j (k: its k-th function; 0 is the sine's)
    groups = [tuple(sorted({(w - 1) % 4 for w in e.which})) for e in res.events]
    assert len(groups) == len(expected), (groups, expected)
    want = [(1, 2) if s < 0 else (0, 3) for _, _, s in expected]
    assert groups == want, (groups, want)
    np.testing.assert_allclose([e.t for e in res.events], [e[0] for e in expected], rtol=0, atol=1e-8)
    exact = np.empty_like(t)
    for a, b, f in pieces:
        sel = (t >= a) & (t <= b)
        exact[sel] = f(t[sel])
    np.testing.assert_allclose(res["c.v"], exact, rtol=0, atol=1e-5)
