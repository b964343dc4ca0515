"""Fixtures: in-process plugins registered for one test and removed after."""

from __future__ import annotations

import types

import pytest

import bondflow.plugins as plugins


@pytest.fixture
def fresh_manager(monkeypatch):
    """A manager rebuilt from the current environment, and rebuilt again after the test."""
    monkeypatch.delenv(plugins.ENV_ALLOW, raising=False)
    monkeypatch.delenv(plugins.ENV_BLOCK, raising=False)
    plugins.reset()
    yield
    plugins.reset()


@pytest.fixture
def make_plugin(fresh_manager):
    """``make_plugin(name, register_fn, version="1.0")`` registers an in-process plugin whose
    ``bondflow_register`` is ``register_fn``; every plugin made is unregistered after the test."""
    made: list[str] = []

    def make(name, register_fn, version="1.0", distribution=None):
        mod = types.ModuleType(f"inproc_{name}")
        mod.bondflow_register = plugins.hookspecs.hookimpl(register_fn)
        info = plugins.register_plugin(mod, name, version, distribution)
        made.append(name)
        return info

    yield make
    for name in made:
        try:
            plugins.unregister_plugin(name)
        except plugins.PluginError:
            pass


@pytest.fixture(scope="session")
def plugin_venv(tmp_path_factory):
    """One venv per session with the throwaway plugins (good, other, two broken, two clashing) installed."""
    from .installed import Venv, throwaway_projects

    root = tmp_path_factory.mktemp("plugin_venv")
    venv = Venv(root / "venv")
    venv.pip_install(*throwaway_projects(root / "projects"))
    return venv
