"""The entry points of bondflow-joint name every component class, and the manager provides them."""

from pathlib import Path

import bondflow.plugins as plugins
from bondflow.testing import entry_point_problems
from bondflow_joint import Revolute, components, forces, joints, sources


def test_components_registered_by_name():
    assert plugins.get_component("Revolute") is Revolute
    assert set(plugins.components_of("bondflow-joint")) == {
        "Body", "PointMass", "Ground", "Revolute", "Prismatic", "Weld", "SpringDamper", "Torque", "Force",
        "PrescribedMotion", "PrescribedAngle", "FreeEnd"}
    assert entry_point_problems(Path(__file__).parents[1] / "pyproject.toml", (components, forces, joints, sources)) == []
