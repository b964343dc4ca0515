"""A component may use the time derivative of its power ports' variables (s.der(s.p.e)): a charge-based
capacitance writes i = dQ(v)/dt; the node's potential becomes a differential variable of the model."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Component, Model, ModelError, Param, Power
from bondflow.dae import DIFFERENTIAL
from bondflow.elements import R, SE
from bondflow.junctions import One, Zero
from bondflow.solver import solve


class ChargeCapacitor(Component):
    """A capacitor given by its charge Q(v) = C0 v + C1 v^2 / 2, its current dQ/dt = (C0 + C1 v) v'.

    Ports: port (generic power port).
    Parameters: C0 [{port.f}*s/{port.e}] = 1e-6; C1 [{port.f}*s/{port.e}**2] = 0.
    States: none (the port's effort is differentiated).
    Effects: none.
    Equations: port.f = (C0 + C1 port.e) der(port.e).
    """

    ports = (Power("port"),)
    parameters = (Param("C0", "{port.f}*s/{port.e}", 1e-6, "linear capacitance"),
                  Param("C1", "{port.f}*s/{port.e}**2", 0.0, "its slope in the voltage"))

    def equations(self, s):
        return [s.port.f - (s.C0 + s.C1 * s.port.e) * s.der(s.port.e)]


def _rc(C0: float, C1: float) -> Model:
    m = Model("rc")
    j = m.add("j", One())
    node = m.add("node", Zero())
    m.add("src", SE(E=2.0, domain="electrical"))
    m.add("r", R(R=1000.0))
    m.add("c", ChargeCapacitor(C0=C0, C1=C1))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, node)
    m.connect(node, m.c.port)
    return m


def test_a_charge_capacitor_charges_along_the_closed_form():
    """Linear (C1 = 0): v = 2 (1 - exp(-t / RC)) to 1e-7 V at rtol 1e-8; the node's potential is a
    differential variable and the kernel differentiates a port variable."""
    dae = _rc(1e-6, 0.0).compile()
    kinds = dict(zip(dae.names, dae.kinds))
    assert kinds["c.port.e"] == DIFFERENTIAL
    res = solve(dae, 5e-3, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    assert np.abs(res["c.port.e"] - 2.0 * (1 - np.exp(-res.t / 1e-3))).max() < 1e-7


def test_a_nonlinear_charge_capacitor_keeps_its_charge_balance():
    """Q(v) = C0 v + C1 v^2/2 through R from 2 V: R i = 2 - v and i = dQ/dt, so the charge that went
    through R, integrated from the current, equals Q(v(t)) (to 1e-6 of Q at rtol 1e-9); at rest
    v = 2 V (1e-6 V after 22 time constants)."""
    C0, C1 = 1e-6, 4e-7
    dae = _rc(C0, C1).compile()
    res = solve(dae, 0.04, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, 0.04, 20001))
    assert res.status == "success", res.message
    v, i = res["c.port.e"], res["c.port.f"]
    q_through = np.concatenate([[0.0], np.cumsum((i[1:] + i[:-1]) / 2 * np.diff(res.t))])
    Q = C0 * v + C1 * v**2 / 2
    assert np.abs(q_through - Q).max() < 1e-6 * Q.max()
    assert abs(v[-1] - 2.0) < 1e-6


def test_only_states_and_power_port_variables_have_derivatives():
    class Bad(ChargeCapacitor):
        def equations(self, s):
            return [s.port.f - s.der(s.C0)]

    m = Model("bad")
    m.add("src", SE(E=1.0, domain="electrical"))
    m.add("c", Bad())
    m.connect(m.src.port, m.c.port)
    with pytest.raises(ModelError, match=r"der\(C0\): only states and power-port variables have derivatives"):
        m.compile()
