"""A cached run of a plugin scene imports the plugins it uses and no other (a fresh interpreter)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

CODE = """
import contextlib, io, json, sys
from bondflow.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(["run", {scene!r}, "--no-plot", "-q", "--out", {out!r}])
print(json.dumps(dict(code=code, plugins=sorted(m for m in sys.modules if m.startswith("bondflow_") and "." not in m),
                      pint="pint" in sys.modules)))
"""


def test_a_cached_plugin_run_imports_only_its_plugins(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("BONDFLOW_")}
    env["BONDFLOW_CACHE_DIR"] = str(tmp_path / "cache")
    code = CODE.format(scene=str(ROOT / "plugins" / "thermal" / "examples" / "resistor_heating.toml"),
                       out=str(tmp_path / "out"))
    for _ in range(2):  # the first derives the kernels
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["code"] == 0
    assert out["plugins"] == ["bondflow_electrical", "bondflow_thermal"]  # not mechanical, hydraulic, joint, beam
    assert out["pint"] is False  # its values (12 V, 6 ohm, 50 J/K, ...) and output units read without pint
