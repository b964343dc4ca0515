"""Hard stops: a bouncing ball with restitution (impact effect) and a penalty contact (stiff effect)."""

import math

import numpy as np
import pytest

from bondflow import Model, ModelError
from bondflow.solver import solve
from bondflow_mechanical import ConstantVelocity, Fixed, HardStop, Mass

G = 9.80665


def ball_on_floor(h=1.0, e=0.8, v_rest=1e-4, m=0.5):
    model = Model("ball")
    model.add("ball", Mass(m=m, x=h, effects=["gravity"]))
    model.add("floor", Fixed())
    model.add("stop", HardStop(effects=["impact"], e=e, v_rest=v_rest, s=h))
    model.node(model.floor.flange, model.stop.a)
    model.node(model.ball.flange, model.stop.b)
    return model


def test_bouncing_ball_rebounds_at_e_to_the_k_v0_at_the_predicted_times():
    h, e = 1.0, 0.8
    res = solve(ball_on_floor(h, e).compile(), 3.0, rtol=1e-9, atol=1e-11, dense_output=True)
    assert res.success, res.message
    impacts = np.array([ev.t for ev in res.events if ev.which == [0]])
    v0 = math.sqrt(2 * G * h)
    t1 = math.sqrt(2 * h / G)
    # impact k+1 comes a flight of 2 e^k v0 / g after impact k (plus the t_arm = 1 ns hold each)
    k = np.arange(len(impacts))
    expected = t1 + np.concatenate([[0.0], np.cumsum(2 * e ** (k[1:]) * v0 / G)]) + 1e-9 * k
    assert len(impacts) >= 5
    assert np.allclose(impacts, expected, rtol=0, atol=1e-7)
    iv = res.index("ball.v")
    for j, t in enumerate(impacts):
        before = res.sol(t - 1e-6)[iv]
        after = res.sol(t + 2e-9 + 1e-6)[iv]
        assert before == pytest.approx(-e ** j * v0 + G * 1e-6, rel=1e-6)
        assert after == pytest.approx(e ** (j + 1) * v0 - G * 1e-6, rel=1e-6)
    # the ball never goes through the floor (beyond the root-finding tolerance)
    assert res["ball.x"].min() > -1e-9


def test_slow_rebounds_rest_on_the_stop_instead_of_chattering():
    # with v_rest = 1 m/s the third rebound (0.5^3 * 4.43 = 0.55 m/s) is too slow: the ball rests
    h, e = 1.0, 0.5
    res = solve(ball_on_floor(h, e, v_rest=1.0).compile(), 3.0, rtol=1e-9, atol=1e-11)
    assert res.success, res.message
    v0 = math.sqrt(2 * G * h)
    n_bounce = sum(1 for j in range(1, 20) if e ** j * v0 >= 1.0)
    impacts = [ev.t for ev in res.events if ev.which == [0]]
    assert len(impacts) == n_bounce + 1
    t_rest = math.sqrt(2 * h / G) + sum(2 * e ** j * v0 / G for j in range(1, n_bounce + 1))
    assert impacts[-1] == pytest.approx(t_rest, abs=1e-7)
    late = res.t > t_rest + 1e-3
    assert np.max(np.abs(res["ball.v"][late])) < 1e-9
    assert np.max(np.abs(res["ball.x"][late])) < 1e-7
    # the floor carries the weight: the force on the stop at the ball's side is -m g (pushing)
    assert np.allclose(res["stop.lam"][late], -0.5 * G, rtol=1e-7)


def test_stiff_contact_rebound_matches_the_kelvin_voigt_half_cycle():
    # a mass at v0 hits a spring-damper contact: contact lasts pi / wd, exit velocity e_eff v0
    # with e_eff = exp(-zeta wn pi / wd) (linear contact, separation where penetration returns to 0)
    m, k, d, v0, gap = 2.0, 2e5, 40.0, 1.5, 0.01
    model = Model("knock")
    model.add("slider", Mass(m=m, v=-v0, x=gap))
    model.add("wall", Fixed())
    model.add("stop", HardStop(k=k, d=d, s=gap))
    model.node(model.wall.flange, model.stop.a)
    model.node(model.slider.flange, model.stop.b)
    res = solve(model.compile(), 0.05, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    wn = math.sqrt(k / m)
    zeta = d / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    times = [ev.t for ev in res.events]
    assert [ev.which for ev in res.events] == [[0], [1]]
    assert times[0] == pytest.approx(gap / v0, abs=1e-9)
    assert times[1] - times[0] == pytest.approx(math.pi / wd, rel=1e-6)
    assert res["slider.v"][-1] == pytest.approx(v0 * math.exp(-zeta * wn * math.pi / wd), rel=1e-6)
    assert res["slider.x"].min() == pytest.approx(-v0 / wn * math.exp(-zeta * wn * math.atan2(wd, zeta * wn) / wd)
                                                  * math.sqrt(1 - zeta ** 2) / math.sqrt(1 - zeta ** 2), rel=2e-3)


def test_upper_stop_holds_a_pushed_slider():
    # a belt-driven point with an upper stop at 0.2 m: stiff contact settles at v = 0 ... the driven
    # point cannot stop, so the contact force grows as k (x - 0.2): F = k vb (t - t_contact)
    vb, k = 0.1, 1e4
    model = Model("push")
    model.add("drive", ConstantVelocity(v=vb))
    model.add("wall", Fixed())
    model.add("stop", HardStop(side="upper", s_limit=0.2, k=k, d=0.0))
    model.node(model.wall.flange, model.stop.a)
    model.node(model.drive.flange, model.stop.b)
    res = solve(model.compile(), 3.0, rtol=1e-9, atol=1e-12)
    assert res.success, res.message
    assert res.events[0].t == pytest.approx(2.0, abs=1e-8)
    assert res["stop.b.e"][-1] == pytest.approx(k * vb * 1.0, rel=1e-7)


def test_bad_side_is_named():
    with pytest.raises(ModelError, match="side must be 'lower' or 'upper', got 'left'"):
        HardStop(side="left")
