"""Real throwaway plugin distributions pip-installed into a session venv: discovery without import,
lazy import, isolation of broken plugins, clash errors, and the allow/block variables."""

from __future__ import annotations

import pytest

LIST = """
import contextlib, io, json, sys
import bondflow.plugins as p
from bondflow.cli import main
listing_out = io.StringIO()
with contextlib.redirect_stdout(listing_out):
    main(["plugins"])
listed_imports = sorted(m for m in sys.modules if m.startswith("bondflow_"))
names = list(p.registry())
infos = {i.distribution: dict(name=i.name, version=i.version, status=i.status, declared=list(i.declared),
                              error=i.error) for i in p.list_plugins()}
print(json.dumps(dict(names=names, infos=infos, provider=p.provider_of("TwOther").label,
                      cli=listing_out.getvalue(), cli_imports=listed_imports,
                      trace=[line for line in p.trace() if "bondflow-tw" in line],
                      imported=sorted(m for m in sys.modules if m.startswith("bondflow_tw")))))
"""


def test_discovery_reads_metadata_only(model_run):
    out = model_run["listing"]
    assert out["imported"] == []  # listing every name imported no plugin
    # ... nor did the plain listing command (issue 26: it imported every plugin)
    assert out["cli_imports"] == []
    assert "bondflow-twgood 1.2.3  plugin 'twgood' (bondflow_twgood.plugin)  [not loaded]" in out["cli"]
    assert "  TwConductance" in out["cli"] and "bondflow plugins --load" in out["cli"]
    assert "  TwClash  (clash: also declared by bondflow-twclashb 3.1.0)" in out["cli"]
    for n in ("TwCapacity", "TwConductance", "TwOther", "TwBroken", "TwBadReg", "TwClash", "TwOnlyA", "C"):
        assert n in out["names"]
    assert out["provider"] == "bondflow-twother 0.4.0"  # who provides a name, still without import
    assert any(line.startswith("discovered bondflow-twgood 1.2.3 plugin 'twgood'") for line in out["trace"])
    good = out["infos"]["bondflow-twgood"]
    assert good == dict(name="twgood", version="1.2.3", status="not loaded",
                        declared=["TwCapacity", "TwConductance"], error="")


MODEL = LIST.replace("print(json.dumps(", "listing = ((") + """
from bondflow import Model
from bondflow.solver import solve
cap = p.get_component("TwCapacity")
G = p.registry()["TwConductance"]
SE = p.get_component("SE")
m = Model("wall")
m.add("body", cap(Cth=2.0, T0=300.0, S=10.0))
m.add("wall", G(G=0.5))
m.add("ambient", SE(E=300.0, domain="thermal"))
m.connect(m.body.port, m.wall.a)
m.connect(m.wall.b, m.ambient.port)
dae = m.compile()
res = solve(dae, 4.0, rtol=1e-8, atol=1e-10)
print(json.dumps(dict(listing=listing, S_end=float(res["body.S"][-1]), t_end=float(res.t[-1]),
                      imported=sorted(k for k in sys.modules if k.startswith("bondflow_tw")),
                      loaded=sorted(i.distribution for i in p.loaded_plugins()),
                      provider=p.provider_of(cap).distribution, has_attribute=hasattr(cap, "provider"),
                      trace=p.trace())))
"""


@pytest.fixture(scope="module")
def model_run(plugin_venv):
    """One fresh process: list everything (metadata only), then build and simulate with one plugin."""
    return plugin_venv.run_py(MODEL)


def test_model_imports_only_the_plugin_it_uses_and_simulates(model_run):
    import math

    out = model_run
    assert out["imported"] == ["bondflow_twgood", "bondflow_twgood.plugin"]
    assert "bondflow-twother" not in out["loaded"] and "bondflow-twbroken" not in out["loaded"]
    assert out["provider"] == "bondflow-twgood" and out["has_attribute"] is False
    assert any("bondflow-twgood 1.2.3 provides TwCapacity = bondflow_twgood.plugin.TwCapacity" in line
               for line in out["trace"])
    # S' = -G (T0 + S/C - 300) = -(G/C) S: S(t) = S0 exp(-t G/C), G/C = 0.25 1/s
    assert out["t_end"] == pytest.approx(4.0)
    assert out["S_end"] == pytest.approx(10.0 * math.exp(-1.0), rel=1e-5)


ISOLATION = """
import json, sys
import bondflow.plugins as p
from bondflow.ports import get_domain
before = "bondflow_twgood" in sys.modules
dom = get_domain("twheat").effort_units
domain = dict(before=before, after="bondflow_twgood" in sys.modules, units=dom)
errors = {}
for name in ("TwBroken", "TwBadReg", "TwClash"):
    try:
        p.get_component(name)
        errors[name] = None
    except p.PluginError as exc:
        errors[name] = [type(exc).__name__, str(exc)]
ok = [p.get_component(n).__name__ for n in ("TwCapacity", "TwOther", "TwOnlyA", "TwOnlyB", "R")]
infos = {i.distribution: [i.status, i.error] for i in p.list_plugins()}
import contextlib, io
from bondflow.cli import main
cli = {}
for args in (["plugins", "--load"], ["plugins", "--load", "--strict"], ["plugins", "show", "TwConductance"]):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(args)
    cli[" ".join(args)] = [code, buf.getvalue()]
from bondflow.testing import check_plugin, ContractError
r = check_plugin("bondflow-twgood")
try:
    check_plugin("twbroken")
    broken = None
except ContractError as exc:
    broken = str(exc)
kit = dict(ok=r.ok, comps=r.components(), broken=broken)
print(json.dumps(dict(errors=errors, ok=ok, infos=infos, cli=cli, kit=kit, domain=domain)))
"""


@pytest.fixture(scope="module")
def isolation_run(plugin_venv):
    """One process: look up good, broken and clashing names, then the CLI and the contract kit."""
    return plugin_venv.run_py(ISOLATION)


def test_broken_plugins_are_reported_and_others_keep_working(isolation_run):
    out = isolation_run
    kind, msg = out["errors"]["TwBroken"]
    assert kind == "PluginLoadError"
    assert "bondflow-twbroken 0.0.1" in msg and "twthrowaway_missing_dependency" in msg
    assert "ModuleNotFoundError" in msg
    kind, msg = out["errors"]["TwBadReg"]
    assert kind == "PluginLoadError" and "bondflow-twbadreg 0.0.2" in msg and "refuses to register" in msg
    assert out["infos"]["bondflow-twbroken"][0] == "failed"
    assert out["infos"]["bondflow-twbadreg"][0] == "failed"
    assert out["ok"] == ["TwCapacity", "TwOther", "TwOnlyA", "TwOnlyB", "R"]


def test_clash_names_both_distributions_and_versions(isolation_run):
    out = isolation_run
    kind, msg = out["errors"]["TwClash"]
    assert kind == "PluginClashError"
    assert "bondflow-twclasha 2.0.0" in msg and "bondflow-twclashb 3.1.0" in msg and "'TwClash'" in msg


ENV = """
import json, sys
import bondflow.plugins as p
res = {}
for name in ("TwCapacity", "TwOther", "TwClash", "C"):
    try:
        res[name] = p.get_component(name).__module__
    except p.PluginError as exc:
        res[name] = "error: " + str(exc)
res["imported"] = sorted(k for k in sys.modules if k.startswith("bondflow_tw") and "." not in k)
res["status"] = {i.distribution: i.status for i in p.list_plugins()}
print(json.dumps(res))
"""


def test_block_variable(plugin_venv):
    out = plugin_venv.run_py(ENV, BONDFLOW_BLOCK_PLUGINS="twclashb, bondflow-twother")
    assert out["TwClash"] == "bondflow_twclasha.plugin"  # the clash is gone with one side blocked
    assert out["TwOther"].startswith("error: ") and "blocked by BONDFLOW_BLOCK_PLUGINS" in out["TwOther"]
    assert out["status"]["bondflow-twother"] == "blocked" and out["status"]["bondflow-twclashb"] == "blocked"
    assert "bondflow_twother" not in out["imported"] and "bondflow_twclashb" not in out["imported"]


def test_allow_variable(plugin_venv):
    out = plugin_venv.run_py(ENV, BONDFLOW_PLUGINS="twgood")
    assert out["TwCapacity"] == "bondflow_twgood.plugin"
    assert out["C"] == "bondflow.elements"  # the core is always there
    assert "BONDFLOW_PLUGINS='twgood' does not list it" in out["TwOther"]
    assert out["imported"] == ["bondflow_twgood"]
    assert out["status"]["bondflow-twclasha"] == "not allowed"


def test_cli_lists_installed_plugins_and_errors(isolation_run):
    code, out = isolation_run["cli"]["plugins --load"]
    assert code == 0
    assert "bondflow-twgood 1.2.3" in out and "TwConductance" in out and "a (thermal), b (thermal)" in out
    assert "G [W/K**2] = 0.5" in out
    assert "bondflow-twbroken 0.0.1" in out and "ERROR: import of bondflow_twbroken.plugin failed" in out
    assert "claimed by more than one plugin" in out
    assert isolation_run["cli"]["plugins --load --strict"][0] == 1
    code, show = isolation_run["cli"]["plugins show TwConductance"]
    assert code == 0 and "from bondflow-twgood 1.2.3" in show
    assert "0 = a.f + b.f" in show


def test_check_plugin_on_an_installed_plugin(isolation_run):
    out = isolation_run["kit"]
    assert out["ok"] and out["comps"] == ["TwCapacity", "TwConductance"]
    assert "FAIL plugin bondflow-twbroken 0.0.1: load: it is failed: import of bondflow_twbroken.plugin failed" in out["broken"]


def test_a_declared_domain_loads_its_plugin_on_lookup(isolation_run):
    assert isolation_run["domain"] == dict(before=False, after=True, units=["K"])
