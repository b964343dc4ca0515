"""The plugin module registers every component of bondflow-joint."""

import bondflow.plugins as plugins
import bondflow_joint.plugin as plugin_module
from bondflow_joint import Revolute


def test_components_registered_by_name():
    installed = "joint" in {info.name for info in plugins.list_plugins()}
    if not installed:  # not pip-installed here: register the module in-process
        plugins.register_plugin(plugin_module, "joint-under-test")
    try:
        assert plugins.get_component("Revolute") is Revolute
        assert set(plugin_module.bondflow_component_names()) == {
            "Body", "PointMass", "Ground", "Revolute", "Prismatic", "Weld", "SpringDamper", "Torque", "Force",
            "PrescribedMotion", "PrescribedAngle", "FreeEnd"}
    finally:
        if not installed:
            plugins.unregister_plugin("joint-under-test")
