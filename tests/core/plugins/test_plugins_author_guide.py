"""docs/plugin-authors.md: the heatlab plugin and the snippets are extracted from the page and used.

Fast (default run): the module text is imported and registered in process with the classes its
pyproject's entry points name, the kit checks it (dimensions included), the guide's scene is run and
compared with the analytic cooling curve, the messages the page quotes are the ones bondflow gives, and
the cross-domain snippets work. Slow (``-m slow``, ~40 s: setuptools is fetched into pip's isolated build
environment): the same files are pip-installed into the session venv, the guide's contract test file
runs there with pytest, and the scene runs through ``bondflow run`` with only that plugin imported.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np

import bondflow
import pytest

GUIDE = Path(__file__).resolve().parents[3] / "docs" / "plugin-authors.md"
FILE_BLOCK = re.compile(r"```\w+\n# file: (\S+)\n(.*?)```", re.S)


def guide_files() -> dict[str, str]:
    return {name: body for name, body in FILE_BLOCK.findall(GUIDE.read_text())}


def test_the_guide_plugin_is_under_50_lines_as_it_says():
    files = guide_files()
    plugin = [f for f in files if f.startswith("bondflow-heatlab/") and not Path(f).name.startswith("test_")]
    assert sorted(plugin) == ["bondflow-heatlab/bondflow_heatlab.py", "bondflow-heatlab/pyproject.toml"]
    lines = sum(len(files[f].splitlines()) for f in plugin)
    assert lines < 50
    assert f"Two files make the distribution, {lines} lines together" in GUIDE.read_text()


def load_module(path: Path, name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def guide_in_process(tmp_path, make_plugin):
    import tomllib

    for name, body in guide_files().items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(body)
    module = load_module(tmp_path / "bondflow-heatlab/bondflow_heatlab.py", "bondflow_heatlab")
    import bondflow.plugins as plugins

    eps = tomllib.loads((tmp_path / "bondflow-heatlab/pyproject.toml").read_text())["project"]["entry-points"]
    classes = {n: getattr(module, target.split(":")[1]) for n, target in eps["bondflow.components"].items()}
    plugins.register_plugin(module, "heatlab", "0.1.0", "bondflow-heatlab", components=classes)
    yield tmp_path, module
    plugins.unregister_plugin("heatlab")


def test_guide_plugin_in_process_contract_and_entry_points(guide_in_process):
    import tomllib

    from bondflow.testing import check_plugin

    root, module = guide_in_process
    meta = tomllib.loads((root / "bondflow-heatlab/pyproject.toml").read_text())
    eps = meta["project"]["entry-points"]
    assert eps["bondflow"] == {"heatlab": "bondflow_heatlab"}
    assert eps["bondflow.components"] == {"ThermalMass": "bondflow_heatlab:ThermalMass", "Wall": "bondflow_heatlab:Wall"}
    assert meta["project"]["dependencies"] == ["bondflow>=0.1,<0.2"]
    report = check_plugin("heatlab", domain="thermal")  # the short name: one distribution claims it
    assert report.components() == ["ThermalMass", "Wall"]
    for name in ("ThermalMass", "Wall"):
        assert report.status(name, "energy") == {"ok"} and report.status(name, "dimensions") == {"ok"}
    assert report.status("plugin bondflow-heatlab 0.1.0", "load") == {"ok"}
    assert report.ok
    # the guide's own contract test passes as written
    contract = load_module(root / "bondflow-heatlab/test_heatlab_contract.py", "test_heatlab_contract")
    contract.test_contract()


def test_the_messages_the_guide_quotes_are_bondflows(guide_in_process):
    from bondflow import scenes
    from bondflow.testing import check_components

    root, module = guide_in_process
    text = " ".join(GUIDE.read_text().split())
    cup = (root / "cup.toml").read_text().replace('c = "800 J/K"', 'c = "-800 J/K"')
    with pytest.raises(scenes.SceneError) as err:
        scenes.loads(cup, file="cup.toml").compile()
    assert f"(`error: {err.value}`)" in text.replace("( ", "(")

    class WallPerMetre(module.Wall):  # the declaration the dimension check catches: W/m for a conductance
        __doc__ = module.Wall.__doc__
        parameters = (module.Param("G", "W/m", 10.0, "thermal conductance", bounds=">=0"),)

    found = check_components([WallPerMetre], domain="thermal", raise_on_failure=False)
    (failure,) = found.failures
    assert failure.check == "dimensions"
    quoted = text.split("A conductance declared in W/m fails with the equation and both dimensions, each also "
                        "as a unit: `")[1].split("`")[0]
    head, tail = quoted.split(" ... ")
    assert failure.message.startswith(head) and failure.message.endswith(tail), failure.message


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
                        str(root / "bondflow-heatlab")], capture_output=True, text=True, env=plugin_venv.env())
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
            show = main(["plugins", "show", "ThermalMass"])
            listing = main(["plugins"])
        plugins = sorted(m for m in sys.modules if m.startswith("bondflow_"))
        import pytest
        with contextlib.redirect_stdout(io.StringIO()) as pt:
            contract = int(pytest.main(["-q", "-p", "no:cacheprovider", "bondflow-heatlab/test_heatlab_contract.py"]))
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
    assert "bondflow-heatlab 0.1.0  plugin 'heatlab' (bondflow_heatlab)" in out["text"]  # (the listing)
    assert any(f.endswith(".csv") for f in out["files"])
    # the scene used the heatlab plugin and the core only: none of the other installed plugins
    assert out["plugins"] == ["bondflow_heatlab"]


def test_the_cross_domain_snippets(tmp_path, make_plugin):
    """The guide's two ways to take the heat port: listed by the component's own plugin (Brake), and
    offered by another plugin for components it does not own (FLUIDS_HEAT, by a predicate)."""
    import sys
    import types

    from bondflow import Model, Param, Power
    from bondflow.elements import SE, SF
    from bondflow.testing import check_components

    for name, body in guide_files().items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(body)
    Brake = load_module(tmp_path / "snippets/offer_heat_port.py", "offer_heat_port").Brake
    report = check_components([Brake])
    assert report.status("Brake[thermal]", "energy") == {"ok"} and report.status("Brake[thermal]", "dimensions") == {"ok"}
    # compiled: 2 rad/s across d = 1 N*m*s/rad dissipates 4 W, all of it through the heat port
    m = Model("brake")
    m.add("brake", Brake(effects=["thermal"]))
    m.add("drive", SF(F=2.0, domain="rotational"))
    m.add("hold", SF(F=0.0, domain="rotational"))
    m.add("bath", SE(E=300.0, domain="thermal"))
    m.connect(m.drive.port, m.brake.b)
    m.connect(m.hold.port, m.brake.a)
    m.connect(m.bath.port, m.brake.heat)
    dae = m.compile()
    y, _, _ = dae.initial_values()
    value = {n: y[dae.lookup(n)[0]] * dae.lookup(n)[1] for n in ("brake.heat.e", "brake.heat.f")}
    assert value["brake.heat.e"] * value["brake.heat.f"] == pytest.approx(-4.0, rel=1e-12)  # W, out as heat

    # another plugin offers the heat port to a (made-up) library's dissipative components
    fluids = types.ModuleType("bondflow_fluids.valves")
    sys.modules["bondflow_fluids.valves"] = fluids
    try:
        class Throttle(bondflow.Component):
            __doc__ = Brake.__doc__
            __module__ = "bondflow_fluids.valves"
            ports = (Power("a", "hydraulic"), Power("b", "hydraulic"))
            parameters = (Param("R", "Pa*s/m**3", 1e9, "resistance", bounds=">=0"),)

            def equations(self, s):
                return [s.a.f + s.b.f, s.a.e - s.b.e - s.R * s.a.f]

            def dissipation(self, s):
                return s.R * s.a.f ** 2

        assert "thermal" not in Throttle.offered_effects()
        snippet = load_module(tmp_path / "snippets/heat_for_others.py", "heat_for_others")
        make_plugin("fluids-heat", snippet.bondflow_register)
        assert "thermal" in Throttle.offered_effects()
        assert [p.name for p in Throttle(effects=["thermal"]).port_specs()] == ["a", "b", "heat"]
        found = check_components([Throttle], domain="hydraulic")
        assert found.status("Throttle[thermal]", "energy") == {"ok"}
        bondflow.plugins.unregister_plugin("fluids-heat")
        assert "thermal" not in Throttle.offered_effects()  # it applies while its plugin is there
    finally:
        del sys.modules["bondflow_fluids.valves"]
