"""SIGTERM and Ctrl-C stop a sweep with every finished member kept; the same command resumes it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
MOTOR = ROOT / "examples" / "dc_motor.toml"


@pytest.mark.parametrize("signame, code", [("SIGTERM", 143), pytest.param("SIGINT", 130, marks=pytest.mark.slow)])
def test_a_signal_stops_the_sweep_keeping_finished_members_and_a_rerun_resumes(tmp_path, signame, code):
    out = tmp_path / "sw"
    # 40 members of ~25 ms each (rtol 1e-9) on two worker processes
    argv = [sys.executable, "-m", "bondflow.cli", "sweep", str(MOTOR), "--vary", "Ra.R=0.5 ohm .. 3 ohm, 40",
            "--set", "J.I=0.002", "--summary", "w=final(J.port.f)", "--batch", "off", "--workers", "2",
            "-o", str(out), "--no-plot", "--no-progress"]
    scene_text = MOTOR.read_text().replace("points = 1001", "points = 1001\nrtol = 1e-9\natol = 1e-12")
    scene = tmp_path / "dc_motor.toml"
    scene.write_text(scene_text)
    argv[4] = str(scene)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "core")}
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 120
    while time.time() < deadline:
        if (out / "members").is_dir() and len(list((out / "members").iterdir())) >= 4:
            break
        time.sleep(0.02)
    proc.send_signal(getattr(signal, signame))
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "members finished and kept" in stderr, stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "interrupted" and manifest["complete"]
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    done = [r for r in rows if ",success," in r]
    assert len(rows) == 40 and 4 <= len(done) < 40 and all(",success," in r or ",not run," in r for r in rows)
    kept = [d for d in (out / "members").iterdir() if json.loads((d / "manifest.json").read_text())["complete"]]
    assert len(kept) >= len(done)
    # the same command again: the finished members are skipped, the rest run
    again = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"; {len(kept)} resumed" in again.stdout
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    assert len(rows) == 40 and all(",success," in r for r in rows)
