"""The elementary components: linear, nonlinear and modulated laws against closed forms."""

import numpy as np
import pytest

from bondflow import Model, ModelError, One, Zero
from bondflow.elements import GY, MGY, MR, MSE, MSF, MTF, NonlinearC, NonlinearI, NonlinearR, R, SE, SF, TF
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


# ----- sources on a vector domain: component-wise -----------------------------------------------------
def test_planar_flow_source_into_planar_effort_source_is_component_wise():
    """SF(planar) bonded to SE(planar): each pair carries its own flow and effort, in its own unit."""
    m = Model("planar")
    m.add("sf", SF(domain="planar", F_vx="2 m/s", F_vy=-1.0, F_w="3 rad/s"))
    m.add("se", SE(domain="planar", E_Fx="5 N", E_Fy=0.5, E_M="2 N*m"))
    m.connect(m.sf.port, m.se.port)
    dae = m.compile()
    res = solve(dae, 1.0, rtol=1e-9, atol=1e-12)
    assert res.status == "success", res.message
    for name, want in (("se.port.vx", 2.0), ("se.port.vy", -1.0), ("se.port.w", 3.0), ("se.port.Fx", 5.0),
                       ("se.port.Fy", 0.5), ("se.port.M", 2.0)):
        assert np.allclose(res[name], want, rtol=0, atol=1e-12), name
    units = dict(zip(dae.names, dae.units))
    assert units["se.port.vx"] == "m/s" and units["se.port.w"] == "rad/s" and units["se.port.M"] == "N*m"
    assert dae.param("sf.F_w") == 3.0 and dae.param("se.E_Fx") == 5.0


def test_planar_modulated_flow_source_follows_its_three_signals():
    """MSF(planar) with signal inputs u_vx, u_vy, u_w: the flows are the signals (a sine each; 1e-8 at
    output times between steps, read from the interpolant, at rtol 1e-9)."""
    m = Model("msf")
    m.add("src", MSF(domain="planar"))
    m.add("load", SE(domain="planar"))
    for k, (amp, f) in {"vx": (1.0, 0.5), "vy": (2.0, 1.0), "w": (3.0, 0.25)}.items():
        m.add(f"s_{k}", Sine(amplitude=amp, frequency=f))
        m.connect(m[f"s_{k}"].y, getattr(m.src, f"u_{k}"))
    m.connect(m.src.port, m.load.port)
    res = solve(m.compile(), 2.0, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, 2, 41))
    assert res.status == "success", res.message
    t = res.t
    assert np.abs(res["load.port.vx"] - np.sin(np.pi * t)).max() < 1e-8
    assert np.abs(res["load.port.vy"] - 2 * np.sin(2 * np.pi * t)).max() < 1e-8
    assert np.abs(res["load.port.w"] - 3 * np.sin(0.5 * np.pi * t)).max() < 1e-8


def test_sources_on_a_vector_port_without_a_domain_say_what_to_give():
    m = Model("bad")
    m.add("sf", SF())
    m.add("se", SE(domain="planar"))
    m.connect(m.sf.port, m.se.port)
    with pytest.raises(ModelError, match=r"sf: its port is bonded to a vector port of 3 pairs.*domain=\"planar\""
                                         r".*F_vx, F_vy, F_w"):
        m.compile()
    with pytest.raises(ModelError, match=r"SF: unknown parameter 'F'.*F_vx"):
        SF(domain="planar", F="1 m/s")
    with pytest.raises(Exception, match=r"expected units of m/s"):
        bad = Model("units")
        bad.add("sf", SF(domain="planar", F_vx="1 N"))
        bad.add("se", SE(domain="planar"))
        bad.connect(bad.sf.port, bad.se.port)
        bad.compile()
