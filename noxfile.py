"""The test matrix.

Every session installs the core from this tree and, since the tests and benchmarks take their problems from
it, the test set (``bondflow-testset``, ``testset/``: the published DAE test problems; not a plugin).

- ``tests``: everything (core, test set and all plugins) on every Python 3.11+ found.
- ``core``: the core with the test set, no plugin installed: ``tests/`` except ``tests/integration/`` (the
  home of tests that need shipped plugins).
- ``testset``: the test set with the core, no plugin installed, running its own tests (``testset/tests``).
- ``plugin-<name>``: one shipped plugin alone with the core (plus what it and its tests depend on from this
  tree: shipped plugins, the test set), running its tests.
- ``all``: the core with the test set and every plugin, all tests, on the default Python.
- ``slow``: the long cases (``-m slow``), everything installed.
- ``lint``: ruff over the whole tree (its configuration is in pyproject.toml; `.ci/run` runs it too).
- ``bench``: the benchmarks (peer solvers as optional extras), everything installed; writes docs/benchmarks.md.
- ``portability``: everything installed, the core and solver tests (``tests/`` except
  ``tests/integration/``) four times, under the OpenBLAS settings that change the machine's
  arithmetic or threading: ``OPENBLAS_CORETYPE=Haswell`` (AVX2 kernels), ``OPENBLAS_CORETYPE=Prescott``
  (SSE3 kernels, as on an old or a virtual CPU), ``OPENBLAS_NUM_THREADS`` unset (OpenBLAS's default:
  a thread per core) and ``OPENBLAS_NUM_THREADS=1``. A test that holds on one and not another
  compares bits where it should state a tolerance. The other variables come from the caller's
  environment.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import nox

ROOT = Path(__file__).parent
PYTHONS = ["3.11", "3.12", "3.13"]
PLUGINS = sorted(p.parent.name for p in (ROOT / "plugins").glob("*/pyproject.toml"))
#: the distributions of this tree other than the core (on no package index): name -> folder
LOCAL = {**{f"bondflow-{p}": f"plugins/{p}" for p in PLUGINS}, "bondflow-testset": "testset"}
nox.options.sessions = ["tests"]
nox.options.error_on_missing_interpreters = False


def local_dependencies(folder: str, extras: tuple[str, ...] = ()) -> list[str]:
    """The folders of the distributions of this tree (:data:`LOCAL`) that the one in ``folder`` (e.g.
    ``plugins/hydraulic``) depends on, recursively, with those of its optional ``extras`` (e.g. "test": the
    hydraulic tests drive mechanical loads, the electrical ones compare with the test set): installed from the
    tree, since they are not on a package index."""
    meta = tomllib.loads((ROOT / folder / "pyproject.toml").read_text())
    project = meta.get("project", {})
    deps = [*project.get("dependencies", []),
            *(d for e in extras for d in project.get("optional-dependencies", {}).get(e, []))]
    out: list[str] = []
    for dep in deps:
        dist = re.split(r"[<>=!~;\[ (]", dep, maxsplit=1)[0].strip().lower().replace("_", "-")
        sub = LOCAL.get(dist)
        if sub is not None and sub not in out:
            out += [d for d in [sub, *local_dependencies(sub)] if d not in out]
    return out


def install_all(session: nox.Session) -> None:
    session.install("-e", ".[test]", "-e", "testset", *[a for p in PLUGINS for a in ("-e", f"plugins/{p}")])


@nox.session(python=PYTHONS)
def tests(session: nox.Session) -> None:
    install_all(session)
    session.run("pytest", "-q", *session.posargs)


@nox.session
def core(session: nox.Session) -> None:
    session.install("-e", ".[test]", "-e", "testset")
    session.run("pytest", "-q", "tests", "--ignore=tests/integration", *session.posargs)


@nox.session
def testset(session: nox.Session) -> None:
    session.install("-e", ".[test]", "-e", "testset[test]")
    session.run("pytest", "-q", "testset/tests", *session.posargs)


def _plugin_session(name: str):
    @nox.session(name=f"plugin-{name}")
    def run(session: nox.Session) -> None:
        deps = [a for d in local_dependencies(f"plugins/{name}", extras=("test",)) for a in ("-e", d)]
        session.install("-e", ".[test]", "-e", f"plugins/{name}", *deps)
        session.run("pytest", "-q", f"plugins/{name}/tests", *session.posargs)

    return run


for _name in PLUGINS:
    globals()[f"plugin_{_name}"] = _plugin_session(_name)


@nox.session(name="all")
def all_(session: nox.Session) -> None:
    install_all(session)
    session.run("pytest", "-q", *session.posargs)


@nox.session
def lint(session: nox.Session) -> None:
    session.install("ruff>=0.6")
    session.run("ruff", "check", ".", *session.posargs)


@nox.session
def slow(session: nox.Session) -> None:
    install_all(session)
    session.run("pytest", "-q", "-m", "slow", *session.posargs)


@nox.session
def bench(session: nox.Session) -> None:
    install_all(session)
    session.install("-e", ".[bench]")
    session.run("python", "-m", "benchmarks", *session.posargs)


#: (what the run is, the environment variables it sets; None unsets one): the ``portability`` runs
PORTABILITY_RUNS = [
    ("OpenBLAS's Haswell kernels", {"OPENBLAS_CORETYPE": "Haswell"}),
    ("OpenBLAS's Prescott kernels", {"OPENBLAS_CORETYPE": "Prescott"}),
    ("OPENBLAS_NUM_THREADS unset", {"OPENBLAS_NUM_THREADS": None}),
    ("one OpenBLAS thread", {"OPENBLAS_NUM_THREADS": "1"}),
]


@nox.session
def portability(session: nox.Session) -> None:
    install_all(session)
    for label, env in PORTABILITY_RUNS:
        session.log(f"portability: {label}")
        # (nox drops a variable given as None from the command's environment; checked, since a nox
        # that passed it on would make the run another copy of the caller's)
        session.run("python", "-c", f"import os, sys; env = {env!r}; "
                    "bad = {k: os.environ.get(k) for k, v in env.items() if os.environ.get(k) != v}; "
                    "sys.exit(f'not the environment asked for: {bad}' if bad else 0)", env=env, silent=True)
        session.run("pytest", "-q", "tests", "--ignore=tests/integration", *session.posargs, env=env)
