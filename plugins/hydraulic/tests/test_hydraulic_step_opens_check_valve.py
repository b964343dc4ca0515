"""A supply pressure that jumps past a check valve's cracking pressure opens it at that instant."""

from bondflow import Model
from bondflow.signals import Step
from bondflow.solver import solve
from bondflow_hydraulic import CheckValve, SignalPressureSource, Tank


def test_pressure_step_opens_the_check_valve_at_once():
    G, p_crack, p_step = 1e-9, 1e4, 5e4
    m = Model("cv")
    m.add("supply", SignalPressureSource())
    m.add("step", Step(height=p_step, t0=0.2))
    m.add("valve", CheckValve(p_crack=p_crack, G=G))
    m.add("tank", Tank())
    m.connect(m.step.y, m.supply.u)
    m.connect(m.supply.port, m.valve.a)
    m.connect(m.valve.b, m.tank.port)
    res = solve(m.compile(), 1.0, rtol=1e-9, atol=1e-14)
    assert res.status == "success", res.message
    assert [round(e.t, 9) for e in res.events][:2] == [0.2, 0.2]  # the step, then the valve opening
    # open from 0.2 s on: the tank receives G (p_step - p_crack) per second
    assert abs(res["tank.V"][-1] - G * (p_step - p_crack) * 0.8) < 1e-6 * G * p_step
