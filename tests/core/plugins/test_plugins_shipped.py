"""The shipped plugins' metadata, read from the tree: the entry-point layout of the brief, and no
component name declared by two distributions (the clash the manager would report at run time)."""

from __future__ import annotations

import tomllib
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def projects() -> dict[str, dict]:
    out = {"<core>": tomllib.loads((ROOT / "pyproject.toml").read_text())}
    for f in sorted(ROOT.glob("plugins/*/pyproject.toml")):
        out[f.parent.name] = tomllib.loads(f.read_text())
    return out


def test_each_shipped_plugin_declares_its_module_components_and_ranges():
    from bondflow.plugins import load_target

    for name, meta in projects().items():
        if name == "<core>":
            assert "entry-points" not in meta["project"]  # the core's names are bondflow.builtins.ENTRY_POINTS
            continue
        eps = meta["project"].get("entry-points", {})
        assert meta["project"]["name"] == f"bondflow-{name}"
        assert eps.get("bondflow") == {name: f"bondflow_{name}.plugin"}, name
        comps = eps.get("bondflow.components", {})
        assert comps, f"bondflow-{name} declares no component names in 'bondflow.components'"
        for comp, target in comps.items():  # each names the class it loads
            module, _, cls = target.partition(":")
            assert module.startswith(f"bondflow_{name}.") and cls, (name, comp, target)
            assert isinstance(load_target(target), type), target
        # a version range on the core (and on any shipped plugin it needs)
        deps = [d for d in meta["project"]["dependencies"] if d.startswith("bondflow")]
        assert deps and all(">=" in d and "<" in d for d in deps), (name, deps)
        assert load_target(f"bondflow_{name}.plugin:API") == ">=1.0,<2"


def test_no_component_name_is_declared_twice():
    owners: dict[str, list[str]] = defaultdict(list)
    for name, meta in projects().items():
        for comp in meta["project"].get("entry-points", {}).get("bondflow.components", {}):
            owners[comp].append(name)
    clashes = {c: o for c, o in owners.items() if len(o) > 1}
    assert not clashes, f"component names declared by more than one distribution: {clashes}"
