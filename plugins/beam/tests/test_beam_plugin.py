"""The plugin provides the beam element and the two word models, named by its entry points."""

from pathlib import Path

import bondflow.plugins as plugins
from bondflow.testing import entry_point_problems
from bondflow_beam import Beam, BeamElement, Link, components


def test_components_registered_by_name():
    assert plugins.get_component("BeamElement") is BeamElement
    assert plugins.get_component("Beam") is Beam
    assert plugins.get_component("Link") is Link
    assert entry_point_problems(Path(__file__).parents[1] / "pyproject.toml", (components,)) == []
