"""The example scripts beside the scenes write their files where they are told, never into the source tree
(issue 25: examples/rotating_beam/run.py wrote its PNG next to itself)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_rotating_beam_script_writes_its_plot_to_the_directory_given(tmp_path):
    pytest.importorskip("matplotlib", reason="the optional `plot` extra is not installed")
    script = ROOT / "examples" / "rotating_beam" / "run.py"
    before = set(script.parent.iterdir())
    env = dict(os.environ)
    proc = subprocess.run([sys.executable, str(script), "1", "0.02", str(tmp_path / "plots")], cwd=tmp_path,
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    png = tmp_path / "plots" / "rotating_beam_1.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {png}" in proc.stdout
    assert set(script.parent.iterdir()) == before          # nothing new beside the script
