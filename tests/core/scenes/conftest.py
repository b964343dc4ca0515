"""Fixtures of the scene tests: a component with an effect, registered as an in-process plugin."""

from __future__ import annotations

import contextlib
import sys
import types
from pathlib import Path

import pytest

import bondflow
from bondflow import plugins
from bondflow.hookspecs import hookimpl


class LeakyC(bondflow.Component):
    """A capacitor with an optional leakage resistance in parallel.

    Ports: port (generic). Parameters: C [{port.f}*s/{port.e}] = 1; R_leak [{port.e}/{port.f}], no default,
    effect ``leakage``. States: q [{port.f}*s]. Variables: i_leak [{port.f}], effect ``leakage``.
    Effects: leakage (off by default). Equations: e = q/C; q' = f (- i_leak, i_leak = e/R_leak with leakage).
    """

    ports = (bondflow.Power("port"),)
    parameters = (bondflow.Param("C", "{port.f}*s/{port.e}", 1.0),
                  bondflow.Param("R_leak", "{port.e}/{port.f}", None, effect="leakage"))
    states = (bondflow.State("q", "{port.f}*s", 0.0),)
    variables = (bondflow.Var("i_leak", "{port.f}", 0.0, effect="leakage"),)
    effects = {"leakage": "a leakage resistance R_leak in parallel"}

    def equations(self, s):
        eqs = [s.port.e - s.q / s.C]
        if "leakage" in s.effects:
            return eqs + [s.der(s.q) - s.port.f + s.i_leak, s.i_leak - s.port.e / s.R_leak]
        return eqs + [s.der(s.q) - s.port.f]


@contextlib.contextmanager
def in_process_plugin(name: str, cls: type):
    """``cls`` registered under its class name by an in-process plugin ``name`` (distribution
    ``bondflow-<name>``) while the block runs."""
    mod = types.ModuleType(f"{name}_plugin")

    @hookimpl
    def bondflow_register(register):
        register.component(cls, cls.__name__)

    mod.bondflow_register = bondflow_register
    plugins.register_plugin(mod, name, "1.0", f"bondflow-{name}")
    try:
        yield cls
    finally:
        plugins.unregister_plugin(name)


@pytest.fixture
def leaky_plugin():
    """Registers ``LeakyC`` from an in-process plugin ``scenetest`` for one test."""
    with in_process_plugin("scenetest", LeakyC) as cls:
        yield cls


RC = """\
[components]
src = { type = "SE", E = "5 V", domain = "electrical" }
loop = { type = "One" }
r = { type = "R", R = "1 kohm" }
c = { type = "C", C = "1 uF" }

[connections]
bonds = ["src.port -> loop", "loop -> r.port", "loop -> c.port"]

[simulation]
t_end = "5 ms"
rtol = 1e-7
atol = 1e-12
points = 51
"""


@pytest.fixture
def write(tmp_path: Path):
    """``write(text, name="scene.toml") -> path`` in a fresh directory."""

    def _write(text: str, name: str = "scene.toml") -> Path:
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        return p

    return _write


ROOT = Path(__file__).resolve().parents[3]
CORE = ROOT / "core"


def subprocess_env() -> dict[str, str]:
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(CORE) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


PY = sys.executable
