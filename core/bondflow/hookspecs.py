"""The hook specifications of bondflow (pluggy), all in one module.

A plugin is a distribution with an entry point in the group ``bondflow``
whose value is a module; that module implements the hooks below, marked with
:data:`hookimpl`. The core's own elementary components register through the
same hooks (:mod:`bondflow.builtins`).

A complete plugin module::

    import bondflow
    from bondflow.hookspecs import hookimpl

    class Heater(bondflow.Component):
        ...

    @hookimpl
    def bondflow_register(register):
        register.component(Heater)             # name defaults to the class name
        register.domain(bondflow.Domain(...))  # optional: a new domain
"""

from __future__ import annotations

import pluggy

PROJECT = "bondflow"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def bondflow_register(register) -> None:
    """Called once, when the plugin is first needed, with a registrar.

    ``register.component(cls, name=None)`` makes a component type available
    by ``name`` (default: the class name); ``register.domain(domain)`` adds a
    physical domain. Return nothing. Names must be unique across all plugins:
    a clash is an error that names both distributions.
    """


@hookspec
def bondflow_component_names() -> list[str]:
    """Optional: the component names this plugin provides, without importing its components.

    Discovery prefers the ``bondflow-components`` list in the distribution's
    metadata (see the plugin author guide); this hook is the fallback once the
    plugin module has been imported. Return a list of names.
    """
