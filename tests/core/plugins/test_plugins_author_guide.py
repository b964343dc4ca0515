"""docs/plugin-authors.md: the thermal plugin is extracted from the page and used.

Fast (default run): the module text is imported and registered in process, its pyproject's entry points
are checked against what it registers, the kit checks it, and the guide's scene is run and compared with
the analytic cooling curve. Slow (``-m slow``, ~40 s: setuptools is fetched into pip's isolated build
environment): the same files are pip-installed into the session venv, the guide's contract test file
runs there with pytest, and the scene runs through ``bondflow run`` with only that plugin imported.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

GUIDE = Path(__file__).resolve().parents[3] / "docs" / "plugin-authors.md"
FILE_BLOCK = re.compile(r"```\w+\n# file: (\S+)\n(.*?)```", re.S)


def guide_files() -> dict[str, str]:
    return {name: body for name, body in FILE_BLOCK.findall(GUIDE.read_text())}


def test_the_guide_plugin_is_under_50_lines():
    files = guide_files()
    plugin = [f for f in files if f.startswith("bondflow-thermal/") and not Path(f).name.startswith("test_")]
    assert sorted(plugin) == ["bondflow-thermal/bondflow_thermal.py", "bondflow-thermal/pyproject.toml"]
    assert sum(len(files[f].splitlines()) for f in plugin) < 50


@pytest.fixture
def guide_in_process(tmp_path, make_plugin):
    import importlib.util

    for name, body in guide_files().items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(body)
    spec = importlib.util.spec_from_file_location("bondflow_thermal", tmp_path / "bondflow-thermal/bondflow_thermal.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    import bondflow.plugins as plugins

    plugins.register_plugin(module, "thermal", "0.1.0", "bondflow-thermal")
    yield tmp_path, module
    plugins.unregister_plugin("thermal")


def test_guide_plugin_in_process_contract_and_entry_points(guide_in_process):
    import tomllib

    from bondflow.testing import check_plugin

    root, module = guide_in_process
    meta = tomllib.loads((root / "bondflow-thermal/pyproject.toml").read_text())
    eps = meta["project"]["entry-points"]
    assert eps["bondflow"] == {"thermal": "bondflow_thermal"}
    assert set(eps["bondflow.components"]) == {"HeatCapacity", "HeatConductance"}
    assert set(eps["bondflow.components"].values()) == {"bondflow_thermal"}
    report = check_plugin("thermal", domain="thermal")
    assert report.components() == ["HeatCapacity", "HeatConductance"]
    assert report.status("HeatCapacity", "energy") == {"ok"}
    assert report.status("HeatConductance", "energy") == {"ok"}


def test_guide_scene_in_process_matches_the_analytic_solution(guide_in_process):
    from bondflow import scenes

    root, _ = guide_in_process
    res = scenes.load(root / "cup.toml").run()
    assert res.status == "success"
    exact = 293.15 + 60.0 * np.exp(-res.t / 400.0)  # tau = c/G = 800/2 s
    assert np.max(np.abs(res["cup.port.e"] - exact)) < 1e-4
    assert res.t[-1] == pytest.approx(400.0)
    # the heat flow into the wall at a is G (T - T_room), carried as entropy flow Q/T
    T = res["cup.port.e"]
    assert np.allclose(res["wall.a.f"], 2.0 * (T - 293.15) / T, rtol=1e-5, atol=1e-9)


@pytest.fixture(scope="module")
def installed_guide(plugin_venv, tmp_path_factory):
    root = tmp_path_factory.mktemp("guide")
    for name, body in guide_files().items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(body)
    r = subprocess.run([plugin_venv.python, "-m", "pip", "install", "--no-deps", "-q",
                        str(root / "bondflow-thermal")], capture_output=True, text=True, env=plugin_venv.env())
    assert r.returncode == 0, f"pip install of the guide's plugin failed:\n{r.stdout}\n{r.stderr}"
    return root


@pytest.fixture(scope="module")
def guide_run(plugin_venv, installed_guide):
    """One process: run the guide's scene (Python API and CLI), then the guide's contract test."""
    return plugin_venv.run_py(f"""
        import json, os, sys, contextlib, io
        os.chdir({str(installed_guide)!r})
        from bondflow import scenes
        from bondflow.cli import main
        res = scenes.load("cup.toml").run()
        T = [float(x) for x in res["cup.port.e"]]
        t = [float(x) for x in res.t]
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = main(["run", "cup.toml", "--out", "out/cup"])
            show = main(["plugins", "show", "HeatCapacity"])
        plugins = sorted(m for m in sys.modules if m.startswith("bondflow_"))
        import pytest
        with contextlib.redirect_stdout(io.StringIO()) as pt:
            contract = int(pytest.main(["-q", "-p", "no:cacheprovider", "bondflow-thermal/test_thermal_contract.py"]))
        print(json.dumps(dict(t=t, T=T, status=res.status, code=code, show=show, text=buf.getvalue(),
                              files=sorted(os.listdir("out/cup")), plugins=plugins, contract=contract,
                              contract_out=pt.getvalue())))
    """)


@pytest.mark.slow
def test_guide_plugin_pip_installed_contract_test_passes(guide_run):
    assert guide_run["contract"] == 0, guide_run["contract_out"]
    assert "1 passed" in guide_run["contract_out"]


@pytest.mark.slow
def test_guide_plugin_pip_installed_scene_matches_the_analytic_solution(guide_run):
    out = guide_run
    assert out["status"] == "success"
    for t, T in zip(out["t"], out["T"]):
        exact = 293.15 + 60.0 * math.exp(-t / 400.0)
        assert T == pytest.approx(exact, abs=1e-4), t
    assert out["t"][-1] == pytest.approx(400.0)
    assert out["T"][-1] == pytest.approx(293.15 + 60 / math.e, abs=1e-4)  # 42.07 degC
    assert out["code"] == 0 and out["show"] == 0 and "T0 exp(S/c)" in out["text"]
    assert any(f.endswith(".csv") for f in out["files"])
    # the scene used the thermal plugin and the core only: none of the other installed plugins
    assert out["plugins"] == ["bondflow_thermal"]
