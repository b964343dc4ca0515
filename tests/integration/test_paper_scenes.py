"""The source paper's examples as scenes: the rigid four-bar scene follows Freudenstein's closed form."""

from pathlib import Path

import numpy as np

import bondflow.scenes as scenes
from bondflow_joint.examples.fourbar import freudenstein

ROOT = Path(__file__).resolve().parents[2]


def test_rigid_fourbar_scene_follows_freudenstein():
    res = scenes.load(ROOT / "examples" / "fourbar" / "fourbar_rigid.toml").run()
    assert res.status == "success", res.message
    assert res["crank.theta"][-1] > 1.0  # the crank has turned (a rad or more in 6 s)
    t4, t3 = freudenstein(res["crank.theta"])
    wrap = lambda a: np.angle(np.exp(1j * a))  # noqa: E731
    assert np.abs(wrap(res["follower.theta"] - t4)).max() < 1e-5  # rad, at rtol 1e-6
    assert np.abs(wrap(res["rod.theta"] - t3)).max() < 1e-5


def test_rotating_beam_scene_balances_torque_work_and_energy():
    from bondflow.solver import solve
    from bondflow_joint import energy_balance, energy_terms

    scene = scenes.load(ROOT / "examples" / "rotating_beam" / "rotating_beam.toml")
    dae = scene.compile()
    res = solve(dae, 0.5, rtol=1e-6, atol=1e-8)
    assert res.status == "success", res.message
    assert res.stats["max_order"] == 2  # the beam elements cap the order (undamped structural modes)
    e = energy_terms(dae, res)
    assert e["work"][-1] > 0
    assert np.abs(energy_balance(dae, res)).max() < 1e-4 * e["work"][-1]
