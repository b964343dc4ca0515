"""``bondflow plugins`` and ``bondflow plugins show NAME`` (run in process through the CLI entry)."""

from __future__ import annotations

import bondflow
from bondflow.cli import main
from bondflow import Param, Power, State


class Bucket(bondflow.Component):
    """A leaky bucket (test component).

    Ports: port (hydraulic).
    Parameters: A, k.
    States: V.
    Effects: leak.
    Equations: V' = f, e = rho g V / A.
    """

    ports = (Power("port", "hydraulic", "inlet"),)
    parameters = (Param("A", "m**2", 0.5, "area"), Param("k", "m**3/s/Pa", None, "leak", effect="leak"))
    states = (State("V", "m**3", 0.0, "volume"),)
    effects = {"leak": "a linear leak to ambient"}

    def equations(self, s):
        leak = s.k * s.port.e if "leak" in s.effects else 0
        return [s.der(s.V) - s.port.f + leak, s.port.e - 1000 * 9.81 * s.V / s.A]


def test_list_shows_versions_ports_parameters_effects(make_plugin, capsys):
    make_plugin("tank", lambda register: register.component(Bucket), "3.1")
    assert main(["plugins", "--load"]) == 0
    out = capsys.readouterr().out
    assert "bondflow 0.1.0" in out and "tank 3.1" in out
    assert "Bucket" in out and "port (hydraulic)" in out
    assert "A [m**2] = 0.5" in out and "k [m**3/s/Pa] = required" in out and "effects: leak" in out
    assert "C [{port.f}*s/{port.e}] = 1.0" in out


def test_list_reports_load_errors(make_plugin, capsys, monkeypatch):
    import bondflow.plugins as plugins

    m = plugins._manager()
    info = plugins.PluginInfo("ghost", "bondflow-ghost", "0.0.1", "bondflow_ghost_not_installed.plugin",
                              declared=("Ghost",))
    m._add(info)
    assert main(["plugins"]) == 0  # from metadata: not imported, so not failed yet
    out = capsys.readouterr().out
    assert "bondflow-ghost 0.0.1  plugin 'ghost' (bondflow_ghost_not_installed.plugin)  [not loaded]" in out
    assert main(["plugins", "--load"]) == 0
    out = capsys.readouterr().out
    assert "bondflow-ghost 0.0.1" in out and "[failed]" in out
    assert "ModuleNotFoundError" in out and "bondflow_ghost_not_installed" in out
    assert main(["plugins", "--strict"]) == 1


def test_show_documents_equations(make_plugin, capsys):
    make_plugin("tank", lambda register: register.component(Bucket), "3.1")
    assert main(["plugins", "show", "Bucket"]) == 0
    out = capsys.readouterr().out
    assert "A leaky bucket" in out and "from tank 3.1" in out
    assert "0 = V' - port.f" in out and "0 = port.e - 9810.0*V/A" in out
    assert main(["plugins", "show", "Bucket", "--effects", "leak"]) == 0
    out = capsys.readouterr().out
    assert "0 = V' + k*port.e - port.f" in out and "leak: a linear leak to ambient" in out


def test_show_builtin_fills_units_for_a_domain(fresh_manager, capsys):
    assert main(["plugins", "show", "C", "--domain", "electrical"]) == 0
    out = capsys.readouterr().out
    assert "0 = port.e - q/C" in out and "in electrical" in out


def test_show_unknown_name_suggests(fresh_manager, capsys):
    assert main(["plugins", "show", "Rx"]) == 1
    out = capsys.readouterr().out
    assert "'Rx'" in out and "Did you mean 'R'" in out


def test_names_only_imports_nothing(fresh_manager, capsys):
    import bondflow.plugins as plugins

    assert main(["plugins", "--names"]) == 0
    assert "FlowSensor" in capsys.readouterr().out
    assert plugins.loaded_plugins() == []
    assert main(["plugins"]) == 0  # the plain listing too reads metadata only
    out = capsys.readouterr().out
    assert "[not loaded]" in out and "  FlowSensor\n" in out and "ports:" not in out
    assert plugins.loaded_plugins() == []


def test_show_writes_a_markdown_reference(make_plugin, capsys):
    make_plugin("tank", lambda register: register.component(Bucket), "3.1")
    assert main(["plugins", "show", "Bucket", "--format", "md"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("## Bucket\n") and "from tank 3.1 (plugin `tank`)" in out and "A leaky bucket" in out
    assert "| `port` | power | hydraulic | Pa | m**3/s | inlet |" in out
    assert "| `A` | m**2 | 0.5 | any finite value |   | area |" in out
    assert "| `k` | m**3/s/Pa | required | any finite value | leak | leak |" in out
    assert "| `V` | m**3 | 0.0 |   | volume |" in out
    assert "| `leak` |   | a linear leak to ambient |" in out
    assert "```text\n0 = V' - port.f\n0 = port.e - 9810.0*V/A\n```" in out
    assert main(["plugins", "show", "R", "--format", "md", "--domain", "hydraulic"]) == 0
    out = capsys.readouterr().out
    assert "| `R` | {port.e}/{port.f} (Pa*s/m**3 in hydraulic) | 1.0 | R >= 0 |" in out


def test_show_lists_the_heat_port_a_cross_domain_effect_adds(make_plugin, capsys):
    from bondflow.effects import HEAT_PORT

    class Heater(bondflow.Component):
        """A heating element. Ports: p. Parameters: R. States: none. Effects: thermal. Equations: p.e = R p.f."""

        ports = (Power("p", "electrical"),)
        parameters = (Param("R", "ohm", 2.0, "resistance", bounds=">=0"),)
        effects = {"thermal": HEAT_PORT}

        def equations(self, s):
            return [s.p.e - s.R * s.p.f]

        def dissipation(self, s):
            return s.R * s.p.f ** 2

    make_plugin("heaters", lambda register: register.component(Heater), "1.0")
    assert main(["plugins", "show", "Heater", "--effects", "thermal"]) == 0
    out = capsys.readouterr().out
    assert "heat: power, thermal [K / W/K] - heat port: temperature [K], entropy flow into the component [W/K]; " \
           "with effect thermal" in out
    assert "thermal: a heat port 'heat' (thermal)" in out
    assert "0 = R*p.f**2 + heat.e*heat.f" in out


class Chain(bondflow.Model):
    """Two buckets in a row (a registered word model).

    Ports: a.
    Parameters: A [m**2] area of both.
    """

    def __init__(self, name=None, /, *, A: float = 0.5):
        super().__init__(name)
        self.add("b1", Bucket(A=A))
        self.expose("a", self["b1"].port)


def test_word_models_register_list_show_and_check(make_plugin, capsys):
    from bondflow.testing import check_plugin

    make_plugin("chains", lambda register: register.component(Chain), "0.2")
    import bondflow.plugins as plugins

    assert plugins.get_component("Chain") is Chain
    assert main(["plugins"]) == 0
    assert "keywords: A = 0.5" in capsys.readouterr().out
    assert main(["plugins", "show", "Chain"]) == 0
    assert "Two buckets in a row" in capsys.readouterr().out
    report = check_plugin("chains")
    assert report.status("Chain", "construct") == {"ok"} and report.status("Chain", "docstring") == {"ok"}
