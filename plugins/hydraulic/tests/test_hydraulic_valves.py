"""Valves and restrictions: relief valve cracking at its set pressure, check valve, orifice law,
the 4/3 directional valve, pump, pipe and accumulator against closed forms."""

import math

import numpy as np
import pytest

from bondflow import Model
from bondflow.signals import Constant, Ramp
from bondflow.solver import solve
from bondflow_hydraulic import (Accumulator, Chamber, CheckValve, DirectionalValve43, DoubleActingCylinder,
                                FlowSource, Orifice, Pipe, PressureSource, Pump, ReliefValve, SignalPressureSource,
                                Tank, VolumeFlowSensor)
from bondflow_hydraulic.interfaces import orifice_flow
from bondflow_mechanical import ConstantSpeed, Mass

BETA = 1.5e9


def test_relief_valve_cracks_at_its_set_pressure():
    # a flow Q into a closed volume: p = beta Q t / V until p_set, then p -> p_set + Q / G
    Q, V, p_set, G = 1e-4, 2e-4, 1e7, 2e-9
    model = Model("relief")
    model.add("pump", FlowSource(Q=Q))
    model.add("line", Chamber(V=V))
    model.add("relief", ReliefValve(p_set="100 bar", G=G, G_leak=0.0))
    model.add("tank", Tank())
    model.node(model.pump.port, model.line.port, model.relief.a)
    model.node(model.relief.b, model.tank.port)
    res = solve(model.compile(), 0.05, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    t_crack = p_set * V / (BETA * Q)
    assert [e.which for e in res.events] == [[0]]
    assert res.events[0].t == pytest.approx(t_crack, rel=1e-7)
    p = res["line.port.e"]
    before = res.t < t_crack
    assert np.allclose(p[before], BETA * Q * res.t[before] / V, rtol=1e-7, atol=1.0)
    assert np.all(p <= p_set + Q / G + 1.0)
    # after cracking: C p' = Q - G (p - p_set), p = p_set + (Q/G)(1 - exp(-(t - t_crack) G beta / V))
    after = res.t > t_crack
    tau = V / (BETA * G)
    p_exact = p_set + Q / G * (1 - np.exp(-(res.t[after] - t_crack) / tau))
    assert np.allclose(p[after], p_exact, rtol=1e-6)
    assert p[-1] == pytest.approx(p_set + Q / G, rel=1e-6)
    # the volume pumped since cracking went to the tank, apart from what compressed the line further
    stored = V / BETA * (p[-1] - p_set)
    assert res["tank.V"][-1] == pytest.approx(Q * (res.t[-1] - t_crack) - stored, rel=1e-5)


def test_check_valve_blocks_reverse_flow_and_opens_at_cracking_pressure():
    # the supply ramps from -5 bar to +5 bar in 1 s across a check valve into a tank
    G, p_crack = 1e-9, 2e4
    model = Model("check")
    model.add("supply", SignalPressureSource())
    model.add("ramp", Ramp(offset=-5e5, slope=1e6))
    model.add("valve", CheckValve(p_crack=p_crack, G=G))
    model.add("tank", Tank())
    model.add("flow", VolumeFlowSensor())
    model.connect(model.ramp.y, model.supply.u)
    model.node(model.supply.port, model.valve.a)
    model.node(model.valve.b, model.flow.a)
    model.node(model.flow.b, model.tank.port)
    t = np.linspace(0, 1, 101)
    res = solve(model.compile(), 1.0, t_eval=t, rtol=1e-9, atol=1e-16)
    assert res.success, res.message
    t_open = (5e5 + p_crack) / 1e6
    assert len(res.events) == 1 and res.events[0].t == pytest.approx(t_open, abs=1e-9)
    p = -5e5 + 1e6 * t
    closed, opened = t < t_open - 1e-6, t > t_open + 1e-6
    assert np.allclose(res["flow.y"][closed], 1e-15 * p[closed], rtol=1e-6, atol=1e-22)  # leakage only
    assert np.allclose(res["flow.y"][opened], G * (p[opened] - p_crack), rtol=1e-8, atol=1e-16)


def test_orifice_square_root_law_and_laminar_limit():
    A, Cd, rho, dp_tr = 2e-5, 0.61, 850.0, 1e3
    for dp in (1e6, 1e5, 1e4, 10.0, -1e5):
        model = Model("orifice")
        model.add("hi", PressureSource(p=dp))
        model.add("orif", Orifice(A=A, Cd=Cd, rho=rho, dp_tr=dp_tr))
        model.add("lo", Tank())
        model.node(model.hi.port, model.orif.a)
        model.node(model.orif.b, model.lo.port)
        res = solve(model.compile(), 1e-3, rtol=1e-10, atol=1e-14)
        assert res.success, res.message
        Q = res["orif.a.f"][-1]
        turbulent = math.copysign(Cd * A * math.sqrt(2 * abs(dp) / rho), dp)
        if abs(dp) >= 1e4:  # > 5 dp_tr: within 1 % of the square-root law (documented)
            assert Q == pytest.approx(turbulent, rel=1e-2)
        else:  # laminar: linear with slope Cd A sqrt(2/rho) / sqrt(dp_tr)
            assert Q == pytest.approx(Cd * A * math.sqrt(2 / rho) * dp / math.sqrt(dp_tr), rel=1e-4)
        assert Q == pytest.approx(float(orifice_flow(Cd, A, rho, dp, dp_tr)), rel=1e-12)


def test_pump_delivers_D_w_and_needs_torque_D_dp():
    D, w, dp, G = 1e-6 / (2 * math.pi) * 10, 150.0, 8e6, 2e-12
    for effects, leak in (((), 0.0), (("leakage",), G * dp)):
        model = Model("pump")
        model.add("motor", ConstantSpeed(w=w))
        model.add("pump", Pump(D="10 cm**3/revolution", effects=list(effects), **({"G_leak": G} if effects else {})))
        model.add("tank", Tank())
        model.add("load", PressureSource(p=dp))
        model.node(model.motor.flange, model.pump.shaft)
        model.node(model.tank.port, model.pump.a)
        model.node(model.pump.b, model.load.port)
        res = solve(model.compile(), 0.1, rtol=1e-10, atol=1e-14)
        assert res.success, res.message
        assert -res["pump.b.f"][-1] == pytest.approx(D * w - leak, rel=1e-9)
        # the motor holds the pump's torque: shaft torque D dp on the pump
        assert res["pump.shaft.e"][-1] == pytest.approx(D * dp, rel=1e-9)
        assert res["tank.V"][-1] == pytest.approx(-(D * w - leak) * 0.1, rel=1e-8)


def test_directional_valve_drives_a_cylinder_both_ways_and_holds_it_centred():
    # supply 100 bar, P->A opens at u = +1: the load moves at the orifice-limited speed
    ps, A_a, A_b, Am = 1e7, 1e-3, 5e-4, 1e-5
    results = {}
    for u in (1.0, 0.0, -1.0):
        model = Model("drive")
        model.add("supply", PressureSource(p=ps))
        model.add("tank", Tank())
        model.add("valve", DirectionalValve43(A_max=Am))
        model.add("cmd", Constant(k=u))
        model.add("cyl", DoubleActingCylinder(A_a=A_a, A_b=A_b))
        model.add("load", Mass(m=1.0))
        model.connect(model.cmd.y, model.valve.u)
        model.node(model.supply.port, model.valve.P)
        model.node(model.tank.port, model.valve.T)
        model.node(model.valve.A, model.cyl.a)
        model.node(model.valve.B, model.cyl.b)
        model.node(model.cyl.rod, model.load.flange)
        res = solve(model.compile(), 0.2, rtol=1e-8, atol=1e-10)
        assert res.success, res.message
        results[u] = res["load.v"][-1]
    # steady extension: Q_PA = A_a v through (ps - pa), Q_BT = A_b v through pb, force balance
    # A_a pa = A_b pb with no load; turbulent law Q = k sqrt(dp): solve for v
    k = 0.61 * Am * math.sqrt(2 / 850.0)
    # pa = ps - (A_a v / k)^2, pb = (A_b v / k)^2; A_a pa = A_b pb -> v^2 = A_a ps k^2 / (A_a^3 + A_b^3)
    v_ext = math.sqrt(A_a * ps * k ** 2 / (A_a ** 3 + A_b ** 3))
    v_ret = -math.sqrt(A_b * ps * k ** 2 / (A_a ** 3 + A_b ** 3))
    assert results[1.0] == pytest.approx(v_ext, rel=2e-3)  # laminar blend: < 0.2 % at these drops
    assert results[-1.0] == pytest.approx(v_ret, rel=2e-3)
    # centred: only the leakage paths (1e-9 m**2 against 1e-5) move it
    assert abs(results[0.0]) < 1e-3 * v_ext


def test_pipe_inertia_and_compliance_oscillate_at_the_lumped_frequency():
    # a pipe with inertia I = rho L / A and compliance C = A L / beta, closed at b: w = 1/sqrt(I C)
    L, d = 5.0, 0.02
    area = math.pi * d ** 2 / 4
    model = Model("line")
    model.add("supply", PressureSource(p=1e6))
    model.add("pipe", Pipe(L=L, d=d, effects=["inertia", "compliance"]))
    model.add("plug", FlowSource(Q=0.0))
    model.node(model.supply.port, model.pipe.a)
    model.node(model.pipe.b, model.plug.port)
    res = solve(model.compile(), 0.05, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    inertance = 850.0 * L / area
    compliance = area * L / BETA
    w = 1 / math.sqrt(inertance * compliance)
    t = res.t
    p_exact = 1e6 * (1 - np.cos(w * t))
    assert np.max(np.abs(res["pipe.b.e"] - p_exact)) < 1e-6 * 1e6
    # friction alone: Hagen-Poiseuille drop
    model = Model("laminar")
    model.add("supply", FlowSource(Q=1e-5))
    model.add("pipe", Pipe(L=L, d=d, mu=0.04))
    model.add("tank", Tank())
    model.node(model.supply.port, model.pipe.a)
    model.node(model.pipe.b, model.tank.port)
    res = solve(model.compile(), 0.01, rtol=1e-10, atol=1e-14)
    assert res["pipe.a.e"][-1] == pytest.approx(128 * 0.04 * L / (math.pi * d ** 4) * 1e-5, rel=1e-9)


def test_accumulator_discharges_along_the_polytrope():
    # a charged accumulator empties through an orifice: p V_g^n stays p0 V0^n along the way
    p0, V0, n = 5e6, 1e-3, 1.4
    p_start = 1.5e7
    Vf0 = V0 * (1 - (p0 / p_start) ** (1 / n))
    model = Model("acc")
    model.add("acc", Accumulator(p0=p0, V0=V0, n=n, Vf=Vf0))
    model.add("orif", Orifice(A=1e-6))
    model.add("tank", Tank())
    model.node(model.acc.port, model.orif.a)
    model.node(model.orif.b, model.tank.port)
    res = solve(model.compile(), 0.5, rtol=1e-9, atol=1e-14)
    assert res.success, res.message
    assert res["acc.port.e"][0] == pytest.approx(p_start, rel=1e-9)
    Vg = V0 - res["acc.Vf"]
    assert np.allclose(res["acc.port.e"] * Vg ** n, p0 * V0 ** n, rtol=1e-9)
    # mass balance: what left the accumulator arrived in the tank
    assert res["tank.V"][-1] == pytest.approx(Vf0 - res["acc.Vf"][-1], rel=1e-8)
