"""The elementary components: linear, nonlinear and modulated laws against closed forms."""

import numpy as np
import pytest

from bondflow import Model, ModelError, One, Zero
from bondflow.elements import GY, MGY, MR, MSE, MSF, MTF, NonlinearC, NonlinearI, NonlinearR, R, SE, TF
from bondflow.signals import Constant, EffortSensor, Expression, FlowSensor, Sine
from bondflow.solver import solve


def test_nonlinear_capacitor_discharges_along_its_law():
    """C with e = q^3 / k3 discharged through R: dq/dt = -q^3 / (k3 R), so q = q0 / sqrt(1 + 2 q0^2 t / (k3 R))."""
    m = Model("nl")
    m.add("c", NonlinearC(law="q**3 / k3", k3=2.0, q=1.5, domain="electrical"))
    m.add("r", R(R=0.5))
    m.connect(m.c.port, m.r.port)
    res = solve(m.compile(), 2.0, rtol=1e-9, atol=1e-12)
    assert res.status == "success", res.message
    q = 1.5 / np.sqrt(1 + 2 * 1.5**2 * res.t / (2.0 * 0.5))
    assert np.abs(res["c.q"] - q).max() < 1e-7


def test_nonlinear_resistor_and_inertance():
    """I with f = p/L drained by R with e = a f |f|: p' = -a (p/L)^2 for p > 0, p = p0 / (1 + a p0 t / L^2)."""
    m = Model("nl")
    m.add("l", NonlinearI(law="p / L", L=2.0, p=3.0, domain="translational"))
    m.add("r", NonlinearR(law="a * f * Abs(f)", a=0.7))
    m.connect(m.l.port, m.r.port)
    res = solve(m.compile(), 4.0, rtol=1e-9, atol=1e-12)
    p = 3.0 / (1 + 0.7 * 3.0 * res.t / 4.0)
    assert np.abs(res["l.p"] - p).max() < 1e-7


def test_law_errors_name_the_stray_symbol():
    with pytest.raises(ModelError, match=r"uses \['b'\]"):
        NonlinearC(law="q / b", a=1.0)


def test_modulated_transformer_follows_its_signal():
    """SE -> MTF(m(t)) -> R: e2 = e1 / m, so the load current is E / (m R)."""
    m = Model("mtf")
    m.add("src", SE(E=3.0, domain="electrical"))
    m.add("tf", MTF())
    m.add("load", R(R=2.0, domain="electrical"))
    m.add("mod", Expression(expr="2 + sin(t)"))
    m.connect(m.src.port, m.tf.p1)
    m.connect(m.tf.p2, m.load.port)
    m.connect(m.mod.y, m.tf.m)
    res = solve(m.compile(), 3.0, rtol=1e-9, atol=1e-12)
    assert np.allclose(res["load.port.f"], 3.0 / ((2 + np.sin(res.t)) * 2.0), rtol=1e-8)


def test_modulated_gyrator_resistor_and_sources():
    """MSF(u) into MR(u2) gives e = u2 u; MGY turns a current into a torque on a damper."""
    m = Model("mod")
    z = m.add("z", Zero(domain="electrical"))
    m.add("i", MSF())
    m.add("r", MR())
    m.add("u", Constant(k=2.0))
    m.add("u2", Constant(k=5.0))
    m.add("gy", MGY())
    m.add("k", Constant(k=0.1))
    m.add("b", R(R=0.01, domain="rotational"))
    m.connect(m.i.port, z)
    m.connect(z, m.r.port)
    m.connect(z, m.gy.p1)
    m.connect(m.gy.p2, m.b.port)
    m.connect(m.u.y, m.i.u)
    m.connect(m.u2.y, m.r.u)
    m.connect(m.k.y, m.gy.r)
    res = solve(m.compile(), 1.0, rtol=1e-10, atol=1e-12)
    # node: 2 A split between r (5 ohm) and the gyrator load (seen from the electrical side R_eq = r^2 / b = 1 ohm)
    v = 2.0 / (1 / 5.0 + 1 / 1.0)
    assert res["r.port.e"][-1] == pytest.approx(v, rel=1e-9)
    assert res["b.port.f"][-1] == pytest.approx(0.1 * (v / 1.0) / 0.01, rel=1e-9)


def test_sensors_read_effort_and_flow_without_loading():
    m = Model("s")
    j = m.add("j", One(domain="electrical"))
    n = m.add("n", Zero())
    m.add("src", MSE())
    m.add("sine", Sine(amplitude=2.0, frequency=0.5))
    m.add("r", R(R=4.0))
    m.add("v", EffortSensor())
    m.add("i", FlowSensor())
    m.connect(m.sine.y, m.src.u)
    m.connect(m.src.port, n)
    m.connect(n, m.v.port)
    m.connect(n, j)
    m.connect(j, m.i.port)
    m.connect(j, m.r.port)
    res = solve(m.compile(), 2.0, rtol=1e-10, atol=1e-12)
    src = 2.0 * np.sin(2 * np.pi * 0.5 * res.t)
    assert np.allclose(res["v.y"], src, atol=1e-9)
    assert np.allclose(res["i.y"], src / 4.0, atol=1e-9)


def test_transformer_and_gyrator_conserve_power():
    for two_port in (TF(m=0.3), GY(r=1.7)):
        m = Model("tp")
        m.add("src", SE(E=2.0, domain="electrical"))
        m.add("x", two_port)
        m.add("load", R(R=3.0, domain="rotational" if isinstance(two_port, GY) else "electrical"))
        m.connect(m.src.port, m.x.p1)
        m.connect(m.x.p2, m.load.port)
        res = solve(m.compile(), 0.1)
        p_in = res["x.p1.e"] * res["x.p1.f"] + res["x.p2.e"] * res["x.p2.f"]
        assert np.abs(p_in).max() < 1e-12
        assert res["load.port.e"][-1] * res["load.port.f"][-1] == pytest.approx(
            -res["src.port.e"][-1] * res["src.port.f"][-1], rel=1e-10)
