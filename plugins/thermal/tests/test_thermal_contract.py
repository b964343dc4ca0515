"""The contract kit over every component (dimensions included), and the entry points against the classes."""

from pathlib import Path

import pytest

from bondflow import ModelError, plugins
from bondflow.testing import check_plugin, entry_point_problems
from bondflow_thermal import HeatCapacity, Radiation, components, sensors, sources


def test_check_plugin_passes_every_check():
    report = check_plugin("bondflow-thermal", domain="thermal")
    assert report.ok
    for name in ("HeatCapacity", "ThermalConductance", "Radiation", "HeatFlowSensor"):
        assert report.status(name, "energy") == {"ok"}, name
        assert report.status(name, "dimensions") == {"ok"}, name


def test_entry_points_name_every_component_class():
    assert entry_point_problems(Path(__file__).parents[1] / "pyproject.toml", (components, sources, sensors)) == []
    assert plugins.provider_of(HeatCapacity).distribution == "bondflow-thermal"
    assert plugins.provider_of("Radiation").api == ">=1.0,<2"


def test_bounds_are_declared():
    with pytest.raises(ModelError, match=r"parameter 'eps' = '1.5' .*expected eps in \(0, 1\]"):
        Radiation(eps="1.5").check_values()
    with pytest.raises(ModelError, match="expected c > 0"):
        HeatCapacity(c="-1 J/K").check_values()
