"""The plugin manager with in-process plugins: lookup, the lazy mapping, errors, clashes, removal."""

from __future__ import annotations

import pytest

import bondflow
import bondflow.plugins as plugins
from bondflow import Param, Power
from bondflow.builtins import COMPONENTS, ENTRY_POINTS, NAMES
from bondflow.hookspecs import HOOKS
import bondflow.hookspecs as hookspecs


class Heat(bondflow.Component):
    """A test component."""

    ports = (Power("port", "thermal"),)
    parameters = (Param("G", "W/K**2", 1.0, "conductance"),)

    def equations(self, s):
        return [s.port.f - s.G * s.port.e]


def test_builtins_are_found_by_name(fresh_manager):
    for name, cls in COMPONENTS:
        assert plugins.get_component(name) is cls
    assert set(NAMES) <= set(plugins.registry())
    core = plugins.provider_of("C")
    assert core.module == "bondflow.builtins" and core.distribution == "bondflow"


def test_unknown_name_is_a_keyerror_with_suggestion_and_listing(fresh_manager):
    with pytest.raises(KeyError) as info:
        plugins.registry()["Zeor"]
    msg = str(info.value)
    assert "'Zeor'" in msg and "Did you mean 'Zero'" in msg and "FlowSensor" in msg
    assert isinstance(info.value, plugins.UnknownComponentError) and info.value.name == "Zeor"


def test_registry_is_read_only_mapping(fresh_manager):
    reg = plugins.registry()
    assert "C" in reg and "nope" not in reg and 42 not in reg
    assert len(reg) == len(list(reg))
    with pytest.raises(TypeError):
        reg["C"] = object  # type: ignore[index]


def test_in_process_plugin_registers_and_is_removed(make_plugin):
    info = make_plugin("heat", lambda register: register.component(Heat, "HeatConductor"), "2.5")
    assert info.status == "loaded" and info.registered == ("HeatConductor",)
    assert plugins.get_component("HeatConductor") is Heat
    assert plugins.provider_of(Heat).name == "heat" and not hasattr(Heat, "provider")
    assert any("heat 2.5 provides HeatConductor" in line for line in plugins.trace())
    assert info in plugins.loaded_plugins()
    plugins.unregister_plugin("heat")
    with pytest.raises(KeyError, match="HeatConductor"):
        plugins.get_component("HeatConductor")


def test_clash_with_core_names_both(make_plugin):
    info = make_plugin("copycat", lambda register: register.component(Heat, "C"), "0.3")
    with pytest.raises(plugins.PluginClashError) as err:
        plugins.get_component("C")
    assert "bondflow 0.1.0" in str(err.value) and "copycat 0.3" in str(err.value)
    assert any("claimed by more than one plugin" in p for p in info.problems)
    assert plugins.get_component("R") is bondflow.elements.R  # the rest keeps working


def test_failing_registration_is_reported_and_rolled_back(make_plugin):
    def bad(register):
        register.component(Heat, "Fine")
        raise RuntimeError("boom in register")

    with pytest.raises(plugins.PluginLoadError, match="boom in register"):
        make_plugin("bad", bad, "9.9")
    assert "Fine" not in plugins.registry()
    assert plugins.get_component("C") is bondflow.elements.C


@pytest.mark.parametrize("what, match", [
    (lambda register: register.component(int), "Component or bondflow.Model subclass"),
    (lambda register: register.component(Heat, "not a name"), "identifier"),
    (lambda register: register.domain("thermal"), "bondflow.Domain"),
])
def test_bad_registrations_name_the_plugin(make_plugin, what, match):
    with pytest.raises(plugins.PluginLoadError, match=match) as err:
        make_plugin("oops", what, "1.2")
    assert "oops 1.2" in str(err.value)


def test_hook_with_wrong_signature_is_rejected(fresh_manager):
    import types

    mod = types.ModuleType("wrongsig")
    mod.bondflow_register = hookspecs.hookimpl(lambda registrar_typo: None)
    with pytest.raises(plugins.PluginLoadError, match="registrar_typo"):
        plugins.register_plugin(mod, "wrongsig")


def test_effects_and_domains_through_the_registrar(make_plugin):
    dom = bondflow.Domain("heatflux", ("temperature",), ("K",), ("heat flow",), ("W",))

    def reg(register):
        register.domain(dom)
        register.effect("radiation", "Stefan-Boltzmann exchange")

    info = make_plugin("fx", reg)
    assert plugins.effects()["radiation"] == "Stefan-Boltzmann exchange"
    assert info.registered_domains == ("heatflux",)
    from bondflow.ports import get_domain

    assert get_domain("heatflux") is dom


def test_every_hook_is_documented_and_exercised():
    import pluggy

    for name in HOOKS:
        spec = getattr(hookspecs, name)
        assert (spec.__doc__ or "").strip(), f"hook {name} has no docstring"
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    assert {h for h in dir(pm.hook) if h.startswith("bondflow_")} == set(HOOKS)


def test_same_module_in_process_and_discovered_is_not_a_clash(make_plugin):
    """A plugin's own tests register its (installed) module in process: no clash with its entry points."""
    import types

    m = plugins._manager()
    m._add(plugins.PluginInfo("heatmod", "bondflow-heatmod", "1.0", "heatmod_plugin", declared=("HeatConductor",)))
    mod = types.ModuleType("heatmod_plugin")
    mod.bondflow_register = hookspecs.hookimpl(lambda register: register.component(Heat, "HeatConductor"))
    plugins.register_plugin(mod, "heatmod-test", "1.0")
    try:
        assert plugins.get_component("HeatConductor") is Heat
    finally:
        plugins.unregister_plugin("heatmod-test")


def test_same_class_registered_twice_is_not_a_clash(make_plugin):
    assert plugins.get_component("C") is bondflow.elements.C
    make_plugin("alias", lambda register: register.component(bondflow.elements.C, "C"))
    assert plugins.get_component("C") is bondflow.elements.C


def test_core_component_names_live_in_one_place():
    """Issue 26: they lived in pyproject.toml, builtins.COMPONENTS and builtins.NAMES, kept in sync by a test."""
    import tomllib
    from pathlib import Path

    meta = tomllib.loads((Path(__file__).resolve().parents[3] / "pyproject.toml").read_text())
    assert "entry-points" not in meta["project"]  # the core is no installed plugin: builtins.ENTRY_POINTS is its list
    assert NAMES == tuple(ENTRY_POINTS) and [n for n, _ in COMPONENTS] == list(ENTRY_POINTS)
    for name, target in ENTRY_POINTS.items():
        assert f"{plugins.get_component(name).__module__}:{name}" == target
    core = plugins.resolve("core")
    assert core.targets == ENTRY_POINTS and core.distribution == "bondflow"


def test_allow_and_block_variables_in_process(monkeypatch, fake_dists):
    """The variables select among discovered plugins; the core is never blocked."""
    monkeypatch.setenv(plugins.ENV_BLOCK, "core")
    plugins.reset()
    assert plugins.get_component("C") is bondflow.elements.C
    core = plugins.provider_of("C")
    assert any("cannot be blocked" in p for p in core.problems)
    fake_dists("bondflow-ghost", "bf_ghost", "ghost", {"Ghost": "Ghost"}, version="0.1")
    monkeypatch.setenv(plugins.ENV_BLOCK, "bondflow-ghost")
    plugins.reset()
    with pytest.raises(plugins.PluginLoadError, match="blocked by BONDFLOW_BLOCK_PLUGINS"):
        plugins.get_component("Ghost")


def test_component_names_hook_is_checked_against_registrations(fresh_manager):
    import types

    good = types.ModuleType("names_good")
    good.bondflow_register = hookspecs.hookimpl(lambda register: register.component(Heat, "HeatA"))
    good.bondflow_component_names = hookspecs.hookimpl(lambda: ["HeatA"])
    bad = types.ModuleType("names_bad")
    bad.bondflow_register = hookspecs.hookimpl(lambda register: register.component(Heat, "HeatB"))
    bad.bondflow_component_names = hookspecs.hookimpl(lambda: ["HeatB", "Forgotten"])
    try:
        assert plugins.register_plugin(good, "names-good").problems == []
        problems = plugins.register_plugin(bad, "names-bad").problems
        assert len(problems) == 1 and "'Forgotten'" in problems[0] and "provides ['HeatB']" in problems[0]
        assert plugins.get_component("HeatB") is Heat
    finally:
        for n in ("names-good", "names-bad"):
            plugins.unregister_plugin(n)


def test_variables_naming_no_plugin_are_warned_about(monkeypatch, capsys):
    from bondflow.cli import main

    monkeypatch.setenv(plugins.ENV_ALLOW, "electrcal")
    plugins.reset()
    try:
        assert any("BONDFLOW_PLUGINS names 'electrcal', which is no installed plugin" in w
                   for w in plugins.warnings())
        assert main(["plugins", "--names"]) == 0
        assert "warning: BONDFLOW_PLUGINS names 'electrcal'" in capsys.readouterr().out
    finally:
        monkeypatch.delenv(plugins.ENV_ALLOW)
        plugins.reset()
