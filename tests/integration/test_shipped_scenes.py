"""Every shipped scene passes ``bondflow check``, ``bondflow describe`` and ``bondflow run`` (issue 25: describe
failed on the source paper's three scenes, and no test ran it on every shipped scene).

The scenes are globbed (examples/ and plugins/*/examples/, at any depth), so a new example cannot slip past.
The default run simulates the first twentieth of each scene; the slow session runs each to its end.
Integration tests: they need the shipped plugins installed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes
from bondflow.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENES = sorted([*ROOT.glob("examples/**/*.toml"), *ROOT.glob("plugins/*/examples/**/*.toml")])
IDS = [str(p.relative_to(ROOT)) for p in SCENES]


def test_the_glob_finds_the_scenes_of_the_readme():
    assert len(SCENES) >= 16
    for name in ("examples/fourbar/fourbar.toml", "examples/rotating_beam/rotating_beam.toml",
                 "examples/rotating_beam/rotating_beam_7Nm.toml", "plugins/mechanical/examples/bouncing_ball.toml"):
        assert ROOT / name in SCENES


@pytest.mark.parametrize("path", SCENES, ids=IDS)
def test_check_and_describe(path, capsys):
    assert main(["check", str(path)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert out.startswith(f"ok: {path}: scene ")
    assert main(["describe", str(path)]) == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    n = scenes.load(path).compile().n
    assert "components (" in text and f"{n} unknowns, {n} equations" in text and "equations by component:" in text


def _run(path: Path, out: Path, t_end: float | None, capsys) -> np.lib.npyio.NpzFile:
    argv = ["run", str(path), "-o", str(out), "--no-plot", "-q"] + (["--t-end", repr(t_end)] if t_end else [])
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.err == "" and captured.out.startswith(("success: ", "stopped: "))
    data = np.load(out / f"{scenes.load(path).name}.npz")
    assert str(data["status"]) in ("success", "stopped")
    for name in data["names"]:
        assert np.isfinite(data[name]).all(), name
    return data


@pytest.mark.parametrize("path", SCENES, ids=IDS)
def test_run_the_first_twentieth(path, tmp_path, capsys):
    t_end = scenes.load(path).settings()["t_end"] / 20
    data = _run(path, tmp_path, t_end, capsys)
    if str(data["status"]) == "success":
        assert data["t"][-1] == pytest.approx(t_end, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENES, ids=IDS)
def test_run_to_the_end(path, tmp_path, capsys):
    data = _run(path, tmp_path, None, capsys)
    if str(data["status"]) == "success":
        assert data["t"][-1] == pytest.approx(scenes.load(path).settings()["t_end"], rel=1e-12)
