"""Stick-slip friction over many cycles, and hard stops that chatter (bondflow-mechanical)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve

from .checks import assert_steps_sound
from .plugin_paths import plugin

mech = plugin("mechanical")
G = 9.80665  # the plugin's standard gravity


def belt(m=1.0, k=100.0, Fc=1.0, Fs=2.0, vb=0.1) -> Model:
    """A block on a belt moving at vb, tied to a wall by a spring: a stick-slip limit cycle."""
    model = Model("belt")
    model.add("block", mech.Mass(m=m, v=vb))
    model.add("spring", mech.Spring(k=k))
    model.add("fric", mech.Friction(Fc=Fc, Fs=Fs))
    model.add("wall", mech.Fixed())
    model.add("belt", mech.ConstantVelocity(v=vb))
    model.node(model.wall.flange, model.spring.a)
    model.node(model.belt.flange, model.fric.a)
    model.node(model.block.flange, model.spring.b, model.fric.b)
    return model


@pytest.mark.parametrize("t_end", [8.0, pytest.param(100.0, marks=pytest.mark.slow)])
def test_stick_slip_limit_cycle_stays_periodic_over_many_cycles(t_end):
    """Slip: a harmonic arc about x = Fc/k from y0 = (Fs - Fc)/k at belt speed to -y0
    (duration (pi + 2 atan(vb / (w y0))) / w); stick: carried at belt speed from
    (2 Fc - Fs)/k to Fs/k (duration 2 (Fs - Fc)/(k vb)). Over every cycle of a long
    run the durations stay at these values (no drift, no chattering), the block
    never passes the top of the slip arc, Fc/k + sqrt(y0^2 + (vb/w)^2), and the
    steps between events do not collapse."""
    m, k, Fc, Fs, vb = 1.0, 100.0, 1.0, 2.0, 0.1
    rtol = 1e-7
    res = solve(belt(m, k, Fc, Fs, vb).compile(), t_end, rtol=rtol, atol=1e-10)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    w = math.sqrt(k / m)
    y0 = (Fs - Fc) / k
    t_slip = (math.pi + 2 * math.atan2(vb / w, y0)) / w
    t_stick = 2 * (Fs - Fc) / (k * vb)
    slip = np.array([e.t for e in res.events if e.which == [1]])
    stick = np.array([e.t for e in res.events if e.which == [0]])
    first = Fs / (k * vb)
    n_cycles = int((t_end - first) // (t_slip + t_stick))
    assert len(slip) >= n_cycles and len(slip) <= n_cycles + 1, (len(slip), n_cycles)
    assert len(res.events) <= 2 * n_cycles + 3  # exactly the physical events: no chatter
    assert np.allclose(stick - slip[: len(stick)], t_slip, rtol=0, atol=1e-6)
    assert np.allclose(slip[1:] - stick[: len(slip) - 1], t_stick, rtol=0, atol=1e-6)
    x = res["block.x"]
    assert x.max() <= (Fc / k + math.hypot(y0, vb / w)) * (1 + 1e-6)
    assert_steps_sound(res, floor=1e-9)


def bouncing_ball(h=1.0, e=0.8, v_rest=1e-4, m=0.5) -> Model:
    model = Model("ball")
    model.add("ball", mech.Mass(m=m, x=h, effects=["gravity"]))
    model.add("floor", mech.Fixed())
    model.add("stop", mech.HardStop(effects=["impact"], e=e, v_rest=v_rest, s=h))
    model.node(model.floor.flange, model.stop.a)
    model.node(model.ball.flange, model.stop.b)
    return model


def test_bouncing_ball_chatters_to_rest_with_falling_energy():
    """e = 0.8: impacts accumulate (the flight times form a geometric series that
    sums to t* = t1 (1 + e)/(1 - e) = 4.06 s, a Zeno point). The v_rest rule ends
    the series after the k-th rebound with e^k v0 < v_rest; the run must then rest
    on the floor, with the energy m g x + m v^2/2 never rising, and not crawl."""
    h, e, v_rest, m = 1.0, 0.8, 1e-3, 0.5
    res = solve(bouncing_ball(h, e, v_rest, m).compile(), 6.0, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    v0 = math.sqrt(2 * G * h)
    n_bounces = sum(1 for j in range(1, 200) if e ** j * v0 >= v_rest)
    impacts = [ev.t for ev in res.events if ev.which == [0]]
    assert len(impacts) == n_bounces + 1
    t1 = math.sqrt(2 * h / G)
    t_star = t1 * (1 + e) / (1 - e)
    assert impacts[-1] == pytest.approx(t_star, abs=1e-3)
    x, v = res["ball.x"], res["ball.v"]
    energy = m * G * x + 0.5 * m * v ** 2
    assert np.all(np.diff(energy) <= 1e-6 * energy[0]), np.diff(energy).max()
    assert x.min() > -1e-8  # never through the floor (beyond the root tolerance)
    late = res.t > t_star + 0.1
    assert np.abs(x[late]).max() < 1e-7 and np.abs(v[late]).max() < 1e-8
    assert res.stats["steps"] < 20_000, res.stats


@pytest.mark.slow
def test_bouncing_ball_without_a_rest_rule_stops_with_a_clear_error_or_rests():
    """v_rest = 0: the Zeno series never ends on its own. The solver must not
    crawl through ever shorter flights or return NaN: it either rests (finite
    precision) or fails at the Zeno point with a message that says why."""
    h, e = 1.0, 0.8
    res = solve(bouncing_ball(h, e, 0.0).compile(), 6.0, rtol=1e-8, atol=1e-10, max_steps=50_000)
    assert np.all(np.isfinite(res.y))
    t_star = math.sqrt(2 * h / G) * (1 + e) / (1 - e)
    if res.status == "success":
        assert np.abs(res["ball.x"][res.t > t_star + 0.1]).max() < 1e-6
    else:
        assert res.status == "failed"
        assert res.t[-1] == pytest.approx(t_star, abs=1e-2), res.message
        assert any(w in res.message.lower() for w in ("chatter", "event")), res.message
    assert res.stats["steps"] < 50_000


def test_mass_dropped_on_a_stiff_stop_settles_at_mg_over_k():
    """Penalty contact, k = 1e7 N/m, d = 2000 N s/m, a 1 kg mass from 0.1 m: the
    contact closes and opens on every rebound (chattering contact mode) and
    the contact law is stiff (period 2 ms against a 1 s run). Energy m g x +
    m v^2 / 2 + k pen^2 / 2 never rises; the mass settles at x = -m g / k."""
    m, k, d, h = 1.0, 1e7, 2000.0, 0.1
    model = Model("drop")
    model.add("mass", mech.Mass(m=m, x=h, effects=["gravity"]))
    model.add("floor", mech.Fixed())
    model.add("stop", mech.HardStop(k=k, d=d, s=h))
    model.node(model.floor.flange, model.stop.a)
    model.node(model.mass.flange, model.stop.b)
    res = solve(model.compile(), 1.5, rtol=1e-7, atol=1e-10)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    x, v = res["mass.x"], res["mass.v"]
    pen = np.maximum(-x, 0.0)
    energy = m * G * x + 0.5 * m * v ** 2 + 0.5 * k * pen ** 2
    assert np.all(np.diff(energy) <= 1e-5 * m * G * h), np.diff(energy).max()
    assert x[-1] == pytest.approx(-m * G / k, rel=1e-3)
    assert abs(v[-1]) < 1e-6
    assert res.stats["steps"] < 50_000, res.stats
    assert_steps_sound(res, floor=1e-10)
