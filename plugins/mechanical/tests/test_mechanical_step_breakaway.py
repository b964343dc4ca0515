"""A force that jumps past the static limit breaks a stuck block loose at that very instant
(the solver's event cascade: the step's event makes the friction's breakaway function cross)."""

import numpy as np

from bondflow import Model
from bondflow.signals import Step
from bondflow.solver import solve
from bondflow_mechanical import Fixed, ForceSource, Friction, Mass


def test_step_force_breaks_a_stuck_block_loose_at_once():
    m = Model("block")
    m.add("wall", Fixed())
    m.add("fric", Friction(Fc=1.0, Fs=1.0))
    m.add("block", Mass(m=2.0))
    m.add("push", ForceSource())
    m.add("step", Step(height=2.0, t0=0.5))
    m.connect(m.step.y, m.push.u)
    m.node(m.wall.flange, m.fric.a)
    m.node(m.fric.b, m.block.flange, m.push.flange)
    t = np.linspace(0, 1.0, 21)
    res = solve(m.compile(), 1.0, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.status == "success", res.message
    assert [round(e.t, 9) for e in res.events] == [0.5, 0.5]  # the step, then the breakaway
    # stuck until 0.5 s, then a = (F - Fc) / m = 0.5 m/s^2
    v = np.where(t < 0.5, 0.0, 0.5 * (t - 0.5))
    assert np.abs(res["block.v"] - v).max() < 1e-8
