"""One version source: ``bondflow.__version__``, which the core's metadata reads; every shipped
distribution of this tree has that version and accepts it in its dependency on bondflow."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

import bondflow
from bondflow.versions import version_satisfies

ROOT = Path(__file__).parents[2]
#: the plugins and any other distribution beside the core (a folder of the root with a pyproject.toml)
DISTRIBUTIONS = sorted({p.parent for p in [*ROOT.glob("plugins/*/pyproject.toml"), *ROOT.glob("*/pyproject.toml")]}
                       - {ROOT})


def test_the_core_reads_its_version_from_the_package():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" in meta["project"]["dynamic"] and "version" not in meta["project"]
    assert meta["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "bondflow.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", bondflow.__version__)


@pytest.mark.parametrize("folder", DISTRIBUTIONS, ids=lambda p: p.name)
def test_every_distribution_has_the_core_version_and_accepts_it(folder):
    project = tomllib.loads((folder / "pyproject.toml").read_text())["project"]
    assert project["version"] == bondflow.__version__, f"{project['name']}: version {project['version']}"
    pins = [d for d in project["dependencies"] if re.match(r"bondflow\s*[<>=!~]", d)]
    assert pins, f"{project['name']} does not depend on bondflow"
    spec = pins[0].removeprefix("bondflow").strip()
    assert version_satisfies(bondflow.__version__, spec), f"{project['name']}: {pins[0]}"
    for init in folder.glob("src/*/__init__.py"):
        m = re.search(r'^__version__ = "([^"]+)"', init.read_text(), re.M)
        assert m is None or m.group(1) == bondflow.__version__, f"{init}: __version__ {m.group(1)}"
