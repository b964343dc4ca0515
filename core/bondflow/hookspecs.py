"""The hook specifications of bondflow (pluggy), all in one module.

A plugin is a distribution with an entry point in the group ``bondflow`` whose value is a module;
that module implements the hooks below, marked with :data:`hookimpl`. The names it provides are
declared as entry points too, so they can be listed without importing the plugin (see
:mod:`bondflow.plugins` and docs/plugin-authors.md)::

    [project.entry-points.bondflow]
    thermal = "bondflow_thermal.plugin"

    [project.entry-points."bondflow.components"]
    HeatCapacity = "bondflow_thermal.plugin"      # one line per component name

    [project.entry-points."bondflow.domains"]     # only for a plugin that adds a domain
    heat = "bondflow_thermal.plugin"

The core's own elementary components register through the same hook (:mod:`bondflow.builtins`).

A complete plugin module::

    import bondflow
    from bondflow.hookspecs import hookimpl

    class Heater(bondflow.Component):
        ...

    @hookimpl
    def bondflow_register(register):
        register.component(Heater)             # name defaults to the class name
        register.domain(bondflow.Domain(...))  # optional: a new domain
        register.effect("radiation", "...")    # optional: an effect name scenes may select globally
"""

from __future__ import annotations

from typing import Callable, Iterable

import pluggy

PROJECT = "bondflow"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def bondflow_register(register) -> None:
    """Called once per plugin, when the first of its components is looked up, with a registrar.

    ``register.component(cls, name=None)`` makes a :class:`bondflow.Component` subclass (or a reusable
    word model, a :class:`bondflow.Model` subclass) available by ``name`` (default: the class name); every name should also be declared as an entry point in the
    group ``bondflow.components``, or it cannot be found before the plugin is loaded.
    ``register.domain(domain)`` adds a physical domain (a :class:`bondflow.Domain`).
    ``register.effect(name, description)`` declares an effect name that the plugin's components offer
    (each component still lists it in its ``effects``), so a scene that selects it for the whole model
    can be checked against what is installed.

    Return nothing. Nothing registered takes effect if the hook raises; the error is reported with the
    plugin's distribution name and version, and other plugins are unaffected. A component name claimed
    by two plugins is an error naming both distributions (for that name only).
    """


@hookspec
def bondflow_component_names() -> list[str]:
    """Optional: the component names this plugin registers, as a consistency check.

    Called right after :func:`bondflow_register`. The manager compares the list with the names the
    plugin registered and with its ``bondflow.components`` entry points, and reports any difference
    as a problem of the plugin (``bondflow plugins`` shows it; ``bondflow.testing.check_plugin`` fails
    on it). Never used for discovery, which must not import the plugin. Return a list of names.
    """


def component_hooks(components: "Iterable[tuple[str, type]]") -> tuple[Callable[..., None], Callable[[], list[str]]]:
    """Both hooks for a plugin that registers a fixed list of (name, component class) pairs::

        COMPONENTS = (("Spring", Spring), ("Damper", Damper))
        bondflow_register, bondflow_component_names = component_hooks(COMPONENTS)
    """
    pairs = tuple(components)

    @hookimpl
    def bondflow_register(register) -> None:
        for name, cls in pairs:
            register.component(cls, name)

    @hookimpl
    def bondflow_component_names() -> list[str]:
        return [name for name, _ in pairs]

    return bondflow_register, bondflow_component_names


#: every hook above, by name (a test checks each is documented and exercised)
HOOKS = ("bondflow_register", "bondflow_component_names")
