"""Shared helpers of the electrical tests."""

from __future__ import annotations

import contextlib

import numpy as np


def value(dae, res, name: str) -> np.ndarray:
    """The column of any alias ``name`` (e.g. a pin potential) in the results."""
    idx, sign = dae.lookup(name)
    return sign * res.y[:, idx]


@contextlib.contextmanager
def electrical_plugin(name: str):
    """The plugin as the plugin manager sees it: the installed distribution if its entry points are
    there, else this source tree's classes, named as its pyproject.toml names them, registered in-process
    as ``name`` (and removed afterwards). Yields the plugin name to give to ``check_plugin``."""
    import tomllib
    import types
    from pathlib import Path

    from bondflow import plugins
    from bondflow.hookspecs import hookimpl

    if any(i.distribution == "bondflow-electrical" for i in plugins.list_plugins()):
        yield "bondflow-electrical"
        return
    meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    eps = meta["project"]["entry-points"]["bondflow.components"]

    def register(register):
        register.api(">=1.0,<2")
        for n, target in eps.items():
            register.component(plugins.load_target(target), n)

    module = types.ModuleType(f"inproc_{name}")
    module.bondflow_register = hookimpl(register)
    plugins.register_plugin(module, name, "0.1.0")
    try:
        yield name
    finally:
        plugins.unregister_plugin(name)
