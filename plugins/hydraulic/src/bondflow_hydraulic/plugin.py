"""The bondflow plugin module of bondflow-hydraulic: registers every component by its class name."""

from __future__ import annotations

from bondflow.hookspecs import component_hooks

from . import components, sensors, sources

#: every registered component, in the order ``bondflow plugins`` lists them; the same names are
#: declared in pyproject.toml (``bondflow.components`` entry points), and a test checks they agree
COMPONENTS = tuple((name, getattr(mod, name)) for mod in (components, sources, sensors) for name in mod.__all__)
NAMES = tuple(name for name, _ in COMPONENTS)

bondflow_register, bondflow_component_names = component_hooks(COMPONENTS)
