"""An event whose action makes another component's event function cross zero at the same instant
fires that one too (a cascade): a step source closing a level-controlled switch."""

import numpy as np

from bondflow import Component, Mode, Model, One, Power, Signal
from bondflow.elements import C, R, SE
from bondflow.signals import Step
from bondflow.solver import solve


class LevelSwitch(Component):
    """Closed (e = 0) once its control u rises through 0.5, open (f = 0) before; armed only while open."""

    ports = (Power("port"), Signal("u", "in"))
    modes = (Mode("on", 0.0),)

    def equations(self, s):
        return [s.on * s.port.e + (1 - s.on) * s.port.f]

    def events(self, s):
        return [((1 - s.on) * (s.u - 0.5) - s.on, 1)]

    def on_event(self, which, ctx):
        ctx.modes["on"] = 1.0


def test_step_closes_switch_at_the_same_instant():
    m = Model("rc")
    j = m.add("j", One(domain="electrical"))
    m.add("src", SE(E=10.0))
    m.add("r", R(R=1.0))
    m.add("c", C(C=0.1))
    m.add("sw", LevelSwitch())
    m.add("ctl", Step(height=1.0, t0=0.05))
    m.connect(m.ctl.y, m.sw.u)
    m.connect(m.src.port, j)
    for x in ("r", "c", "sw"):
        m.connect(j, m[x].port)
    t = np.linspace(0, 0.3, 61)
    res = solve(m.compile(), 0.3, rtol=1e-9, atol=1e-11, t_eval=t)
    assert res.status == "success", res.message
    assert [round(e.t, 9) for e in res.events] == [0.05, 0.05]  # the step, then the switch it closed
    assert [e.which for e in res.events] == [[0], [1]] or [e.which for e in res.events] == [[1], [0]]
    v = np.where(t < 0.05, 0.0, 10 * (1 - np.exp(-(t - 0.05) / 0.1)))
    assert np.abs(res["c.port.e"] - v).max() < 1e-6
