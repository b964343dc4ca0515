"""Fixtures: in-process plugins registered for one test and removed after."""

from __future__ import annotations

import types

import pytest

import bondflow.hookspecs as hookspecs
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
        mod.bondflow_register = hookspecs.hookimpl(register_fn)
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


@pytest.fixture
def fake_dists(tmp_path, monkeypatch):
    """``fake_dists(dist, module, short, components, **kw)`` writes an installed distribution
    (:func:`.fakedists.fake_dist`) into a folder on ``sys.path`` and rediscovers; returns the folder of
    import markers (a file per plugin module imported). Undone after the test."""
    import importlib
    import sys

    from .fakedists import fake_dist

    site_dir = tmp_path / "site"
    markers = tmp_path / "markers"
    site_dir.mkdir()
    markers.mkdir()
    monkeypatch.syspath_prepend(str(site_dir))
    monkeypatch.setenv("FAKEDIST_MARKER", str(markers))
    monkeypatch.delenv(plugins.ENV_ALLOW, raising=False)
    monkeypatch.delenv(plugins.ENV_BLOCK, raising=False)
    made: list[str] = []

    def make(dist, module, short, components=None, **kw):
        fake_dist(site_dir, dist, module, short, components, **kw)
        made.append(module)
        importlib.invalidate_caches()
        plugins.reset()
        return markers

    yield make
    for name in [m for m in sys.modules if m.split(".")[0] in made]:
        del sys.modules[name]
    plugins.reset()
