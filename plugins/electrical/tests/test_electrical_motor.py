"""DC motor: steady speed k V / (R b + k^2), the mechanical time constant, the exact
linear response, the word model equals the lumped component, load torque."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_electrical.examples import dc_motor_drive

P = dict(R=1.0, L=1e-3, k=0.05, J=1e-4, b=1e-5)
V = 12.0


def exact_speed(t, V, R, L, k, J, b, TL=0.0):
    """x = (i, w): x' = A x + u, from rest: x(t) = xs - exp(A t) xs, xs = -A^-1 u, with
    exp(A t) from the eigen-decomposition of A (distinct eigenvalues)."""
    A = np.array([[-R / L, -k / L], [k / J, -b / J]])
    u = np.array([V / L, -TL / J])
    xs = -np.linalg.solve(A, u)
    lam, X = np.linalg.eig(A)
    c = np.linalg.solve(X, xs)
    x = xs[:, None] - (X @ (c[:, None] * np.exp(np.outer(lam, t)))).real
    return x[1]


@pytest.fixture(scope="module")
def run():
    out = {}
    for word in (False, True):
        dae = dc_motor_drive(V=V, word_model=word, **P).compile()
        t = np.linspace(0, 0.8, 801)
        res = solve(dae, 0.8, rtol=1e-9, atol=1e-10, t_eval=t)
        assert res.success, res.message
        out[word] = (t, res["motor.rotor.w"] if word else res["motor.w"])
    return out


def test_steady_speed_is_kV_over_Rb_plus_k2(run):
    t, w = run[False]
    w_inf = P["k"] * V / (P["R"] * P["b"] + P["k"] ** 2)
    # after 20 time constants the transient is below e^-20 of w_inf
    assert w[-1] == pytest.approx(w_inf, rel=1e-6)


def test_time_constant_is_JR_over_Rb_plus_k2(run):
    t, w = run[False]
    tau = P["J"] * P["R"] / (P["R"] * P["b"] + P["k"] ** 2)
    w_inf = P["k"] * V / (P["R"] * P["b"] + P["k"] ** 2)
    # time to 1 - 1/e of the final speed, by interpolation of the output; L/R = 1 ms against
    # tau = 40 ms makes the response slightly second order, within 1 % of tau
    t63 = np.interp(1 - np.exp(-1), w / w_inf, t)
    assert t63 == pytest.approx(tau, rel=0.01)
    # the tail decays with the slow eigenvalue of the (i, w) system, which tends to -1/tau as L -> 0
    A = np.array([[-P["R"] / P["L"], -P["k"] / P["L"]], [P["k"] / P["J"], -P["b"] / P["J"]]])
    lam = max(np.linalg.eigvals(A).real)
    window = (t > 0.1) & (t < 0.3)
    slope = np.polyfit(t[window], np.log(w_inf - w[window]), 1)[0]
    assert slope == pytest.approx(lam, rel=1e-4)
    assert -1 / lam == pytest.approx(tau, rel=3 * P["L"] / P["R"] / tau)


def test_speed_matches_the_exact_linear_response(run):
    t, w = run[False]
    np.testing.assert_allclose(w, exact_speed(t, V, **P), rtol=0, atol=1e-5 * 240)


def test_word_model_equals_lumped_motor(run):
    np.testing.assert_allclose(run[True][1], run[False][1], rtol=0, atol=1e-5 * 240)


def test_load_torque_lowers_the_steady_speed():
    TL = 0.02
    dae = dc_motor_drive(V=V, load_torque=f"{TL} N*m", **P).compile()
    res = solve(dae, 1.0, rtol=1e-9, atol=1e-10, t_eval=[1.0])
    assert res.success, res.message
    w_inf = (P["k"] * V - P["R"] * TL) / (P["R"] * P["b"] + P["k"] ** 2)
    assert res["motor.w"][-1] == pytest.approx(w_inf, rel=1e-6)
    assert res["motor.i"][-1] == pytest.approx((P["b"] * w_inf + TL) / P["k"], rel=1e-6)
