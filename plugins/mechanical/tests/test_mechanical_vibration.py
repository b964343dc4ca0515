"""Linear mechanics against closed forms: free vibration, rotational dynamics, gear, rack, lever."""

import math

import numpy as np
import pytest

from bondflow import Model
from bondflow.signals import Constant
from bondflow.solver import solve
from bondflow_mechanical import (AngleSensor, ConstantSpeed, ConstantTorque, CubicSpring, Damper, Fixed,
                                 ForceSensor, ForceSource, Gear, Inertia, Lever, Mass, PositionSensor,
                                 RackPinion, RotationalFixed, Spring, TorsionDamper, TorsionSpring,
                                 VelocitySensor)


def oscillator(m=2.0, k=200.0, d=4.0, x0=0.0, v0=1.0):
    model = Model("msd")
    model.add("mass", Mass(m=m, x=x0, v=v0))
    model.add("spring", Spring(k=f"{k} N/m", x=x0))
    model.add("damper", Damper(d=d))
    model.add("ground", Fixed())
    model.node(model.ground.flange, model.spring.a, model.damper.a)
    model.node(model.mass.flange, model.spring.b, model.damper.b)
    return model


def test_free_vibration_of_mass_spring_damper_matches_closed_form():
    m, k, d, x0, v0 = 2.0, 200.0, 4.0, 0.05, 1.0
    t = np.linspace(0.0, 3.0, 301)
    res = solve(oscillator(m, k, d, x0, v0).compile(), 3.0, t_eval=t, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    wn = math.sqrt(k / m)
    zeta = d / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    x = np.exp(-zeta * wn * t) * (x0 * np.cos(wd * t) + (v0 + zeta * wn * x0) / wd * np.sin(wd * t))
    amp = math.hypot(x0, v0 / wd)
    assert np.max(np.abs(res["mass.x"] - x)) < 1e-6 * amp
    # the spring's elongation is the same position, integrated separately
    assert np.max(np.abs(res["spring.x"] - x)) < 1e-6 * amp
    a, B = zeta * wn, (v0 + zeta * wn * x0) / wd
    v = np.exp(-a * t) * (v0 * np.cos(wd * t) - (a * B + x0 * wd) * np.sin(wd * t))
    assert np.max(np.abs(res["mass.v"] - v)) < 1e-6 * v0


def test_overdamped_return_and_sensors():
    # zeta = 2: x = A e^{s1 t} + B e^{s2 t}, from x0 at rest; sensors read position, velocity, force
    m, k, d, x0 = 1.0, 100.0, 40.0, 0.1
    model = Model("od")
    model.add("mass", Mass(m=m, x=x0))
    model.add("spring", Spring(k=k, x=x0))
    model.add("damper", Damper(d=d))
    model.add("ground", Fixed())
    model.add("pos", PositionSensor(x=x0))
    model.add("vel", VelocitySensor())
    model.add("fs", ForceSensor())
    model.node(model.ground.flange, model.fs.a, model.damper.a)
    model.node(model.fs.b, model.spring.a)
    model.node(model.mass.flange, model.spring.b, model.damper.b, model.pos.flange, model.vel.flange)
    t = np.linspace(0, 1, 101)
    res = solve(model.compile(), 1.0, t_eval=t, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    s1, s2 = np.roots([m, d, k])
    A = x0 * s2 / (s2 - s1)
    B = x0 - A
    x = A * np.exp(s1 * t) + B * np.exp(s2 * t)
    v = A * s1 * np.exp(s1 * t) + B * s2 * np.exp(s2 * t)
    assert np.max(np.abs(res["pos.y"] - x)) < 1e-7
    assert np.max(np.abs(res["vel.y"] - v)) < 1e-6
    # the link from the wall to the stretched spring carries its tension k x
    assert np.max(np.abs(res["fs.y"] - k * x)) < 1e-5


def test_torsional_oscillator_and_static_twist_under_torque():
    # J phi'' + d phi' + k phi = T: settles at T/k; damped frequency from the closed form
    J, k, d, T = 0.5, 50.0, 0.2, 2.0
    model = Model("rot")
    model.add("rotor", Inertia(J=J))
    model.add("shaft", TorsionSpring(k=k))
    model.add("brake", TorsionDamper(d=d))
    model.add("housing", RotationalFixed())
    model.add("motor", ConstantTorque(tau=T))
    model.add("angle", AngleSensor())
    model.node(model.housing.flange, model.shaft.a, model.brake.a)
    model.node(model.rotor.flange, model.shaft.b, model.brake.b, model.motor.flange, model.angle.flange)
    t = np.linspace(0, 4, 401)
    res = solve(model.compile(), 4.0, t_eval=t, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    wn = math.sqrt(k / J)
    zeta = d / (2 * math.sqrt(k * J))
    wd = wn * math.sqrt(1 - zeta ** 2)
    phi = T / k * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))
    assert np.max(np.abs(res["rotor.phi"] - phi)) < 1e-7
    assert np.max(np.abs(res["angle.y"] - phi)) < 1e-7


def test_gear_reflects_inertia_by_ratio_squared():
    # motor side J1, load J2 behind a reduction n = w1/w2: w1' = T / (J1 + J2 / n^2)
    J1, J2, n, T = 0.01, 0.5, 10.0, 0.3
    model = Model("drive")
    model.add("motor", Inertia(J=J1))
    model.add("load", Inertia(J=J2))
    model.add("gear", Gear(ratio=n))
    model.add("torque", ConstantTorque(tau=T))
    model.node(model.torque.flange, model.motor.flange, model.gear.a)
    model.node(model.gear.b, model.load.flange)
    res = solve(model.compile(), 1.0, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    a1 = T / (J1 + J2 / n ** 2)
    assert res["motor.w"][-1] == pytest.approx(a1 * 1.0, rel=1e-7)
    assert res["load.w"][-1] == pytest.approx(a1 / n, rel=1e-7)


def test_rack_and_pinion_drives_a_mass():
    # T on a pinion of radius r and inertia J pushing a rack of mass m: x'' = T r / (J + m r^2)
    J, r, m, T = 2e-3, 0.02, 3.0, 0.5
    model = Model("rack")
    model.add("pinion", Inertia(J=J))
    model.add("rp", RackPinion(r=f"{r * 1000} mm"))
    model.add("rack", Mass(m=m))
    model.add("torque", ConstantTorque(tau=T))
    model.node(model.torque.flange, model.pinion.flange, model.rp.a)
    model.node(model.rp.b, model.rack.flange)
    res = solve(model.compile(), 0.5, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    a = T * r / (J + m * r ** 2)
    assert res["rack.x"][-1] == pytest.approx(a * 0.5 ** 2 / 2, rel=1e-7)
    assert res["pinion.phi"][-1] * r == pytest.approx(res["rack.x"][-1], rel=1e-7)


def test_lever_tip_follows_L_sin_phi():
    L, w = 0.3, 2.0
    model = Model("lever")
    model.add("drive", ConstantSpeed(w=w))
    model.add("lever", Lever(L=L))
    model.add("slider", PositionSensor())
    model.add("f", ForceSource())
    model.add("zero", Constant(k=0.0))
    model.node(model.drive.flange, model.lever.a)
    model.node(model.lever.b, model.slider.flange, model.f.flange)
    model.connect(model.zero.y, model.f.u)
    t = np.linspace(0, 2, 51)
    res = solve(model.compile(), 2.0, t_eval=t, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    assert np.max(np.abs(res["slider.y"] - L * np.sin(w * t))) < 1e-7


def test_duffing_spring_period_shift_matches_lindstedt():
    # x'' + w0^2 x + eps x^3 = 0, small amplitude A: w = w0 + 3 eps A^2 / (8 w0) + O(eps^2)
    m, k, k3, A = 1.0, 100.0, 2000.0, 0.05
    model = Model("duffing")
    model.add("mass", Mass(m=m, x=A))
    model.add("spring", CubicSpring(k=k, k3=k3, x=A))
    model.add("ground", Fixed())
    model.node(model.ground.flange, model.spring.a)
    model.node(model.mass.flange, model.spring.b)
    res = solve(model.compile(), 3.0, rtol=1e-10, atol=1e-12)
    assert res.success, res.message
    v = res["mass.v"]
    t = res.t
    # downward zero crossings of x' = turning points at x = +A; period from first to last one found
    up = np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0))
    tc = t[up] - v[up] * (t[up + 1] - t[up]) / (v[up + 1] - v[up])
    period = (tc[-1] - tc[0]) / (len(tc) - 1)
    w0 = math.sqrt(k / m)
    eps = k3 / m
    w = w0 + 3 * eps * A ** 2 / (8 * w0)
    # second-order term ~ (eps A^2 / w0^2)^2 w0 = 2.5e-3 * w0: tolerance 1e-3 relative
    assert period == pytest.approx(2 * math.pi / w, rel=1e-3)
    assert not period == pytest.approx(2 * math.pi / w0, rel=1e-3)
