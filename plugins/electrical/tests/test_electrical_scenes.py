"""The example scenes of plugins/electrical/examples run and agree with their closed forms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bondflow import scenes

from .helpers_electrical import electrical_plugin
from .test_electrical_rectifier import closed_form_events
from .test_electrical_rlc import rlc_closed_form

EXAMPLES = Path(__file__).parents[1] / "examples"


@pytest.fixture(scope="module", autouse=True)
def electrical_registered():
    with electrical_plugin("electrical-scenes"):
        yield


def run(name: str, tmp_path):
    out = scenes.load(EXAMPLES / f"{name}.toml").run(tmp_path, plot=False)  # plots: slow, not checked
    assert out.status == "success", out.message
    return out


def test_rlc_scene(tmp_path):
    out = run("rlc_step", tmp_path)
    np.testing.assert_allclose(out["c.v"], rlc_closed_form(out.t, 1.0, 2.0, 0.5, 0.1), atol=1e-6)
    assert (tmp_path / "rlc_step.csv").exists()


def test_dc_motor_scene(tmp_path):
    out = run("dc_motor", tmp_path)
    w_inf = 0.05 * 12 / (1.0 * 1e-5 + 0.05**2)
    tau = 1e-4 * 1.0 / (1.0 * 1e-5 + 0.05**2)
    assert out["motor.w"][-1] == pytest.approx(w_inf, rel=1e-3)  # 10 tau: e^-10 = 4.5e-5
    assert np.interp(1 - np.exp(-1), out["motor.w"] / w_inf, out.t) == pytest.approx(tau, rel=0.01)


def test_half_wave_rectifier_scene(tmp_path):
    out = run("half_wave_rectifier", tmp_path)
    expected, _ = closed_form_events(0.06)
    np.testing.assert_allclose([e.t for e in out.results.events], expected, atol=1e-7)


@pytest.mark.slow
def test_transistor_amplifier_scene(tmp_path):
    from bondflow.reference.transistor import TRANSISTOR_REFERENCE

    out = run("transistor_amplifier", tmp_path)
    probes = ["r0.p.e", "r1.p.e", "r3.p.e", "r4.n.e", "r5.p.e", "r7.p.e", "r8.n.e", "r9.p.e"]
    u = np.array([out[n][-1] for n in probes])
    err = np.abs(u - TRANSISTOR_REFERENCE.y) / (1 + np.abs(TRANSISTOR_REFERENCE.y))
    assert err.max() < 5e-5, err
