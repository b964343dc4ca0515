"""The core-only scenes in examples/ run and match their closed forms (the plugins' example scenes are
checked in tests/integration, which needs the plugins installed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def run(name: str):
    res = scenes.load(ROOT / "examples" / f"{name}.toml").run()
    assert res.status == "success", res.message
    return res


def test_every_core_example_is_checked_here():
    assert {p.stem for p in EXAMPLES} == {"rc_circuit", "rc_ladder", "mass_spring_damper", "dc_motor",
                                          "dc_motor_tolerances"}


def test_rc_circuit_matches_the_closed_form():
    res = run("rc_circuit")
    t = res.t
    v = 5.0 * (1 - np.exp(-t / 1e-3))
    assert np.max(np.abs(res["capacitor.port.e"] - v)) < 5e-5             # V (rtol 1e-6)
    assert np.allclose(res["P_resistor"], (5.0 - v) ** 2 / 1e3, atol=2e-7)  # W


def test_mass_spring_damper_matches_the_damped_oscillation():
    # x(t) = x0 exp(-z wn t) (cos wd t + z / sqrt(1 - z^2) sin wd t), wn = 10 rad/s, z = 0.1
    res = run("mass_spring_damper")
    wn, z, x0 = 10.0, 0.1, 0.1
    wd = wn * math.sqrt(1 - z * z)
    t = res.t
    x = x0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))
    assert np.max(np.abs(res["spring.q"] - x)) < 1e-6                       # m, at rtol 1e-8
    # energy decays monotonically by the damper's dissipation: E' = -b v^2 <= 0
    e = res["energy"]
    assert e[0] == pytest.approx(0.5 * 100 * x0 ** 2, rel=1e-9)
    assert np.all(np.diff(e) <= 1e-9)


def test_dc_motor_reaches_its_steady_speed():
    res = run("dc_motor")
    K, V, Ra, b = 0.05, 12.0, 1.0, 1e-4
    w = K * V / (Ra * b + K * K)
    assert res["J.port.f"][-1] == pytest.approx(w, rel=1e-3)   # 10 s is about twelve mechanical time constants
    assert res["La.port.f"][-1] == pytest.approx(b * w / K, rel=1e-3)


def test_dc_motor_tolerances_sweep_gives_each_members_steady_speed():
    """The example's [sweep]: 1,000 members (batched in this process), each at its own steady speed."""
    res = scenes.load(ROOT / "examples" / "dc_motor_tolerances.toml").sweep(executor="serial", plot=False)
    assert res.counts == {"success": 1000} and set(res.stepper) == {"batch"}
    K, V, b = 0.05, 12.0, 1e-4
    np.testing.assert_allclose(res["w_end"], K * V / (res["Ra.R"] * b + K * K), rtol=1e-3)
    assert 0.9e-2 <= np.min(res["La.I"]) and np.max(res["La.I"]) <= 1.1e-2 and 0.04 < np.std(res["Ra.R"]) < 0.06


def test_rc_ladder_ends_as_a_divider():
    res = run("rc_ladder")
    # 8 x 1 kohm in series with 10 kohm: stage k's capacitor sits at (18 - k) / 18 V
    assert res["s1.c.port.e"][-1] == pytest.approx(17 / 18, rel=1e-4)
    assert res["s8.c.port.e"][-1] == pytest.approx(10 / 18, rel=1e-4)
    assert res["load.port.f"][-1] == pytest.approx(1 / 18e3, rel=1e-4)
