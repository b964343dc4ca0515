"""``bondflow new-plugin NAME``: write a working plugin distribution to start from.

The distribution ``bondflow-NAME`` (module ``bondflow_NAME``) has a pyproject with its entry points (the
plugin module, and the one component naming its class) and the range of the plugin API and of the core it
is written for; a plugin module whose hook declares that range; one component, a linear resistance
between two ports of one domain built on :class:`bondflow.interfaces.TwoPort`, with a bound, energy
bookkeeping and the core's ``thermal`` effect; a test that runs the contract kit on the installed plugin
and checks the entry points; a README. ``pip install -e bondflow-NAME`` and ``pytest bondflow-NAME``
pass as written (a test of bondflow does exactly that).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def add_parser(subparsers: Any) -> None:
    p = subparsers.add_parser("new-plugin", help="write a working plugin distribution bondflow-NAME to start from",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("name", help="the plugin's short name: lower case letters, digits and '_' (e.g. 'acoustics')")
    p.add_argument("--dir", default=".", help="where to write bondflow-NAME/ (default: the current directory)")
    p.add_argument("--domain", default="electrical",
                   help="the domain of the example component's ports (a scalar domain: electrical, translational, "
                        "rotational, hydraulic, thermal, ...; default electrical)")
    p.add_argument("--force", action="store_true", help="write into an existing bondflow-NAME/ folder")
    p.set_defaults(func=run_new_plugin)


def _camel(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_") if part)


def _version_range(version: str) -> str:
    """``>=MAJOR.MINOR,<next``: the releases of this core's series (minor versions below 1.0)."""
    major, minor = (int(x) for x in version.split(".")[:2])
    upper = f"{major}.{minor + 1}" if major == 0 else f"{major + 1}"
    return f">={major}.{minor},<{upper}"


def files(name: str, domain: str = "electrical") -> dict[str, str]:
    """The files of the plugin ``name`` (relative path -> text) for a component on ``domain``."""
    from .. import API_VERSION, __version__
    from ..ports import get_domain

    d = get_domain(domain)
    if d.size != 1:
        raise ValueError(f"domain {domain!r} has {d.size} effort/flow pairs; the example needs a scalar domain")
    dist, module, cls = f"bondflow-{name.replace('_', '-')}", f"bondflow_{name}", f"{_camel(name)}Resistance"
    api = f">={API_VERSION.split('.')[0]}.0,<{int(API_VERSION.split('.')[0]) + 1}"
    core = _version_range(__version__)
    # the law reads the across variable against the through variable: e/f at a "0" node (a voltage over a
    # current), f/e at a "1" node (a velocity over a force, in mechanics)
    across, through = ("e", "f") if d.node == "0" else ("f", "e")
    unit = f"{{a.{across}}}/{{a.{through}}}"
    return {
        "pyproject.toml": f'''[build-system]
requires = ["setuptools>=64"]
build-backend = "setuptools.build_meta"

[project]
name = "{dist}"
version = "0.1.0"
description = "A bondflow plugin: {name}"
readme = "README.md"
requires-python = ">=3.11"
# the core this plugin is written for (its plugin API range is declared in the hook, plugin.py)
dependencies = ["bondflow{core}"]

[project.optional-dependencies]
test = ["pytest>=7"]

[project.entry-points.bondflow]
{name} = "{module}.plugin"

# one entry point per component, naming the class it loads (bondflow lists them without importing)
[project.entry-points."bondflow.components"]
{cls} = "{module}.components:{cls}"

[tool.setuptools.packages.find]
where = ["src"]
''',
        f"src/{module}/__init__.py": f'''"""{dist}: a bondflow plugin."""

from .components import {cls}

__all__ = ["{cls}"]
''',
        f"src/{module}/plugin.py": (
            f'''"""The plugin module of {dist} (entry point ``bondflow: {name}``): its hook declares the range of the
plugin API (bondflow.API_VERSION) it is written for; its components are its entry points (pyproject.toml)."""

from bondflow.hookspecs import hookimpl


@hookimpl
def bondflow_register(register):
    register.api("{api}")
'''),
        f"src/{module}/components.py": f'''"""The components of {dist}."""

from bondflow import Param
from bondflow.effects import HEAT_PORT
from bondflow.interfaces import TwoPort, pin


class {cls}(TwoPort):
    """A linear resistance between two {domain} ports: across = R through.

    Ports: a, b ({domain}).
    Parameters: R [{unit}] = 1 (resistance, >= 0).
    States: none.
    Effects: thermal (a heat port ``heat``: the dissipated power leaves there as heat).
    Equations: what enters at a leaves at b (bondflow.interfaces.TwoPort); across = R through.
    """

    ports = (pin("a", "{domain}"), pin("b", "{domain}"))
    parameters = (Param("R", "{unit}", 1.0, "resistance", bounds=">=0"),)
    effects = {{"thermal": HEAT_PORT}}

    def law(self, s, across, through):
        return [across - s.R * through]

    def dissipation(self, s):
        return s.R * s.a.{through} ** 2
''',
        "tests/test_contract.py": f'''"""The contract kit on every component of {dist}, and its entry points."""

from pathlib import Path

from bondflow.testing import check_plugin, entry_point_problems

from {module} import components


def test_contract():
    report = check_plugin("{dist}")  # raises ContractError listing every failure
    for check in ("declarations", "balance", "jacobian", "energy", "dimensions", "docstring"):
        assert report.status("{cls}", check) == {{"ok"}}, check


def test_entry_points_name_every_component():
    assert entry_point_problems(Path(__file__).parents[1] / "pyproject.toml", [components]) == []
''',
        "README.md": f'''# {dist}

A [bondflow](https://example.invalid/bondflow) plugin. Written by `bondflow new-plugin {name}`.

```sh
pip install -e ".[test]"
pytest                        # the contract kit on every component, and the entry points
bondflow plugins show {cls} --format md
```

Add a component: write its class (ports, parameters with units and bounds, states, `equations`, and
`energy` / `dissipation` where they apply; a docstring with Ports, Parameters, States, Effects and
Equations), then one line under `[project.entry-points."bondflow.components"]` naming it, and
reinstall (`pip install -e .`) so that the entry point is in the metadata. See bondflow's
docs/plugin-authors.md.
''',
    }


def write(name: str, folder: str | Path = ".", domain: str = "electrical", force: bool = False) -> Path:
    """Write the plugin ``name`` into ``folder/bondflow-NAME`` (see the module doc); returns that folder.
    Raises ValueError for a name that is not a plain identifier, or a folder that exists (unless
    ``force``)."""
    if not NAME.match(name):
        raise ValueError(f"plugin name {name!r}: use lower case letters, digits and '_', starting with a letter "
                         f"(it becomes the module bondflow_{name} and the distribution bondflow-{name})")
    root = Path(folder) / f"bondflow-{name.replace('_', '-')}"
    if root.exists() and not force:
        raise ValueError(f"{root} exists; choose another name or folder, or give --force to write into it")
    for rel, text in files(name, domain).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def run_new_plugin(args: argparse.Namespace) -> int:
    try:
        root = write(args.name, args.dir, args.domain, args.force)
    except (ValueError, KeyError) as exc:
        print(f"error: bondflow new-plugin: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {root}/ (pyproject.toml, README.md, src/, tests/)")
    print(f"next:  pip install -e {root}[test]  &&  python -m pytest {root}")
    return 0
