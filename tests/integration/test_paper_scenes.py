"""The source paper's examples as scenes: the rigid four-bar scene follows Freudenstein's closed form."""

from pathlib import Path

import numpy as np
import pytest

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


def _balance(scene_file: str, t_end: float | None = None, rtol: float | None = None):
    from bondflow.solver import solve
    from bondflow_joint import energy_balance, energy_terms

    scene = scenes.load(ROOT / "examples" / "rotating_beam" / scene_file)
    dae = scene.compile()
    res = solve(dae, t_end, rtol=rtol, atol=rtol * 1e-2)
    assert res.status == "success", res.message
    assert res.stats["max_order"] == 2  # the beam elements cap the order (undamped structural modes)
    assert res.stats["error_filter"]  # and ask for the filtered error estimate
    e = energy_terms(dae, res)
    return res, e, np.abs(energy_balance(dae, res)).max()


def test_rotating_beam_scene_balances_torque_work_and_energy():
    res, e, worst = _balance("rotating_beam.toml", 3.0, 1e-4)  # the scene's own t_end and rtol
    assert e["work"].max() > 0.05  # [J]
    assert worst < 1e-3 * e["work"].max()


@pytest.mark.slow
def test_rotating_beam_7Nm_scene_balances_torque_work_and_energy():
    res, e, worst = _balance("rotating_beam_7Nm.toml", 3.0, 1e-4)
    assert e["work"].max() > 5.0  # [J]
    assert worst < 1e-3 * e["work"].max()


def _fourbar_scene(tmp_path, on: str, t_end: str):
    text = (ROOT / "examples" / "fourbar" / "fourbar.toml").read_text()
    assert "on = []  #" in text  # the one line that switches rigid / flexible
    path = tmp_path / "fourbar.toml"
    path.write_text(text.replace("on = []  #", f"on = {on}  #").replace('t_end = "3 s"', f't_end = "{t_end}"'))
    return scenes.load(path)


def test_fourbar_scene_rigid_by_default_follows_freudenstein(tmp_path):
    scene = _fourbar_scene(tmp_path, "[]", "3 s")
    dae = scene.compile()
    from bondflow.solver import solve

    res = solve(dae, 3.0, rtol=1e-7, atol=1e-9)
    assert res.success, res.message
    t4, _ = freudenstein(res["crank.body.theta"])
    wrap = lambda a: np.angle(np.exp(1j * a))  # noqa: E731
    assert np.abs(wrap(res["follower.body.theta"] - t4)).max() < 1e-5  # rad


def test_fourbar_scene_one_line_makes_it_flexible(tmp_path):
    rigid = _fourbar_scene(tmp_path, "[]", "1 s").run()
    flexible = _fourbar_scene(tmp_path, '["flexible"]', "1 s").run()
    assert rigid.status == flexible.status == "success"
    W_r, W_f = rigid["drive.W"][-1], flexible["drive.W"][-1]
    assert W_r > 0
    # the same mechanism: the work differs only by the beams' rotary inertia (rho I L, 3 % of the
    # crank's J; measured 2 % at 0.5 s, 0.1 % at 3 s) and their small deformation
    assert abs(W_f - W_r) < 3e-2 * W_r
