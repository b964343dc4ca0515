"""Ebers-Moll transistors at a DC operating point: the NPN against the same equations solved
by scipy, and the PNP as the NPN's mirror image (every potential and current negated)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from bondflow import Model
from bondflow.solver import solve
from bondflow_electrical import NPN, PNP, ConstantVoltage, Ground, Resistor

from .helpers_electrical import value

VCC, RB, RC, RE = 10.0, 1e6, 2e3, 500.0  # forward active: I_C ~ 0.9 mA, V_CE ~ 7.8 V
IES, AF, ICS, AR, VT = 1e-14, 0.99, 1.98e-14, 0.5, 0.025852


def biased_stage(sign: float, cls) -> Model:
    """A base resistor RB and collector resistor RC from a supply sign*VCC, emitter through RE."""
    m = Model("stage")
    m.add("vcc", ConstantVoltage(V=sign * VCC))
    m.add("rb", Resistor(R=RB))
    m.add("rc", Resistor(R=RC))
    m.add("re", Resistor(R=RE))
    m.add("q", cls(IES=IES, alphaF=AF, ICS=ICS, alphaR=AR, Vt=VT))
    m.add("gnd", Ground())
    m.node(m.vcc.p, m.rb.p, m.rc.p, name="supply")
    m.connect(m.rb.n, m.q.b)
    m.connect(m.rc.n, m.q.c)
    m.connect(m.q.e, m.re.p)
    m.node(m.vcc.n, m.re.n, m.gnd.p, name="ref")
    return m


def npn_operating_point():
    """Node potentials (b, c, e) from KCL with the Ebers-Moll currents, by fsolve."""
    def currents(vb, vc, ve):
        i_f = IES * (math.exp((vb - ve) / VT) - 1)
        i_r = ICS * (math.exp((vb - vc) / VT) - 1)
        ic, ie = AF * i_f - i_r, -(i_f - AR * i_r)
        return ic, -(ic + ie), ie

    def kcl(x):
        vb, vc, ve = x
        ic, ib, ie = currents(vb, vc, ve)
        return [(VCC - vb) / RB - ib, (VCC - vc) / RC - ic, -ie - ve / RE]

    x, info, ier, msg = fsolve(kcl, [1.05, 8.0, 0.45], xtol=1e-14, full_output=True)
    assert ier == 1, msg
    return x, currents(*x)


def run_static(m):
    dae = m.compile()
    res = solve(dae, 1e-3, rtol=1e-10, atol=1e-14, t_eval=[1e-3])
    assert res.success, res.message
    return dae, res


def test_npn_bias_point_matches_the_ebers_moll_equations():
    dae, res = run_static(biased_stage(1.0, NPN))
    (vb, vc, ve), (ic, ib, ie) = npn_operating_point()
    got = [value(dae, res, f"q.{p}.e")[-1] for p in "bce"]
    np.testing.assert_allclose(got, [vb, vc, ve], rtol=1e-8)
    assert value(dae, res, "q.c.f")[-1] == pytest.approx(ic, rel=1e-8)
    assert value(dae, res, "q.b.f")[-1] == pytest.approx(ib, rel=1e-8)
    # forward active: the collector current is about beta = alphaF / (1 - alphaF) = 99 times the base current
    assert ic / ib == pytest.approx(AF / (1 - AF), rel=1e-3)


def test_pnp_is_the_mirror_image_of_the_npn():
    dn, rn = run_static(biased_stage(1.0, NPN))
    dp, rp = run_static(biased_stage(-1.0, PNP))
    for name in ("q.b.e", "q.c.e", "q.e.e", "q.b.f", "q.c.f", "q.e.f"):
        assert value(dp, rp, name)[-1] == pytest.approx(-value(dn, rn, name)[-1], rel=1e-9, abs=1e-15)
