"""Only the plugins that provide a scene's components are imported (checked through sys.modules in a
fresh interpreter, with a throwaway plugin distribution on the path)."""

from __future__ import annotations

import json
import subprocess
import textwrap

from .conftest import PY, RC, subprocess_env

PLUGIN = '''
import pathlib, os
pathlib.Path(os.environ["FAKEPLUG_MARKER"]).write_text("imported")
import bondflow
from bondflow.hookspecs import hookimpl


class Heater(bondflow.Component):
    """A heat source. Ports: port (thermal). Parameters: P [W], delivered. Equations: e f + P = 0."""

    ports = (bondflow.Power("port", "thermal"),)
    parameters = (bondflow.Param("P", "W", 1.0),)

    def equations(self, s):
        return [s.port.f * s.port.e + s.P]


@hookimpl
def bondflow_register(register):
    register.component(Heater)
'''


def make_dist(root):
    pkg = root / "bondflow_fakeplug"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(PLUGIN)
    info = root / "bondflow_fakeplug-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: bondflow-fakeplug\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[bondflow]\nfakeplug = bondflow_fakeplug\n\n"
                                           "[bondflow.components]\nHeater = bondflow_fakeplug\n")


SCRIPT = textwrap.dedent('''
    import json, sys
    import bondflow.scenes as scenes
    from bondflow import plugins
    scene = scenes.load(sys.argv[1])
    scene.compile()
    listed = sorted(plugins.registry())
    print(json.dumps({"imported": "bondflow_fakeplug" in sys.modules, "listed": "Heater" in listed,
                      "plugin_modules": sorted(m for m in sys.modules if m.startswith("bondflow_")),
                      "loaded": sorted(p.label for p in plugins.loaded_plugins())}))
''')


def run(tmp_path, scene_text):
    scene = tmp_path / "scene.toml"
    scene.write_text(scene_text)
    env = subprocess_env()
    env["PYTHONPATH"] = f"{tmp_path}:{env['PYTHONPATH']}"
    env["FAKEPLUG_MARKER"] = str(tmp_path / "marker")
    env.pop("BONDFLOW_PLUGINS", None)
    env.pop("BONDFLOW_BLOCK_PLUGINS", None)
    proc = subprocess.run([PY, "-c", SCRIPT, str(scene)], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_unused_plugin_is_never_imported(tmp_path):
    make_dist(tmp_path)
    out = run(tmp_path, RC)
    assert out["listed"] is True          # discovered from its metadata ...
    assert out["imported"] is False       # ... but never imported
    assert not (tmp_path / "marker").exists()
    assert not any("fakeplug" in x for x in out["loaded"])
    assert out["plugin_modules"] == []     # nor any other installed plugin (e.g. bondflow_electrical)


def test_used_plugin_is_imported(tmp_path):
    make_dist(tmp_path)
    text = """
[components]
h = { type = "Heater", P = "5 W" }
t = { type = "SE", E = "300 K" }

[connections]
bonds = ["h.port -> t.port"]
"""
    out = run(tmp_path, text)
    assert out["imported"] is True
    assert "bondflow-fakeplug 0.1" in out["loaded"]
