"""Diode rectifiers over many cycles (bondflow-electrical) and a relief valve (bondflow-hydraulic)."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model
from bondflow.signals import Sine
from bondflow.solver import solve

from .checks import assert_steps_sound
from .plugin_paths import plugin

elec = plugin("electrical")
hyd = plugin("hydraulic")
from bondflow_electrical.examples import half_wave_rectifier  # noqa: E402 - after the plugin path is set

V, F = 10.0, 50.0


@pytest.mark.parametrize("cycles", [10, pytest.param(100, marks=pytest.mark.slow)])
def test_ideal_diode_rectifier_switches_twice_a_cycle_for_many_cycles(cycles):
    """Ideal diode, Rs = 1 Ohm, C = 100 uF, R = 1 kOhm: the diode turns on and off once
    a cycle each (2 events a cycle, no chattering however long the run); the output
    stays within [0, V]; the steady ripple repeats: its minimum (where the diode
    turns on) is the same from cycle to cycle (to 1e-5 V) once settled."""
    t_end = cycles / F
    res = solve(half_wave_rectifier(V=V, f=F).compile(), t_end, rtol=1e-7, atol=1e-9)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    n_ev = len(res.events)
    assert 2 * cycles - 2 <= n_ev <= 2 * cycles + 1, n_ev
    v = res["c.p.e"] - res["c.n.e"]
    assert v.min() >= -1e-9 and v.max() <= V * (1 + 1e-9)
    minima = [v[(res.t >= k / F) & (res.t < (k + 1) / F)].min() for k in range(cycles // 2, cycles)]
    assert np.ptp(minima) <= 1e-5, minima
    assert_steps_sound(res, floor=1e-9)


def bridge(diode, phase=-0.5, **diode_params) -> Model:
    """A full-wave bridge: source (Rs = 1 Ohm) between a and b, diodes a->out, b->out,
    ret->a, ret->b, C = 100 uF and R = 1 kOhm from out to ret (grounded). While
    |v_s| is below two diode drops all four diodes block and nodes a and b float:
    only the diodes' off-state conductance (Gmin, Goff) ties them down."""
    m = Model("bridge")
    m.add("src", elec.SineVoltage(V=V, f=F, phase=phase))
    m.add("rs", elec.Resistor(R=1.0))
    for k in range(1, 5):
        m.add(f"d{k}", diode(**diode_params))
    m.add("c", elec.Capacitor(C=100e-6))
    m.add("load", elec.Resistor(R=1000.0))
    m.add("gnd", elec.Ground())
    m.connect(m.src.p, m.rs.p)
    m.node(m.rs.n, m.d1.p, m.d3.n, name="a")
    m.node(m.src.n, m.d2.p, m.d4.n, name="b")
    m.node(m.d1.n, m.d2.n, m.c.p, m.load.p, name="out")
    m.node(m.d3.p, m.d4.p, m.c.n, m.load.n, m.gnd.p, name="ret")
    return m


@pytest.mark.parametrize("diode, params, drop", [
    pytest.param(elec.ShockleyDiode, {"Gmin": 1e-12}, 0.9, marks=pytest.mark.slow),
    pytest.param(elec.IdealDiode, {"Goff": 1e-9}, 0.0)])
def test_full_wave_bridge_rectifies_both_half_waves(diode, params, drop):
    """Shockley diodes (exponential law: stiff, no events) with SPICE's usual
    Gmin = 1e-12 S (the case that needed the Newton rule of docs/solver.md: a matrix
    from an earlier step gets no first-iteration acceptance on an old rate estimate;
    before, the step fell to 8e-14 s or the run failed at t = 0.178 s), or ideal
    diodes (two switch at once at every half wave) with
    Goff = 1e-9 S; the source starts at sin(-0.5) < 0. Over 10 cycles: finite, the output never
    passes the source peak less two diode drops (at most 0.9 V each for the
    Shockley law at these currents, 0 for ideal diodes) and never goes below 0;
    with ideal diodes d2 + d3 (forward biased at the start) turn on at t = 0, every event
    switches one whole pair (two diodes whose currents reach zero at the same instant turn
    off together) and at most 4 switchings a cycle (no chattering); in the steady
    state the ripple has the period 1/(2 f) (both half waves conduct)."""
    t_end = 10 / F
    res = solve(bridge(diode, **params).compile(), t_end, rtol=1e-6, atol=1e-9)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    v = res["c.p.e"] - res["c.n.e"]
    assert v.min() >= -1e-6 and v.max() <= V * (1 + 1e-9)
    if diode is elec.IdealDiode:
        assert len(res.events) <= 4 * 10 + 2, len(res.events)
        assert res.events[0].t == 0.0
        # function w of diode j (0..3) is 1 + 4 k + j (k: its k-th function; 0 is the source's)
        pairs = [tuple(sorted({(w - 1) % 4 for w in e.which})) for e in res.events]
        assert pairs[0] == (1, 2) and all(p in ((0, 3), (1, 2)) for p in pairs), pairs
    # both half waves charge: the output peaks once per half period in the last cycles
    t = np.linspace(8 / F, t_end, 2001)
    vv = np.interp(t, res.t, v)
    half = len(t) // 4  # 1/(2f) = a quarter of the last two cycles
    peaks = [vv[i * half:(i + 1) * half].max() for i in range(4)]
    assert np.ptp(peaks) <= 1e-3 * V, peaks
    assert min(peaks) >= V - 2 * drop - 0.5, peaks  # minus the drops and the Rs / ripple loss
    assert_steps_sound(res, floor=1e-10)


@pytest.mark.parametrize("diode", [elec.ShockleyDiode, elec.IdealDiode])
@pytest.mark.filterwarnings("error::RuntimeWarning")  # (trial iterates overflow the diode's exp: not the user's warning)
def test_bridge_with_floating_nodes_is_solved_or_rejected_clearly(diode):
    """Without an off-state conductance (Gmin = 0 / Goff = 0) the blocked bridge
    leaves nodes a and b floating: the ideal-diode model is singular, the Shockley
    one nearly so (its conductance is ~Is/Vt = 4e-11 S). Either the run is right
    (output within [0, V]) or it fails with a message naming the floating
    potentials or the singular matrix: never NaN, never silently wrong."""
    zero = {"Gmin": 0.0} if diode is elec.ShockleyDiode else {"Goff": 0.0}
    res = solve(bridge(diode, **zero).compile(), 3 / F, rtol=1e-6, atol=1e-9, max_steps=20_000)
    assert np.all(np.isfinite(res.y))
    if res.status == "success":
        v = res["c.p.e"] - res["c.n.e"]
        assert v.min() >= -1e-6 and v.max() <= V * (1 + 1e-9)
    else:
        msg = res.message
        assert "at t =" in msg and ("singular" in msg or any(n in msg for n in ("rs.n.e", "rs.p.e", "src.n.e",
                                                                              "d1.p.e", "d2.p.e"))), msg


def test_rectifier_starting_at_a_zero_of_the_source_charges_in_the_first_half_wave():
    """Source V sin(2 pi f t) from t = 0 (phase 0): the diode starts off at v = 0 with v
    rising, so it must turn on at t = 0 (the solver's rule for a function departing from
    zero at the start) and conduct in the first positive half wave. Closed form while on:
    C v' = (vs - v) / Rs - v / R from v(0) = 0, v = v_p(t) - v_p(0) e^(-a t) with a = (R + Rs) /
    (R Rs C), v_p = A sin(w t) + B cos(w t), A = g a / (a^2 + w^2), B = -g w / (a^2 + w^2),
    g = V / (Rs C); off when the current (vs - v) / Rs falls to 0 (brentq). Checked: the first
    event at t = 0 exactly, the turn-off time to 1e-7 s (measured 1.3e-12 s), v_C over the conduction
    to 1e-5 V (measured 9e-9 V)."""
    from scipy.optimize import brentq

    Rs, C, R = 1.0, 100e-6, 1000.0
    w = 2 * np.pi * F
    a, g = (R + Rs) / (R * Rs * C), V / (Rs * C)
    A, B = g * a / (a**2 + w**2), -g * w / (a**2 + w**2)

    def v_on(t):
        return A * np.sin(w * t) + B * np.cos(w * t) - B * np.exp(-a * t)

    t_off = brentq(lambda t: V * np.sin(w * t) - v_on(t), 0.2 / F, 0.5 / F, xtol=1e-15)
    te = np.linspace(0.0, t_off, 201)
    res = solve(half_wave_rectifier(V=V, f=F, phase=0.0, Rs=Rs, C=C, R=R).compile(), 1 / F, rtol=1e-8,
                atol=1e-10, t_eval=te)
    assert res.status == "success", res.message
    assert res.events[0].t == 0.0
    assert res.events[1].t == pytest.approx(t_off, abs=1e-7)
    assert len(res.events) == 2  # on at 0, off (it turns on again only in the next cycle)
    np.testing.assert_allclose(res["c.v"][:-1], v_on(te[:-1]), rtol=0, atol=1e-5)
    assert res["c.v"].max() >= 0.9 * V


def relief_circuit(Q_mean=1e-4, Q_amp=2e-4, f=20.0, V=2e-4, p_set=1e7, G=2e-9) -> Model:
    """A pulsating pump flow Q(t) = Q_mean + Q_amp sin(2 pi f t) into a line volume
    V with a relief valve to tank: the flow reverses every cycle, so the valve opens
    and closes twice a period."""
    m = Model("relief")
    m.add("pump", hyd.SignalFlowSource())
    m.add("flow", Sine(amplitude=Q_amp, frequency=f, offset=Q_mean))
    m.connect(m.flow.y, m.pump.u)
    m.add("line", hyd.Chamber(V=V, p="99 bar"))
    m.add("relief", hyd.ReliefValve(p_set=p_set, G=G, G_leak=0.0))
    m.add("tank", hyd.Tank())
    m.node(m.pump.port, m.line.port, m.relief.a)
    m.node(m.relief.b, m.tank.port)
    return m


@pytest.mark.parametrize("cycles", [10, pytest.param(200, marks=pytest.mark.slow)])
def test_relief_valve_under_pulsating_flow_opens_and_closes_cleanly(cycles):
    """The line's hydraulic capacitance C = V / beta = 1.3e-13 m^3/Pa with G = 2e-9
    gives a time constant of 67 us against a 50 ms period (stiff). Checks: 2
    switchings a cycle (no chattering); the pressure never passes p_set +
    max(Q) / G; volume is conserved: the tank receives the pumped volume
    integral Q dt less what the line stored, C (p(T) - p(0))."""
    Q_mean, Q_amp, f, V, p_set, G = 1e-4, 2e-4, 20.0, 2e-4, 1e7, 2e-9
    beta = 1.5e9  # the Chamber's default bulk modulus
    t_end = cycles / f
    res = solve(relief_circuit(Q_mean, Q_amp, f, V, p_set, G).compile(), t_end, rtol=1e-7, atol=1e-12)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    assert 2 * cycles - 2 <= len(res.events) <= 2 * cycles + 2, len(res.events)
    p = res["line.port.e"]
    assert p.max() <= p_set + (Q_mean + Q_amp) / G * (1 + 1e-6)
    pumped = Q_mean * t_end + Q_amp * (1 - np.cos(2 * np.pi * f * t_end)) / (2 * np.pi * f)
    stored = V / beta * (p[-1] - p[0])
    assert res["tank.V"][-1] == pytest.approx(pumped - stored, rel=1e-5)
    assert_steps_sound(res, floor=1e-10)
