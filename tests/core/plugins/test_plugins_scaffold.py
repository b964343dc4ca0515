"""``bondflow new-plugin``: what it writes passes the contract kit for each kind of domain (fast), and the
distribution round-trips: pip install -e into a fresh venv, then its own test passes there (slow: pip
fetches setuptools into its isolated build environment, ~20 s)."""

from __future__ import annotations

import importlib
import subprocess
import sys
import tomllib

import pytest

import bondflow
from bondflow.cli import main
from bondflow.cli.scaffold_commands import write
from bondflow.testing import check_components


@pytest.mark.parametrize("domain, unit", [("electrical", "{a.e}/{a.f}"), ("translational", "{a.f}/{a.e}"),
                                          ("thermal", "{a.e}/{a.f}")])
def test_the_written_component_passes_every_check(tmp_path, monkeypatch, domain, unit):
    name = f"scaf_{domain}"
    root = write(name, tmp_path, domain)
    meta = tomllib.loads((root / "pyproject.toml").read_text())
    cls = f"Scaf{domain.capitalize()}Resistance"
    assert meta["project"]["name"] == f"bondflow-scaf-{domain}"
    assert meta["project"]["entry-points"] == {
        "bondflow": {name: f"bondflow_{name}.plugin"},
        "bondflow.components": {cls: f"bondflow_{name}.components:{cls}"}}
    assert meta["project"]["dependencies"] == ["bondflow>=0.1,<0.2"]
    assert sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()) == [
        "README.md", "pyproject.toml", f"src/bondflow_{name}/__init__.py", f"src/bondflow_{name}/components.py",
        f"src/bondflow_{name}/plugin.py", "tests/test_contract.py"]
    monkeypatch.syspath_prepend(str(root / "src"))
    module = importlib.import_module(f"bondflow_{name}.components")
    component = getattr(module, cls)
    assert component.parameters[0].unit == unit
    report = check_components([component], domain=domain)  # raises on any failure
    for check in ("declarations", "balance", "jacobian", "energy", "dimensions", "docstring"):
        assert report.status(cls, check) == {"ok"}, check
    assert report.status(f"{cls}[thermal]", "energy") == {"ok"}
    plugin = importlib.import_module(f"bondflow_{name}.plugin")
    calls = []
    plugin.bondflow_register(type("R", (), {"api": lambda self, spec: calls.append(spec)})())
    assert calls == [">=1.0,<2"] and bondflow.plugins.version_satisfies(bondflow.API_VERSION, calls[0])
    for mod in [m for m in sys.modules if m.startswith(f"bondflow_{name}")]:
        del sys.modules[mod]


def test_the_command_refuses_a_bad_name_and_an_existing_folder(tmp_path, capsys):
    assert main(["new-plugin", "Heat-Lab", "--dir", str(tmp_path)]) == 2
    assert "plugin name 'Heat-Lab': use lower case letters" in capsys.readouterr().err
    assert main(["new-plugin", "heatlab", "--dir", str(tmp_path)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert main(["new-plugin", "heatlab", "--dir", str(tmp_path)]) == 2
    assert "exists; choose another name or folder, or give --force" in capsys.readouterr().err
    assert main(["new-plugin", "heatlab", "--dir", str(tmp_path), "--force"]) == 0
    assert main(["new-plugin", "plane", "--dir", str(tmp_path), "--domain", "planar"]) == 2
    assert "needs a scalar domain" in capsys.readouterr().err


@pytest.mark.slow
def test_new_plugin_round_trips_through_pip_and_its_own_test(tmp_path):
    from .installed import Venv

    assert main(["new-plugin", "coolant", "--dir", str(tmp_path)]) == 0
    root = tmp_path / "bondflow-coolant"
    venv = Venv(tmp_path / "venv")
    r = subprocess.run([venv.python, "-m", "pip", "install", "--no-deps", "-q", "-e", str(root)],
                       capture_output=True, text=True, env=venv.env(), timeout=600)
    assert r.returncode == 0, f"pip install -e of the scaffold failed:\n{r.stdout}\n{r.stderr}"
    r = subprocess.run([venv.python, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(root)],
                       capture_output=True, text=True, env=venv.env(), cwd=root, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 passed" in r.stdout
    shown = venv.run_cli("plugins", "show", "CoolantResistance", "--format", "md")
    assert shown.returncode == 0 and "| `R` | {a.e}/{a.f} (ohm in electrical) | 1.0 | R >= 0 |" in shown.stdout
