"""The flexible rotating beam at 7 N m (seed example 1, bondflow-beam), with the solver's defaults.

The beam plugin's own tests run it with max_order=2 (A-stable orders for its
undamped high-frequency modes). Here the solver runs as a user would first
run it (orders up to 5), through the torque pulse (2 s) and 2 s of free
vibration after it: the run must complete without NaN, the energy balance
(torque work = kinetic + strain energy, no damping) must hold within 1e-3 of
the work, the energy after the pulse must stay constant (BDF may damp a
little: within 1e-2 of the work over 2 s) and must never grow, and the
step must not collapse. ``max_steps`` caps a crawl so that the case fails
with the solver's message instead of running for ever: in this session (2
loaded cores) the two runs together did not finish within 20 minutes, so the
case is unverified; see the hard-case report.
"""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import solve

from .checks import assert_steps_sound
from .plugin_paths import plugin

joint = plugin("joint")  # first: bondflow-beam builds on it
plugin("mechanical")
plugin("beam")
from bondflow_beam.examples.rotating_beam import TP, rotating_beam, tip_deflection  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize("max_order", [5, 2])
def test_flexible_beam_at_7_Nm_keeps_its_energy(max_order):
    dae = rotating_beam(T0=7.0).compile()
    res = solve(dae, TP + 2.0, rtol=1e-6, atol=1e-8, max_order=max_order, max_steps=100_000)
    assert res.status == "success", res.message
    assert np.all(np.isfinite(res.y))
    e = joint.energy_terms(dae, res)
    W = e["work"]
    assert np.abs(joint.energy_balance(dae, res)).max() <= 1e-3 * W.max()
    after = res.t >= TP
    total = e["kinetic"][after] + e["potential"][after] if "kinetic" in e else None
    if total is not None:
        assert np.ptp(total) <= 1e-2 * W.max()
        assert np.all(np.diff(total) <= 1e-6 * W.max())
    assert np.abs(tip_deflection(res)).max() > 0.1  # large deflection: the hard regime
    assert_steps_sound(res, floor=1e-9)
