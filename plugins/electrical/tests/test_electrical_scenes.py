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
    from bondflow_testset.transistor import TRANSISTOR_REFERENCE

    out = run("transistor_amplifier", tmp_path)
    probes = ["r0.p.e", "r1.p.e", "r3.p.e", "r4.n.e", "r5.p.e", "r7.p.e", "r8.n.e", "r9.p.e"]
    u = np.array([out[n][-1] for n in probes])
    err = np.abs(u - TRANSISTOR_REFERENCE.y) / (1 + np.abs(TRANSISTOR_REFERENCE.y))
    assert err.max() < 5e-5, err


def _chain_levels(out, t_at: float) -> list[float]:
    i = int(np.argmin(np.abs(out.t - t_at)))
    return [out[n][i] for n in ("r_source.n.e", "inv1.n.d.e", "inv2.n.d.e", "inv3.n.d.e")]


def test_cmos_inverter_chain_first_edge(tmp_path):
    """The CMOS inverter chain through its first rising input edge (to 0.45 us): at 0.15 us (input low) the
    stages sit at 3.3, 0, 3.3 V and at 0.45 us (input high for 0.2 us) at 0, 3.3, 0 V, each within 1 mV;
    the output is the input inverted three times, later than the input (its 50 % crossing after the
    input's)."""
    scene = scenes.load(EXAMPLES / "cmos_inverter_chain.toml")
    out = scene.run(tmp_path, plot=False, t_end=0.45e-6)
    assert out.status == "success", out.message
    np.testing.assert_allclose(_chain_levels(out, 0.15e-6), [0.0, 3.3, 0.0, 3.3], atol=1e-3)
    np.testing.assert_allclose(_chain_levels(out, 0.45e-6), [3.3, 0.0, 3.3, 0.0], atol=1e-3)
    t_in = out.t[np.argmax(out["r_source.n.e"] > 1.65)]
    t_out = out.t[np.argmax((out.t > 0.2e-6) & (out["inv3.n.d.e"] < 1.65))]
    assert t_out > t_in


@pytest.mark.slow
def test_cmos_inverter_chain_scene(tmp_path):
    """The whole scene (two pulses, 4 us): the logic levels after every edge, within 1 mV; the supply
    delivers power only while the stages switch (below 1 uW when settled)."""
    out = run("cmos_inverter_chain", tmp_path)
    for t_at, levels in ((0.15e-6, [0.0, 3.3, 0.0, 3.3]), (0.9e-6, [3.3, 0.0, 3.3, 0.0]),
                         (1.9e-6, [0.0, 3.3, 0.0, 3.3]), (2.9e-6, [3.3, 0.0, 3.3, 0.0]),
                         (3.9e-6, [0.0, 3.3, 0.0, 3.3])):
        np.testing.assert_allclose(_chain_levels(out, t_at), levels, atol=1e-3)
    settled = (out.t > 0.7e-6) & (out.t < 1.0e-6)
    assert np.abs(out["supply_power"][settled]).max() < 1e-6
    assert out["supply_power"].max() > 1e-3


@pytest.mark.slow
def test_cmos_inverter_chain_of_chip_sized_devices_starts_and_switches(tmp_path):
    """The same chain with devices of integrated-circuit size (W = 2 and 5 um, L = 1 um: femtofarad gate
    charges) driving 10 fF: it starts (its nodes are held only by those charges) and reaches the same
    logic levels after the first edge."""
    text = (EXAMPLES / "cmos_inverter_chain.toml").read_text()
    text = text.replace('Wn = "1 mm", Wp = "2.5 mm", L = "10 um"', 'Wn = "2 um", Wp = "5 um", L = "1 um"')
    text = text.replace('C = "100 pF"', 'C = "10 fF"')
    assert 'L = "1 um"' in text and '"10 fF"' in text
    out = scenes.loads(text, file=str(EXAMPLES / "chip.toml")).run(tmp_path, plot=False, t_end=0.45e-6)
    assert out.status == "success", out.message
    np.testing.assert_allclose(_chain_levels(out, 0.15e-6), [0.0, 3.3, 0.0, 3.3], atol=1e-3)
    np.testing.assert_allclose(_chain_levels(out, 0.45e-6), [3.3, 0.0, 3.3, 0.0], atol=1e-3)
