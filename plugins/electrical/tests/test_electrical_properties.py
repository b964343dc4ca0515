"""Property tests (hypothesis): a resistive divider and an ideal transformer for random values."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import ConstantVoltage, Ground, Resistor
from bondflow_electrical.examples import transformer_load

from .helpers_electrical import value

ohms = st.floats(min_value=1e-2, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=15, deadline=None)
@given(R1=ohms, R2=ohms, V=st.floats(min_value=-100.0, max_value=100.0))
def test_divider_output_is_V_R2_over_R1_plus_R2(R1, R2, V):
    m = Model("div")
    m.add("src", ConstantVoltage(V=V))
    m.add("r1", Resistor(R=R1))
    m.add("r2", Resistor(R=R2))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r1.p)
    m.connect(m.r1.n, m.r2.p)
    m.node(m.src.n, m.r2.n, m.gnd.p)
    dae = m.compile()
    res = solve(dae, 1.0, rtol=1e-10, atol=1e-12, t_eval=[1.0])
    assert res.success, res.message
    assert value(dae, res, "r2.p.e")[-1] == pytest.approx(V * R2 / (R1 + R2), rel=1e-9, abs=1e-12)


@settings(max_examples=15, deadline=None)
@given(n=st.floats(min_value=1e-2, max_value=1e2), R=ohms)
def test_transformer_reflects_the_load_as_n_squared_R(n, R):
    dae = transformer_load(V=10.0, n=n, R=R).compile()
    # atol above the rounding of the largest current (a ground's current is a sum of currents of up to
    # 10 / (n^2 R) A: with atol below eps times that, no step size passes the error test)
    current = 10.0 / (n * n * R) * max(1.0, n, 1.0 / n)
    res = solve(dae, 1.0, rtol=1e-10, atol=1e-13 * (1.0 + current), t_eval=[1.0])
    assert res.success, res.message
    assert value(dae, res, "tr.p1.f")[-1] == pytest.approx(10.0 / (n * n * R), rel=1e-9)
