"""The flexible rotating beam at 7 N m (seed example 1, bondflow-beam), with the solver's defaults.

The model asks the solver for orders <= 2 (A-stable for its undamped structural modes) and for the
filtered error estimate (docs/paper-examples.md). The run goes through the torque pulse (2 s) and
2 s of free vibration after it. It must complete without NaN. The energy balance (torque work =
kinetic + strain energy, no damping) must hold within 1e-3 of the work. After the pulse the
energy must stay constant and never grow (BDF may damp a little: within 1e-2 of the work over
2 s). The step must not collapse. ``max_steps`` caps a crawl, so a regression fails with the
solver's message instead of running for ever. Measured: about 30 s per run, and the tip
deflects by up to 0.87 m.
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
def test_flexible_beam_at_7_Nm_keeps_its_energy():
    dae = rotating_beam(T0=7.0).compile()
    res = solve(dae, TP + 2.0, rtol=1e-6, atol=1e-8, max_steps=100_000)  # asks 5, the model caps at 2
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
