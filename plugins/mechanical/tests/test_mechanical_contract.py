"""The contract kit over every component, and the registered names against pyproject.toml."""

import tomllib
from pathlib import Path

import pytest

from bondflow import ModelError, UnitError
from bondflow.testing import check_components
from bondflow_mechanical import HardStop, Mass, NonlinearSpring, Spring
from bondflow.plugins import components_of

COMPONENTS = components_of("bondflow-mechanical")


def test_every_component_passes_the_contract_kit():
    items = dict(COMPONENTS)
    items["NonlinearSpring"] = NonlinearSpring(law="k*x + c*x**3", k=10.0, c=2.0)
    items["HardStop[upper]"] = HardStop(side="upper")
    items["Mass[gravity]"] = Mass(effects=["gravity"])
    report = check_components(items, raise_on_failure=False)
    assert report.ok, "\n".join(map(str, report.failures))


def test_entry_points_name_every_component_class():
    from bondflow.testing import entry_point_problems
    from bondflow_mechanical import components, sensors, sources

    pyproject = Path(__file__).parents[1] / "pyproject.toml"
    assert entry_point_problems(pyproject, (components, sources, sensors)) == []
    meta = tomllib.loads(pyproject.read_text())
    assert meta["project"]["entry-points"]["bondflow"] == {"mechanical": "bondflow_mechanical.plugin"}


def test_bad_values_are_named():
    with pytest.raises(UnitError, match="Spring: parameter 'k': expected units of N/m"):
        Spring(k="3 kg").check_values()
    with pytest.raises(ModelError, match=r"unknown parameter 'K'; it takes \['k', 'x'\]"):
        Spring(K=3.0)
    with pytest.raises(ModelError, match="unknown effect 'gravitation'"):
        Mass(effects=["gravitation"])
