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
                      pint="pint" in sys.modules, sympy="sympy" in sys.modules)))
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


COOLING = """
[components]
cup = { type = "HeatCapacity", c = "800 J/K", T0 = "353.15 K" }
wall = { type = "ThermalConductance", G = "2 W/K" }
room = { type = "TemperatureSource", T = "293.15 K" }
[connections.nodes]
inside = ["cup.port", "wall.a"]
outside = ["wall.b", "room.port"]
[simulation]
t_end = "400 s"
[outputs]
record = ["cup.port.e"]
"""


def test_a_plugin_that_imports_sympy_where_it_writes_equations_runs_without_it(tmp_path):
    """bondflow-thermal imports sympy inside its equations (the guide's advice): a cached run of a scene
    of its components imports no sympy; pint comes only for a value bondflow.si leaves to it."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("BONDFLOW_")}
    env["BONDFLOW_CACHE_DIR"] = str(tmp_path / "cache")
    # (a plural, "watts", is a name bondflow.si leaves to pint)
    for text, uses_pint in ((COOLING, False), (COOLING.replace('"2 W/K"', '"2 watts/kelvin"'), True)):
        (tmp_path / "cup.toml").write_text(text)
        code = CODE.format(scene=str(tmp_path / "cup.toml"), out=str(tmp_path / "out"))
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
            assert r.returncode == 0, r.stderr
        out = json.loads(r.stdout.strip().splitlines()[-1])
        assert out["code"] == 0
        assert out["plugins"] == ["bondflow_thermal"] and out["sympy"] is False
        assert out["pint"] is uses_pint
