"""The bondflow plugin module of bondflow-electrical (entry point ``bondflow: electrical``)."""

from __future__ import annotations

from bondflow import Component
from bondflow.hookspecs import hookimpl

from . import machines, mosfets, passive, semiconductors, sensors, sources, switches

#: Registered names that differ from the class name (``Ground`` is also a planar-mechanics name).
RENAMED = {"Ground": "ElectricalGround"}

#: Every registered component type, by its registered name.
COMPONENTS: dict[str, type] = {
    RENAMED.get(name, name): getattr(module, name)
    for module in (passive, sources, switches, semiconductors, mosfets, machines, sensors)
    for name in module.__all__
    if isinstance(getattr(module, name), type) and issubclass(getattr(module, name), Component)
    and name not in ("VoltageSource", "CurrentSource")
}


@hookimpl
def bondflow_register(register) -> None:
    """Register the electrical components (the domains they use are core domains)."""
    for name, cls in COMPONENTS.items():
        register.component(cls, name=name)


@hookimpl
def bondflow_component_names() -> list[str]:
    return sorted(COMPONENTS)
