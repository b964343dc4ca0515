"""RLC step response against its closed form; a delayed step into RC."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import Capacitor, Ground, Resistor, StepVoltage
from bondflow_electrical.examples import series_rlc


def rlc_closed_form(t, V, R, L, C):
    """Capacitor voltage of a series RLC after a step V at t = 0 from rest (any damping)."""
    alpha, w0 = R / (2 * L), 1 / np.sqrt(L * C)
    if alpha < w0:
        wd = np.sqrt(w0**2 - alpha**2)
        return V * (1 - np.exp(-alpha * t) * (np.cos(wd * t) + alpha / wd * np.sin(wd * t)))
    s1, s2 = -alpha + np.sqrt(alpha**2 - w0**2), -alpha - np.sqrt(alpha**2 - w0**2)
    return V * (1 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))


@pytest.mark.parametrize("R", [2.0, 6.0], ids=["underdamped", "overdamped"])
def test_series_rlc_step_matches_closed_form(R):
    V, L, C = 1.0, 0.5, 0.1
    dae = series_rlc(V=V, R=R, L=L, C=C).compile()
    t = np.linspace(0.0, 5.0, 101)
    res = solve(dae, 5.0, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    # tolerance: 1e-6 of the step at rtol 1e-8 (the global error of BDF is a few times rtol)
    np.testing.assert_allclose(res["c.v"], rlc_closed_form(t, V, R, L, C), rtol=0, atol=1e-6)
    # the inductor current is C v'
    wd_check = C * np.gradient(rlc_closed_form(t, V, R, L, C), t)
    assert np.max(np.abs(res["l.i"][5:-5] - wd_check[5:-5])) < 5e-3


def test_rc_with_delayed_step_starts_at_the_event():
    """A step at start = 0.1 s into R-C: v = V (1 - exp(-(t - 0.1)/RC)) after, 0 before."""
    m = Model("rc")
    m.add("src", StepVoltage(V="5 V", start="100 ms"))
    m.add("r", Resistor(R="1 kohm"))
    m.add("c", Capacitor(C="100 uF"))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r.p)
    m.connect(m.r.n, m.c.p)
    m.node(m.src.n, m.c.n, m.gnd.p)
    dae = m.compile()
    t = np.linspace(0, 0.5, 51)
    res = solve(dae, 0.5, rtol=1e-8, atol=1e-10, t_eval=t)
    assert res.success, res.message
    assert [round(e.t, 9) for e in res.events] == [0.1]
    expected = np.where(t < 0.1, 0.0, 5.0 * (1 - np.exp(-(t - 0.1) / 0.1)))
    np.testing.assert_allclose(res["c.v"], expected, atol=1e-6)
