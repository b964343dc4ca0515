"""Stick-slip friction against analytic results: the Coulomb-damped oscillator, a block on a
moving belt, a brake stopping a rotor."""

import math

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_mechanical import (ConstantVelocity, Fixed, Friction, Inertia, Mass, RotationalFixed,
                                 RotationalFriction, Spring)

RTOL, ATOL = 1e-8, 1e-10


def coulomb_oscillator(x0, m=1.0, k=100.0, Fc=1.0, Fs=1.0):
    model = Model("coulomb")
    model.add("mass", Mass(m=m, x=x0))
    model.add("spring", Spring(k=k, x=x0))
    model.add("fric", Friction(Fc=Fc, Fs=Fs))
    model.add("ground", Fixed())
    model.node(model.ground.flange, model.spring.a, model.fric.a)
    model.node(model.mass.flange, model.spring.b, model.fric.b)
    return model


def turning_points(res):
    """(times, positions) of the stick events (the relative velocity reached zero)."""
    ts = [e.t for e in res.events if e.which == [0]]
    xs = [float(res.sol(t)[res.index("mass.x")]) for t in ts]
    return np.array(ts), np.array(xs)


@pytest.mark.parametrize("Fs, x_rest", [(1.0, -0.005), (2.5, 0.02)])
def test_coulomb_damped_oscillator_loses_4F_over_k_per_cycle_and_stops_in_the_band(Fs, x_rest):
    m, k, Fc, x0 = 1.0, 100.0, 1.0, 0.105 if Fs == 1.0 else 0.1
    res = solve(coulomb_oscillator(x0, m, k, Fc, Fs).compile(), 3.0, rtol=RTOL, atol=ATOL, dense_output=True)
    assert res.success, res.message
    ts, xs = turning_points(res)
    w = math.sqrt(k / m)
    # each half cycle lasts pi / w and the amplitude falls by 2 Fc / k, so 4 Fc / k per cycle
    n = len(ts)
    assert np.allclose(ts, np.arange(1, n + 1) * math.pi / w, rtol=0, atol=1e-7)
    assert np.allclose(np.abs(xs[:-2]) - np.abs(xs[2:]), 4 * Fc / k, rtol=0, atol=1e-7)
    expected = [x0 * (-1) ** j - (-1) ** j * 2 * Fc / k * j for j in range(1, n + 1)]
    assert np.allclose(xs, expected, rtol=0, atol=1e-7)
    # it comes to rest at the first turning point inside the band |x| <= Fs / k, and stays there
    assert abs(xs[-1]) <= Fs / k
    assert all(abs(x) > Fs / k for x in xs[:-1])
    assert res["mass.x"][-1] == pytest.approx(x_rest, abs=1e-7)
    assert abs(res["mass.v"][-1]) < 1e-9
    assert res["fric.lam"][-1] == pytest.approx(-k * x_rest, abs=1e-5)


def belt_model(m=1.0, k=100.0, Fc=1.0, Fs=2.0, vb=0.1):
    model = Model("belt")
    model.add("block", Mass(m=m, v=vb))
    model.add("spring", Spring(k=k))
    model.add("fric", Friction(Fc=Fc, Fs=Fs))
    model.add("wall", Fixed())
    model.add("belt", ConstantVelocity(v=vb))
    model.node(model.wall.flange, model.spring.a)
    model.node(model.belt.flange, model.fric.a)
    model.node(model.block.flange, model.spring.b, model.fric.b)
    return model


def test_block_on_moving_belt_stick_slip_cycle():
    m, k, Fc, Fs, vb = 1.0, 100.0, 1.0, 2.0, 0.1
    res = solve(belt_model(m, k, Fc, Fs, vb).compile(), 3.0, rtol=RTOL, atol=ATOL, dense_output=True)
    assert res.success, res.message
    slip = np.array([e.t for e in res.events if e.which == [1]])  # breakaways
    stick = np.array([e.t for e in res.events if e.which == [0]])
    assert len(slip) >= 4 and len(stick) >= 4
    # semi-analytic cycle: slip is a harmonic arc around x = Fc/k from y0 = (Fs - Fc)/k at belt speed
    # back to -y0 at belt speed (angle pi + 2 beta, tan beta = vb / (w y0)); stick carries the block
    # at belt speed from (2 Fc - Fs)/k back to Fs/k
    w = math.sqrt(k / m)
    y0 = (Fs - Fc) / k
    t_slip = (math.pi + 2 * math.atan2(vb / w, y0)) / w
    t_stick = 2 * (Fs - Fc) / (k * vb)
    assert slip[0] == pytest.approx(Fs / (k * vb), abs=1e-7)  # first stick from x = 0
    assert np.allclose(stick - slip[: len(stick)], t_slip, rtol=0, atol=1e-7)
    assert np.allclose(slip[1:] - stick[: len(slip) - 1], t_stick, rtol=0, atol=1e-7)
    assert np.allclose(np.diff(slip), t_slip + t_stick, rtol=0, atol=1e-7)
    # slip starts when the spring force reaches the static limit
    x_at_slip = res.sol(slip)[:, res.index("block.x")]
    assert np.allclose(k * x_at_slip, Fs, rtol=1e-6)
    # while stuck the block moves with the belt
    v = res["block.v"]
    for a, b in zip(stick, slip[1:]):
        inside = (res.t > a + 1e-6) & (res.t < b - 1e-6)
        assert inside.sum() > 3
        assert np.max(np.abs(v[inside] - vb)) < 1e-8
    # while slipping it is slower than the belt and the friction force is Fc, dragging it along
    for a, b in zip(slip, stick):
        inside = (res.t > a + 1e-6) & (res.t < b - 1e-6)
        assert np.all(v[inside] < vb)
        assert np.allclose(res["fric.b.e"][inside], -Fc, rtol=1e-9)


def test_brake_stops_a_rotor_in_J_w0_over_Tc_and_holds_it():
    J, w0, Tc = 0.2, 30.0, 1.5
    model = Model("brake")
    model.add("rotor", Inertia(J=J, w=w0))
    model.add("brake", RotationalFriction(Fc=Tc, Fs=2.0, d=0.0, stuck=0.0, dir=1.0))
    model.add("housing", RotationalFixed())
    model.node(model.housing.flange, model.brake.a)
    model.node(model.rotor.flange, model.brake.b)
    t = np.linspace(0, 6, 61)
    res = solve(model.compile(), 6.0, t_eval=t, rtol=RTOL, atol=ATOL)
    assert res.success, res.message
    t_stop = J * w0 / Tc
    assert [e.which for e in res.events] == [[0]]
    assert res.events[0].t == pytest.approx(t_stop, abs=1e-7)
    w_exact = np.maximum(w0 - Tc / J * t, 0.0)
    assert np.max(np.abs(res["rotor.w"] - w_exact)) < 1e-6
    assert res["rotor.phi"][-1] == pytest.approx(w0 * t_stop / 2, rel=1e-7)
    assert abs(res["brake.lam"][-1]) < 1e-9  # held with no torque left to resist


def test_viscous_slip_with_starting_velocity():
    # stuck=0, dir=+1 from v0: m v' = -Fc - d v  ->  v = (v0 + Fc/d) e^{-d t/m} - Fc/d, until v = 0
    m, d, Fc, v0 = 2.0, 3.0, 1.0, 2.0
    model = Model("slide")
    model.add("puck", Mass(m=m, v=v0))
    model.add("fric", Friction(Fc=Fc, Fs=1.5, d=d, stuck=0.0, dir=1.0))
    model.add("ground", Fixed())
    model.node(model.ground.flange, model.fric.a)
    model.node(model.puck.flange, model.fric.b)
    res = solve(model.compile(), 3.0, rtol=RTOL, atol=ATOL)
    assert res.success, res.message
    t_stop = m / d * math.log((v0 + Fc / d) / (Fc / d))
    assert res.events[0].t == pytest.approx(t_stop, abs=1e-7)
    x_stop = (m / d) * (v0 + Fc / d) * (1 - math.exp(-d * t_stop / m)) - Fc / d * t_stop
    assert res["puck.x"][-1] == pytest.approx(x_stop, rel=1e-7)
