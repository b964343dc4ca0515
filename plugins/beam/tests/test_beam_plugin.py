"""The plugin module registers the beam element and the two word models."""

import bondflow.plugins as plugins
import bondflow_beam.plugin as plugin_module
from bondflow_beam import Beam, BeamElement, Link


def test_components_registered_by_name():
    installed = "beam" in {info.name for info in plugins.list_plugins()}
    if not installed:  # not pip-installed here: register the module in-process
        plugins.register_plugin(plugin_module, "beam-under-test")
    try:
        assert plugins.get_component("BeamElement") is BeamElement
        assert plugins.get_component("Beam") is Beam
        assert plugins.get_component("Link") is Link
    finally:
        if not installed:
            plugins.unregister_plugin("beam-under-test")
