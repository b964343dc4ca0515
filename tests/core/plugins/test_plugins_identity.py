"""Issue 26: a plugin is its distribution, its short name an alias; the plugin API version; entry points
that name their classes; nothing written onto classes. Installed distributions are faked with
``.dist-info`` folders on sys.path (:mod:`.fakedists`), as importlib.metadata reads them."""

from __future__ import annotations

import pytest

import bondflow
from bondflow import plugins
from bondflow.cli import main
from bondflow.testing import ContractError, check_plugin


@pytest.fixture
def two_thermals(fake_dists):
    """Two distributions that both call themselves ``thermo`` (the shortfall: no word was said)."""
    fake_dists("acme-thermo", "acme_thermo", "thermo", {"AcmeCapacity": "AcmeCapacity"}, version="0.3.0")
    return fake_dists("thermo-works", "thermo_works", "thermo", {"WorksCapacity": "WorksCapacity"}, version="2.1.0")


def test_a_short_name_two_distributions_claim_is_a_warning_naming_both(two_thermals, capsys):
    warned = [w for w in plugins.warnings() if "plugin name 'thermo'" in w]
    assert len(warned) == 1
    assert "acme-thermo 0.3.0" in warned[0] and "thermo-works 2.1.0" in warned[0]
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "warning: plugin name 'thermo' is claimed by 2 distributions: acme-thermo 0.3.0 and thermo-works 2.1.0" in out
    assert main(["plugins", "--strict"]) == 1
    assert main(["plugins", "--names", "--strict"]) == 1


def test_check_plugin_refuses_an_ambiguous_short_name_and_takes_the_distribution(two_thermals):
    with pytest.raises(ContractError) as err:
        check_plugin("thermo")
    msg = str(err.value)
    assert "'thermo' is the short name of 2 plugins: acme-thermo 0.3.0, thermo-works 2.1.0" in msg
    assert "'acme-thermo' or 'thermo-works'" in msg
    report = check_plugin("acme-thermo", domain="thermal")
    assert report.ok
    assert report.components() == ["AcmeCapacity"]  # not both


@pytest.mark.parametrize("var", [plugins.ENV_BLOCK, plugins.ENV_ALLOW])
def test_allow_and_block_lists_refuse_an_ambiguous_short_name_and_act_on_neither(two_thermals, monkeypatch, var):
    monkeypatch.setenv(var, "thermo")
    plugins.reset()
    warned = [w for w in plugins.warnings() if w.startswith(f"{var} names 'thermo'")]
    assert len(warned) == 1 and "ambiguous" in warned[0] and "does not act on it" in warned[0]
    assert "acme-thermo 0.3.0, thermo-works 2.1.0" in warned[0]
    status = {i.distribution: i.status for i in plugins.list_plugins()}
    expected = "not loaded" if var == plugins.ENV_BLOCK else "not allowed"  # neither blocked; neither allowed
    assert status["acme-thermo"] == status["thermo-works"] == expected


def test_allow_and_block_lists_take_the_distribution_name(two_thermals, monkeypatch):
    monkeypatch.setenv(plugins.ENV_BLOCK, "thermo-works")
    plugins.reset()
    status = {i.distribution: i.status for i in plugins.list_plugins()}
    assert status == {**status, "acme-thermo": "not loaded", "thermo-works": "blocked"}
    assert plugins.get_component("AcmeCapacity").__name__ == "AcmeCapacity"
    with pytest.raises(plugins.PluginLoadError, match="blocked by BONDFLOW_BLOCK_PLUGINS='thermo-works'"):
        plugins.get_component("WorksCapacity")
    monkeypatch.setenv(plugins.ENV_BLOCK, "")
    monkeypatch.setenv(plugins.ENV_ALLOW, "acme-thermo")
    plugins.reset()
    assert {i.distribution: i.status for i in plugins.list_plugins()}["thermo-works"] == "not allowed"
    assert plugins.get_component("AcmeCapacity")


def test_a_component_name_two_distributions_declare_is_said_in_the_metadata_listing(fake_dists, capsys):
    fake_dists("bondflow-warm", "bf_warm", "warm", {"Kettle": "Kettle"}, version="1.0.0")
    markers = fake_dists("bondflow-hot", "bf_hot", "hot", {"Kettle": "Kettle"}, version="4.2.0")
    assert any("component name 'Kettle' is declared by more than one plugin: bondflow-hot 4.2.0 and "
               "bondflow-warm 1.0.0" in w for w in plugins.warnings())
    assert main(["plugins", "--names"]) == 0
    out = capsys.readouterr().out
    assert "warning: component name 'Kettle' is declared by more than one plugin" in out
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "  Kettle  (clash: also declared by bondflow-warm 1.0.0)" in out
    assert "  Kettle  (clash: also declared by bondflow-hot 4.2.0)" in out
    with pytest.raises(plugins.PluginClashError, match="bondflow-hot 4.2.0 and bondflow-warm 1.0.0"):
        plugins.get_component("Kettle")
    assert list(markers.iterdir()) == []  # listing and the clash imported neither


def test_entry_points_name_their_classes_and_nothing_is_written_onto_them(fake_dists):
    markers = fake_dists("bondflow-oven", "bf_oven", "oven", {"Oven": "Oven", "Stove": "Stove"})
    info = plugins.resolve("oven")
    assert info.targets == {"Oven": "bf_oven.parts:Oven", "Stove": "bf_oven.parts:Stove"}
    assert list(markers.iterdir()) == []
    oven = plugins.get_component("Oven")  # the hook registers nothing: the entry points are the registration
    assert oven.__module__ == "bf_oven.parts" and info.registered == ("Oven", "Stove") and info.problems == []
    assert (markers / "bf_oven").exists()
    assert "provider" not in vars(oven) and not hasattr(oven, "provider")
    assert plugins.provider_of(oven) is info and plugins.provider_of("Stove") is info
    assert plugins.provider_of(bondflow.elements.C).distribution == "bondflow"
    with pytest.raises(plugins.UnknownComponentError, match="is provided by no plugin"):
        plugins.provider_of(type("Stray", (bondflow.Component,), {}))


def test_the_older_entry_points_still_load_and_say_how_to_point_at_the_class(fake_dists):
    fake_dists("bondflow-old", "bf_old", "old", {"Boiler": "Boiler"}, legacy=True)
    assert plugins.get_component("Boiler").__name__ == "Boiler"
    problems = plugins.resolve("bondflow-old").problems
    assert problems == ["entry point Boiler = 'bf_old.plugin' names a module; point it at what it loads: "
                        "Boiler = \"bf_old.parts:Boiler\""]


def test_a_plugin_for_another_plugin_api_is_refused_at_load_naming_both_versions(fake_dists):
    fake_dists("bondflow-future", "bf_future", "future", {"Futura": "Futura"}, version="3.0.0", api=">=2.0,<3")
    with pytest.raises(plugins.PluginLoadError) as err:
        plugins.get_component("Futura")
    msg = str(err.value)
    assert "bondflow-future 3.0.0" in msg and "written for the bondflow plugin API >=2.0,<3" in msg
    assert f"bondflow {bondflow.__version__} provides plugin API {bondflow.API_VERSION}" in msg
    assert plugins.resolve("future").status == "failed"
    assert plugins.get_component("R") is bondflow.elements.R  # others unaffected


def test_a_plugin_requiring_another_core_is_refused_before_it_is_imported(fake_dists):
    markers = fake_dists("bondflow-needy", "bf_needy", "needy", {"Needy": "Needy"}, requires="bondflow>=9.0")
    with pytest.raises(plugins.PluginLoadError) as err:
        plugins.get_component("Needy")
    assert "bondflow-needy 1.0.0" in str(err.value)
    assert f"it requires bondflow >=9.0 (its metadata), but bondflow {bondflow.__version__} is installed" in str(err.value)
    assert list(markers.iterdir()) == []


def test_check_plugin_reports_every_plugin_problem_and_returns_them_without_raising(fake_dists):
    """The shortfall: only the first plugin-level problem, and a raise even with raise_on_failure=False."""
    fake_dists("bondflow-sloppy", "bf_sloppy", "sloppy", {"Sloppy": "Sloppy"}, api=None, legacy=True,
               c_unit="W/m")  # no API range, the older entry points, a heat capacity in W/m
    report = check_plugin("sloppy", domain="thermal", raise_on_failure=False)
    problems = [f for f in report.failures if f.check == "plugin"]
    assert len(problems) == 2
    assert "declares no plugin API range" in problems[0].message
    assert "names a module; point it at what it loads" in problems[1].message
    assert problems[0].component == "plugin bondflow-sloppy 1.0.0"
    dims = report.failures[-1]
    assert dims.component == "Sloppy" and dims.check == "dimensions"
    with pytest.raises(ContractError) as err:
        check_plugin("sloppy", domain="thermal")
    assert str(err.value).count("FAIL") == 3  # all three together


def test_a_plugin_that_fails_to_load_is_a_finding_when_asked_not_to_raise(fake_dists):
    fake_dists("bondflow-broken", "bf_broken", "broken", {"Nope": "Nope"},
               extra_hook="raise RuntimeError('the broken plugin refuses')")
    report = check_plugin("broken", raise_on_failure=False)
    assert [(f.check, f.status) for f in report.findings] == [("load", "fail")]
    assert "the broken plugin refuses" in report.findings[0].message


def test_version_ranges():
    from bondflow.plugins import version_satisfies as ok

    assert ok("1.0", ">=1.0,<2") and ok("1.9.3", ">=1.0,<2") and not ok("2.0", ">=1.0,<2")
    assert ok("0.1.0", "~=0.1.0") and not ok("0.2.0", "~=0.1.0") and ok("1.4", "==1.*") and not ok("2.0", "==1.*")
    assert ok("0.1.0.dev3", ">=0.1,<0.2") and ok("3", "") and ok("1.0", "!=1.1")
    assert ok("1.0", "pony") is None and ok("x", ">=1") is None
    with pytest.raises(ValueError, match="not a version range"):
        plugins.Registrar(plugins.PluginInfo("a", "b", "1", "m")).api("version one")
