"""The test set's transistor amplifier built from the library (two forward-active
Ebers-Moll NPNs, ten resistors, five capacitors, two sources) against the
published reference at t = 0.2 s (the Test Set for IVP Solvers, release 2.4: PSIDE at tol 1e-14)."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_electrical.examples import TRANSISTOR_NODE_PROBES, transistor_amplifier
from bondflow_testset.transistor import TRANSISTOR_REFERENCE, Transistor


def node_voltages(dae, y: np.ndarray) -> np.ndarray:
    out = []
    for name in TRANSISTOR_NODE_PROBES:
        idx, sign = dae.lookup(name)
        out.append(sign * y[idx])
    return np.array(out)


@pytest.fixture(scope="module")
def dae():
    return transistor_amplifier().compile()


def test_model_is_the_test_set_dae_at_the_start(dae):
    """At the test set's consistent U(0), the library's node potentials equal U(0), and the
    capacitor currents C dv/dt from consistent initialisation match the test set's U'(0)."""
    res = solve(dae, 1e-9, rtol=1e-10, atol=1e-12, t_eval=[0.0])
    ref = Transistor()
    np.testing.assert_allclose(node_voltages(dae, res.y[0]), ref.y0, atol=1e-12)
    up = []
    for name in TRANSISTOR_NODE_PROBES:
        idx, sign = dae.lookup(name)
        up.append(sign * res.yp[0, idx] if dae.kinds[idx] == 0 else np.nan)
    # capacitor voltages are the states: C1 = U1 - U2, C2 = U3, C3 = U4 - U5, C4 = U6, C5 = U7 - U8
    ypc = {n: res.yp[0, dae.lookup(f"{n}.v")[0]] * dae.lookup(f"{n}.v")[1] for n in ("c1", "c2", "c3", "c4", "c5")}
    u = ref.yp0
    np.testing.assert_allclose([ypc["c1"], ypc["c2"], ypc["c3"], ypc["c4"], ypc["c5"]],
                               [u[0] - u[1], u[2], u[3] - u[4], u[5], u[6] - u[7]], rtol=1e-9, atol=1e-9)


def test_transistor_amplifier_matches_reference_at_0_2(dae):
    # rtol = atol = 1e-4 keeps this case near 15 s with the current solver; the slow case below
    # asks for 1e-5 at 1e-6. Tolerance: the test set's mixed error |y - yref| / (1 + |yref|).
    res = solve(dae, 0.2, rtol=1e-4, atol=1e-4, t_eval=[0.2])
    assert res.success, res.message
    u = node_voltages(dae, res.y[-1])
    err = np.abs(u - TRANSISTOR_REFERENCE.y) / (1 + np.abs(TRANSISTOR_REFERENCE.y))
    assert err.max() < 1e-3, err


@pytest.mark.slow
def test_transistor_amplifier_matches_reference_tightly(dae):
    res = solve(dae, 0.2, rtol=1e-6, atol=1e-6, t_eval=[0.2])
    assert res.success, res.message
    u = node_voltages(dae, res.y[-1])
    err = np.abs(u - TRANSISTOR_REFERENCE.y) / (1 + np.abs(TRANSISTOR_REFERENCE.y))
    assert err.max() < 1e-5, err
