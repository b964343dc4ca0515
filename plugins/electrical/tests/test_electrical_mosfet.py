"""Level-1 MOSFETs against closed forms: currents, a CMOS inverter's switching threshold, and the charge
balance of the charge-based capacitances over a cycle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import ConstantVoltage, Ground, NMOS, PMOS, PWLVoltage, SineVoltage
from bondflow_electrical.mosfets import EPS_OX, drain_current, terminal_charges
from bondflow_electrical.semiconductors import THERMAL_VOLTAGE_300K

IS = 1e-14


def _biased(device, v: dict[str, float]) -> Model:
    """``device`` with each pin held by a DC source against the ground."""
    m = Model("dc")
    m.add("q", device)
    m.add("gnd", Ground())
    refs = []
    for pin_, value in v.items():
        src = m.add(f"v{pin_}", ConstantVoltage(V=value))
        m.connect(src.p, getattr(m.q, pin_))
        refs.append(src.n)
    m.node(*refs, m.gnd.p, name="ref")
    return m


def _diode(v: float) -> float:
    return IS * (math.exp(v / THERMAL_VOLTAGE_300K) - 1)


# (v_GS, v_DS, v_BS) of the n-channel frame: saturation, triode, body effect, reverse (source and drain
# swapped), cut-off
BIASES = [(2.0, 3.0, 0.0), (2.0, 0.5, 0.0), (2.0, 0.5, -1.0), (1.5, -0.4, -0.5), (2.5, 2.0, -2.0), (0.3, 1.0, 0.0)]


@pytest.mark.parametrize("polarity", [1, -1], ids=["NMOS", "PMOS"])
@pytest.mark.parametrize("effects", [[], None], ids=["static", "charges"])
@pytest.mark.parametrize("bias", BIASES, ids=["sat", "triode", "body", "reverse", "body-sat", "cutoff"])
def test_drain_current_is_shichman_hodges(polarity, effects, bias):
    """The drain current at a DC bias (at rest: no capacitive current) against the closed form of the
    module docstring plus the bulk-drain diode's leakage, to 1e-9 relative (1e-20 A in cut-off)."""
    vgs, vds, vbs = bias
    kw = {} if effects is None else {"effects": effects}
    cls = NMOS if polarity == 1 else PMOS
    k = polarity
    dae = _biased(cls(**kw), {"g": k * vgs, "d": k * vds, "s": 0.0, "b": k * vbs}).compile()
    res = solve(dae, 1e-9, rtol=1e-10, atol=1e-16, t_eval=[1e-9])
    assert res.status == "success", res.message
    i_d = res["q.d.f"][-1]
    want = k * (drain_current(vgs, vds, vbs) - _diode(vbs - vds))
    assert abs(i_d - want) <= 1e-9 * abs(want) + 1e-20, (i_d, want)


def test_saturation_and_triode_closed_forms_by_hand():
    """The two regions written out: beta/2 (v_GS - V_T)^2 (1 + lambda v_DS) and beta (v_GT v_DS - v_DS^2/2)
    (1 + lambda v_DS), V_T = VTO + GAMMA (sqrt(PHI - v_BS) - sqrt(PHI))."""
    beta = 1e-4 * 10.0
    vt = 0.7 + 0.4 * (math.sqrt(0.7 + 1.0) - math.sqrt(0.7))
    assert drain_current(2.0, 3.0, -1.0) == pytest.approx(beta / 2 * (2.0 - vt) ** 2 * (1 + 0.02 * 3.0), rel=1e-14)
    assert drain_current(2.0, 0.5, -1.0) == pytest.approx(beta * ((2.0 - vt) * 0.5 - 0.125) * (1 + 0.01), rel=1e-14)
    assert drain_current(0.5, 1.0, 0.0) == 0.0


def _inverter(vdd: float, n_kw: dict, p_kw: dict, t_end: float) -> Model:
    """A static CMOS inverter whose input ramps from 0 to VDD over t_end (a PWL source)."""
    m = Model("inverter")
    m.add("gnd", Ground())
    m.add("vdd", ConstantVoltage(V=vdd))
    m.add("vin", PWLVoltage(times=[0.0, t_end], values=[0.0, vdd]))
    m.add("n", NMOS(effects=[], **n_kw))
    m.add("p", PMOS(effects=[], **p_kw))
    m.node(m.vin.p, m.n.g, m.p.g, name="in")
    m.node(m.n.d, m.p.d, name="out")
    m.node(m.gnd.p, m.vdd.n, m.vin.n, m.n.s, m.n.b, name="ground")
    m.node(m.vdd.p, m.p.s, m.p.b, name="supply")
    return m


def test_cmos_inverter_switching_threshold_of_matched_devices_is_half_the_supply():
    """Matched devices (KP W/L equal, VTO_p = -VTO_n, equal LAMBDA, bulks at their sources): by symmetry the
    transfer curve passes through V_out = V_in at V_DD / 2; the static inverter driven by a slow ramp
    puts the output there to 1e-6 V when the input crosses it (the curve's slope there is about -50)."""
    vdd, t_end = 3.3, 1.0
    m = _inverter(vdd, {"KP": 1e-4, "W": 10e-6, "L": 1e-6}, {"KP": 4e-5, "W": 25e-6, "L": 1e-6}, t_end)
    t_mid = t_end / 2  # v_in = V_DD / 2
    res = solve(m.compile(), t_end, rtol=1e-10, atol=1e-12, t_eval=[t_mid])
    assert res.status == "success", res.message
    out = res["n.d.e"][0]
    assert abs(out - vdd / 2) < 1e-6, out


def test_cmos_inverter_switching_threshold_of_unmatched_devices():
    """beta_p = 0.4 beta_n: V_M solves beta_n/2 (V - VTn)^2 (1 + lambda V) = beta_p/2 (V_DD - V - |VTp|)^2
    (1 + lambda (V_DD - V)) (both saturated, no body effect); the simulated output equals the input there
    to 1e-6 V. (With lambda = 0 that is (VTn + r (V_DD - |VTp|)) / (1 + r), r = sqrt(beta_p / beta_n),
    1.4217 V here; lambda moves it by 0.3 mV.)"""
    vdd, t_end, lam = 3.3, 1.0, 0.02
    bn, bp = 1e-4 * 10.0, 4e-5 * 10.0
    m = _inverter(vdd, {"KP": 1e-4, "W": 10e-6, "L": 1e-6}, {"KP": 4e-5, "W": 10e-6, "L": 1e-6}, t_end)

    def balance(v):
        return bn / 2 * (v - 0.7) ** 2 * (1 + lam * v) - bp / 2 * (vdd - v - 0.7) ** 2 * (1 + lam * (vdd - v))

    v_m = brentq(balance, 0.7, vdd - 0.7, xtol=1e-14)
    r = math.sqrt(bp / bn)
    assert abs(v_m - (0.7 + r * (vdd - 0.7)) / (1 + r)) < 2e-3
    res = solve(m.compile(), t_end, rtol=1e-10, atol=1e-12, t_eval=[v_m / vdd * t_end])
    assert res.status == "success", res.message
    assert abs(res["n.d.e"][0] - v_m) < 1e-6, (res["n.d.e"][0], v_m)


def test_charge_is_conserved_over_a_cycle():
    """An NMOS (charges on) with its gate and drain driven by sines of 1 and 2 MHz, so that over the
    common 1 us period it passes through accumulation, depletion, inversion, saturation and both
    orientations of the channel, source at 0 V, bulk at -1.5 V (junctions reverse-biased). The pins'
    capacitive currents (measured minus the channel's and diodes' closed-form currents) integrated from
    0 (trapezoids on 8001 points) equal the change of the charge functions Q_x(v(t)) at every time, to
    1e-4 of the largest charge swing, and return to 0 after the cycle, to the same; the four charges sum
    to zero (1e-20 C) and so do the four pin currents (KCL, 1e-15 A)."""
    m = Model("cycle")
    q = m.add("q", NMOS())
    m.add("gnd", Ground())
    srcs = {"g": SineVoltage(V=1.5, offset=1.0, f="1 MHz", phase=-math.pi / 2),
            "d": SineVoltage(V=1.0, f="2 MHz", phase=0.3), "s": ConstantVoltage(V=0.0),
            "b": ConstantVoltage(V=-1.5)}
    refs = []
    for pin_, src in srcs.items():
        m.add(f"v{pin_}", src)
        m.connect(m[f"v{pin_}"].p, getattr(q, pin_))
        refs.append(m[f"v{pin_}"].n)
    m.node(*refs, m.gnd.p, name="ref")
    T = 1e-6
    res = solve(m.compile(), T, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, T, 8001))
    assert res.status == "success", res.message
    t = res.t
    v = {p: res[f"q.{p}.e"] for p in "gdsb"}
    ids = np.array([drain_current(g - s, d - s, b - s) for g, d, s, b in zip(v["g"], v["d"], v["s"], v["b"])])
    static = {"g": 0 * t, "d": ids - np.vectorize(_diode)(v["b"] - v["d"]),
              "s": -ids - np.vectorize(_diode)(v["b"] - v["s"])}
    static["b"] = -(static["g"] + static["d"] + static["s"])
    Q = terminal_charges(q, v)
    assert np.abs(sum(Q.values())).max() < 1e-20
    assert np.abs(sum(res[f"q.{p}.f"] for p in "gdsb")).max() < 1e-15
    swing = max(np.ptp(Q[p]) for p in "gdsb")
    for p_ in "gdsb":
        i_cap = res[f"q.{p_}.f"] - static[p_]
        through = np.concatenate([[0.0], np.cumsum((i_cap[1:] + i_cap[:-1]) / 2 * np.diff(t))])
        assert np.abs(through - (Q[p_] - Q[p_][0])).max() < 1e-4 * swing, p_
        assert abs(through[-1]) < 1e-4 * swing, p_


def test_charges_at_rest_follow_the_oxide_capacitance():
    """In strong inversion with v_DS = 0 the gate charge grows with v_GS at C = W L eps_ox / TOX plus the
    two overlaps (to 1 %, the smoothing's and body-charge pinning's share); in accumulation at C plus
    overlaps too."""
    dev = NMOS(GAMMA=0.0)
    C = 10e-6 * 1e-6 * EPS_OX / 20e-9
    ov = (3e-10 + 3e-10) * 10e-6 + 2e-10 * 1e-6
    dv = 1e-3
    for vg, want in ((3.0, C + ov), (-3.0, C + ov)):
        q1 = terminal_charges(dev, dict(g=vg, d=0.0, s=0.0, b=0.0))["g"]
        q2 = terminal_charges(dev, dict(g=vg + dv, d=0.0, s=0.0, b=0.0))["g"]
        assert (q2 - q1) / dv == pytest.approx(want, rel=1e-2), vg
