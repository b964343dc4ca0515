"""Bodies, joints and springs against analytic motions."""

import math

import pytest

from bondflow import Model, ModelError
from bondflow.solver import solve
from bondflow_joint import (Body, Ground, Prismatic, SpringDamper, Torque, energy_balance,
                            ground_pin, weld)


def test_bad_points_are_named():
    with pytest.raises(ModelError, match="point name 'x'"):
        Body(points={"x": (0, 0)})
    with pytest.raises(ModelError, match="pair"):
        Body(points={"a": 1.0})
    with pytest.raises(ModelError, match="unknown parameter"):
        Body(points={"a": (0, 0)}, mass=3)


def test_torque_law_unknown_symbol_is_named():
    with pytest.raises(ModelError, match="uses \\['T1'\\]"):
        Torque(expr="T1*t", T0=1.0)


def test_rotor_with_viscous_joint_friction_under_constant_torque():
    # from rest: J w' = T - c w  ->  w = (T/c) (1 - exp(-c t / J))
    m = Model("rotor")
    body = m.add("body", Body(points={"c": (0, 0)}, m=2.0, J=0.5))
    drive = m.add("drive", Torque(expr="T0", T0=0.8))
    ground_pin(m, body.c, (0, 0), "pivot", effects=["friction"], c=0.25, also=(drive.port,))
    dae = m.compile()
    res = solve(dae, 4.0, rtol=1e-8, atol=1e-10, t_eval=[0.0, 4.0])
    assert res["body.w"][-1] == pytest.approx(0.8 / 0.25 * (1 - math.exp(-0.25 * 4.0 / 0.5)), rel=1e-6)
    assert abs(energy_balance(dae, res)[-1]) < 1e-6  # work = kinetic + friction loss


def test_pendulum_with_gravity_small_amplitude_period():
    # released from rest at a small angle a; period 2 pi sqrt(L/g) (1 + a^2/16)
    L, a = 1.0, 0.02
    m = Model("pendulum")
    bob = m.add("bob", Body(points={"pivot": (0, L)}, m=1.0, J=1e-6, x=L * math.sin(a), y=-L * math.cos(a),
                            theta=a, effects=["gravity"]))
    ground_pin(m, bob.pivot, (0, 0), "o")
    dae = m.compile()
    period = 2 * math.pi * math.sqrt(L / 9.81) * (1 + a * a / 16)
    res = solve(dae, period, rtol=1e-9, atol=1e-11, t_eval=[period / 2, period])
    assert res["bob.theta"][0] == pytest.approx(-a, rel=1e-4)
    assert res["bob.theta"][1] == pytest.approx(a, rel=1e-4)
    assert abs(energy_balance(dae, res)).max() < 1e-9


def test_slider_on_inclined_prismatic_axis():
    m = Model("slide")
    g = m.add("g", Ground())
    block = m.add("block", Body(points={"p": (0, 0)}, m=3.0, J=0.1, effects=["gravity"]))
    joint = m.add("joint", Prismatic(phi=-math.pi / 6))
    m.node(g.port, joint.a)
    m.node(joint.b, block.p)
    dae = m.compile()
    res = solve(dae, 1.0, rtol=1e-9, atol=1e-11, t_eval=[1.0])
    s_ref = 0.5 * 9.81 * math.sin(math.pi / 6)
    assert res["joint.s"][-1] == pytest.approx(s_ref, rel=1e-7)
    assert res["block.y"][-1] == pytest.approx(-s_ref * 0.5, rel=1e-7)
    assert res["block.theta"][-1] == pytest.approx(0.0, abs=1e-12)


def test_spring_mass_frequency():
    k, mass = 40.0, 0.4
    m = Model("osc")
    g = m.add("g", Ground())
    spring = m.add("spring", SpringDamper(k=k, L0=1.0, dx=1.1, dy=0.0))
    bob = m.add("bob", Body(points={"p": (0, 0)}, m=mass, J=1.0, x=1.1))
    m.node(g.port, spring.a)
    m.node(spring.b, bob.p)
    dae = m.compile()
    period = 2 * math.pi * math.sqrt(mass / k)
    res = solve(dae, period, rtol=1e-9, atol=1e-11, t_eval=[period / 2, period])
    assert res["bob.x"][0] == pytest.approx(0.9, abs=1e-6)
    assert res["bob.x"][1] == pytest.approx(1.1, abs=1e-6)


def test_weld_makes_one_body():
    # two halves welded behave as one body under a torque about the pin
    m = Model("welded")
    a = m.add("a", Body(points={"o": (-0.5, 0), "e": (0.5, 0)}, m=1.0, J=1 / 12, x=0.5))
    b = m.add("b", Body(points={"s": (-0.5, 0)}, m=1.0, J=1 / 12, x=1.5))
    drive = m.add("drive", Torque(expr="T0", T0=2.0))
    ground_pin(m, a.o, (0, 0), "o", also=(drive.port,))
    weld(m, a.e, b.s)
    dae = m.compile()
    res = solve(dae, 1.0, rtol=1e-9, atol=1e-11, t_eval=[1.0])
    J0 = 1 / 12 + 0.25 + 1 / 12 + 1.5 ** 2  # about the pivot
    assert res["a.theta"][-1] == pytest.approx(0.5 * 2.0 / J0, rel=1e-7)
    assert res["b.theta"][-1] == pytest.approx(res["a.theta"][-1], rel=1e-9)
