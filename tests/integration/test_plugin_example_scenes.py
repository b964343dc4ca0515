"""Every plugin example scene (plugins/*/examples/, examples/*/) passes ``bondflow check``.

Integration tests: they need the shipped plugins installed (the ``tests``/``all`` nox sessions and CI
install them; the ``core`` session leaves this folder out). A missing plugin is a failure here, not a skip.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import bondflow.scenes as scenes
from bondflow import plugins
from bondflow.cli import main

ROOT = Path(__file__).resolve().parents[2]
PLUGIN_EXAMPLES = sorted([*ROOT.glob("plugins/*/examples/*.toml"), *ROOT.glob("examples/*/*.toml")])


def _types(path: Path) -> set[str]:
    spec = scenes.load(path).spec
    models = set(spec.models)
    bodies = [spec, *spec.models.values()]
    return {c.type for b in bodies for c in b.components.values()} - models


@pytest.mark.parametrize("path", PLUGIN_EXAMPLES, ids=[str(p.relative_to(ROOT)) for p in PLUGIN_EXAMPLES])
def test_plugin_example_scenes_check(path, capsys):
    missing = sorted(t for t in _types(path) if t not in plugins.registry())
    assert not missing, f"the plugin providing {', '.join(missing)} is not installed"
    code = main(["check", str(path)])
    assert code == 0, capsys.readouterr().err
