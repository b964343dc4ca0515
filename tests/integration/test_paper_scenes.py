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
