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
    there, else this source tree's plugin module registered in-process as ``name`` (and removed
    afterwards). Yields the plugin name to give to ``check_plugin``."""
    from bondflow import plugins
    from bondflow_electrical import plugin

    if any(i.distribution == "bondflow-electrical" for i in plugins.list_plugins()):
        yield "bondflow-electrical"
        return
    plugins.register_plugin(plugin, name, "0.1.0")
    try:
        yield name
    finally:
        plugins.unregister_plugin(name)
