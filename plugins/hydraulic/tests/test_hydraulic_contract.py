"""The contract kit over every component, and the registered names against pyproject.toml."""

import tomllib
from pathlib import Path

import pytest

from bondflow import ModelError
from bondflow.testing import check_components
from bondflow_hydraulic import Accumulator, Chamber
from bondflow.plugins import components_of

COMPONENTS = components_of("bondflow-hydraulic")


def test_every_component_passes_the_contract_kit():
    items = dict(COMPONENTS)
    items["Accumulator"] = Accumulator(Vf=1e-4)  # the gas law needs Vf < V0 at the sample points
    report = check_components(items, raise_on_failure=False)
    assert report.ok, "\n".join(map(str, report.failures))


def test_entry_points_name_every_component_class():
    from bondflow.testing import entry_point_problems
    from bondflow_hydraulic import components, sensors, sources

    pyproject = Path(__file__).parents[1] / "pyproject.toml"
    assert entry_point_problems(pyproject, (components, sources, sensors)) == []
    meta = tomllib.loads(pyproject.read_text())
    assert meta["project"]["entry-points"]["bondflow"] == {"hydraulic": "bondflow_hydraulic.plugin"}


def test_initial_pressure_becomes_the_strain_state():
    c = Chamber(p="150 bar", beta="1.5 GPa")
    assert c.values["strain"] == pytest.approx(1.5e7 / 1.5e9)
    with pytest.raises(ModelError, match="not both"):
        Chamber(p=1e5, strain=1e-4)
