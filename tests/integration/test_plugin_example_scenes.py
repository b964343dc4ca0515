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


def test_run_lists_the_first_events_by_name(tmp_path, capsys):
    """The bouncing ball (e = 0.8, dropped from 1 m): its first impact at sqrt(2 h / g) = 0.4516 s,
    named by the stop and what it detects."""
    code = main(["run", str(ROOT / "plugins/mechanical/examples/bouncing_ball.toml"), "-o", str(tmp_path), "--no-plot"])
    out = capsys.readouterr().out
    assert code == 0, out
    line = next(ln for ln in out.splitlines() if ln.startswith("events: "))
    assert line.startswith("events: stop: impact at 0.4516")
    assert "more (Results.events)" in line
