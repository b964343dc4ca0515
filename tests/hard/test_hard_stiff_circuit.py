"""A circuit from core elements with stiffness ratio about 1e9, against its exact solution.

Source v_s = A sin(2 pi f t) (MSE driven by a Sine block) -> R1 -> node 1
(C1 to ground) -> R2 -> node 2 (C2 to ground); R1 = R2 = 1 Ohm, C1 = 1 F,
C2 = 1e-9 F. With x = (v1, v2): x' = M x + b v_s(t),

    M = [[-(1/R1 + 1/R2)/C1, 1/(R2 C1)], [1/(R2 C2), -1/(R2 C2)]],  b = (1/(R1 C1), 0),

eigenvalues about -1e9 and -0.5: stiffness ratio about 2e9. C2 starts charged
(v2 = 1 V), so the fast mode is excited at t = 0 and must be resolved, then
stepped over. Exact solution: x = x_p + expm(M t)(x(0) - x_p(0)) with the
sinusoidal particular solution x_p(t) = Im(z e^{i w t}), (i w I - M) z = A b.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from bondflow import Model
from bondflow.elements import C, MSE, R, SE
from bondflow.junctions import One, Zero
from bondflow.signals import Sine

from bondflow.solver import solve

from .checks import assert_finished, assert_steps_sound

R1, R2, C1, C2 = 1.0, 1.0, 1.0, 1e-9
AMP, FREQ = 1.0, 0.5
V2_0 = 1.0


def two_stage(source: bool) -> Model:
    m = Model("stiff")
    if source:
        src = m.add("src", MSE(domain="electrical"))
        sine = m.add("sine", Sine(amplitude=AMP, frequency=FREQ))
        m.connect(sine.y, src.u)
    else:
        src = m.add("src", SE(E=0.0, domain="electrical"))
    prev = m.add("n0", Zero())
    m.connect(src.port, prev)
    for k, (r, c, q0) in enumerate(((R1, C1, 0.0), (R2, C2, V2_0 * C2)), start=1):
        s = m.add(f"s{k}", One())
        m.connect(prev, s)
        m.connect(s, m.add(f"r{k}", R(R=r)).port)
        node = m.add(f"n{k}", Zero())
        m.connect(s, node)
        m.connect(node, m.add(f"c{k}", C(C=c, q=q0)).port)
        prev = node
    return m


def _matrix() -> tuple[np.ndarray, np.ndarray]:
    M = np.array([[-(1 / R1 + 1 / R2) / C1, 1 / (R2 * C1)], [1 / (R2 * C2), -1 / (R2 * C2)]])
    return M, np.array([1 / (R1 * C1), 0.0])


def exact(t: np.ndarray, source: bool) -> np.ndarray:
    """(v1, v2) at times t (m,): shape (m, 2)."""
    M, b = _matrix()
    w = 2 * np.pi * FREQ
    z = np.linalg.solve(1j * w * np.eye(2) - M, AMP * b) if source else np.zeros(2, complex)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    xp = np.imag(z[None, :] * np.exp(1j * w * t)[:, None])
    d0 = np.array([0.0, V2_0]) - np.imag(z)
    lam, V = np.linalg.eig(M)  # expm(M t) = V diag(exp(lam t)) V^-1 (distinct real eigenvalues)
    c = np.linalg.solve(V, d0)
    return xp + (np.exp(np.outer(t, lam)) * c[None, :]) @ V.T


def test_exact_solution_agrees_with_expm():
    t = np.array([0.0, 1e-9, 1e-3, 2.5])
    M = _matrix()[0]
    x = exact(t, False)
    for tt, xx in zip(t, x):
        assert np.allclose(xx, expm(M * tt) @ np.array([0.0, V2_0]), rtol=1e-12, atol=1e-14)


def test_the_case_is_as_stiff_as_stated():
    lam = np.linalg.eigvals(_matrix()[0])
    assert np.all(lam.real < 0)
    assert abs(lam).max() / abs(lam).min() >= 1e9


@pytest.mark.parametrize("rtol", [1e-5, 1e-8])
def test_stiff_driven_circuit_matches_exact_solution(rtol):
    atol = 1e-10
    res = solve(two_stage(True).compile(), 10.0, rtol=rtol, atol=atol)
    assert_finished(res)
    v = np.c_[res["c1.port.e"], res["c2.port.e"]]
    ref = exact(res.t, True)
    # every output point, fast transient included: within 100 of its error weights
    # (global error accumulates over steps; 100 covers that at both tolerances)
    tol = 100 * (rtol * np.abs(ref).max(axis=0) + atol)
    assert np.all(np.abs(v - ref) <= tol), np.abs(v - ref).max(axis=0)
    # stiffly stepped: an explicit method would need ~1e10 steps for stability
    assert res.stats["steps"] < 3000, res.stats
    h = assert_steps_sound(res, floor=1e-13)
    assert h[0] < 1e-9 and h.max() > 1e-2  # resolves the 1 ns transient, then steps over it


def test_stiff_passive_circuit_only_dissipates():
    """Without the source: stored energy q1^2/(2 C1) + q2^2/(2 C2) never grows
    and matches the exact decay."""
    rtol, atol = 1e-7, 1e-12
    res = solve(two_stage(False).compile(), 10.0, rtol=rtol, atol=atol)
    assert_finished(res)
    q1, q2 = res["c1.q"], res["c2.q"]
    energy = q1 ** 2 / (2 * C1) + q2 ** 2 / (2 * C2)
    e0 = energy[0]
    assert np.all(np.diff(energy) <= 1e-6 * e0), np.diff(energy).max()
    ref = exact(res.t, False)
    e_ref = ref[:, 0] ** 2 * C1 / 2 + ref[:, 1] ** 2 * C2 / 2
    assert np.abs(energy - e_ref).max() <= 1e-4 * e0
    assert_steps_sound(res, floor=1e-14)
