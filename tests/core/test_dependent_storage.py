"""Models with dependent storage (index 2 in the velocity formulation) simulate correctly.

A sympy-only peer (BondGraphTools 0.4.6) cannot simulate these; here they
compile to index-2 DAEs whose consistent start and solution match closed forms.
"""

import numpy as np
import pytest

from bondflow import Model, Zero
from bondflow.elements import C, R, SF
from bondflow.solver import solve

from .compile.test_models import gear_train


def test_rigid_gear_train_spins_up_as_one_inertia():
    dae = gear_train(False).compile()
    res = solve(dae, 5.0, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    m, T = 0.25, 2.0
    J_eq, b_eq = 0.01 + m * m * 0.2, m * m * 0.05  # reflected to shaft 1
    w1 = T / b_eq * (1 - np.exp(-res.t * b_eq / J_eq))
    assert np.abs(res["J1.port.f"] - w1).max() <= 1e-6 * w1.max()
    # the TF's power-in law f2 = -m f1; the shaft behind it turns at w2 = m w1
    assert np.abs(res["tf.p2.f"] + m * res["tf.p1.f"]).max() <= 1e-9 * w1.max()
    assert np.abs(res["J2.port.f"] - m * res["J1.port.f"]).max() <= 1e-9 * w1.max()


def test_capacitors_in_parallel_start_consistent_and_charge_as_one():
    m = Model("cc")
    z = m.add("z", Zero(domain="electrical"))
    m.add("src", SF(F=1.0))
    m.add("c1", C(C=1.0, q=0.5))  # inconsistent with c2.q = 0: one voltage for both
    m.add("c2", C(C=2.0))
    m.add("r", R(R=2.0))
    m.connect(m.src.port, z)
    for x in ("c1", "c2", "r"):
        m.connect(z, m[x].port)
    res = solve(m.compile(), 3.0, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    moved = {c.name for c in res.initial[0].projected}
    assert moved == {"c1.q", "c2.q"}  # the start was projected, and it says so
    q1, q2 = res["c1.q"][0], res["c2.q"][0]
    assert q1 / 1.0 == pytest.approx(q2 / 2.0, abs=1e-12)
    v0 = res["c1.port.e"][0]
    v = 2.0 + (v0 - 2.0) * np.exp(-res.t / 6.0)  # R I + (v0 - R I) e^{-t / (R (C1 + C2))}
    assert np.abs(res["c1.port.e"] - v).max() < 1e-6


def test_initial_values_report_what_had_to_change():
    m = Model("cc")
    z = m.add("z", Zero(domain="electrical"))
    m.add("c1", C(C=1.0, q="2 C"))
    m.add("c2", C(C=1.0, q=0.0))
    m.connect(z, m.c1.port)
    m.connect(z, m.c2.port)
    dae = m.compile()
    y, yp, record = dae.initial_values(rtol=1e-12, atol=1e-6)  # (nearly) equal error weights
    q1, q2 = y[dae.lookup("c1.q")[0]], y[dae.lookup("c2.q")[0]]
    # equal capacitors, equal weights: the minimum-norm correction shares the charge evenly
    assert q1 == pytest.approx(q2, abs=1e-9) and q1 + q2 == pytest.approx(2.0, rel=1e-5)
    assert {c.name for c in record.projected} == {"c1.q", "c2.q"}
    assert "c1.q" in record.summary()
