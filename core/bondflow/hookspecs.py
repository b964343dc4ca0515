"""The hook specifications of bondflow (pluggy), all in one module.

A plugin is a distribution with an entry point in the group ``bondflow`` whose value is its plugin module,
which implements the hooks below, marked with :data:`hookimpl`; and one entry point per component in
``bondflow.components`` that names the class it loads (the entry points specification,
https://packaging.python.org/en/latest/specifications/entry-points/), so that every name is known from
installed metadata without importing anything (see :mod:`bondflow.plugins` and docs/plugin-authors.md)::

    [project.entry-points.bondflow]
    heat = "bondflow_heat.plugin"

    [project.entry-points."bondflow.components"]
    HeatCapacity = "bondflow_heat.components:HeatCapacity"   # one line per component: what it loads

    [project.entry-points."bondflow.domains"]     # only for a plugin that adds a domain
    radiant = "bondflow_heat.plugin"

The core's own components register through the same path (:mod:`bondflow.builtins`).

A complete plugin module::

    from bondflow.hookspecs import hookimpl

    @hookimpl
    def bondflow_register(register):
        register.api(">=1.0,<2")               # the plugin API this plugin is written for
        register.domain(bondflow.Domain(...))  # optional: a new domain
        register.effect("radiation", "...")    # optional: an effect name scenes may select globally
        register.port_effect(...)              # optional: an effect for other plugins' components
"""

from __future__ import annotations

from typing import Callable, Iterable

import pluggy

PROJECT = "bondflow"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def bondflow_register(register) -> None:
    """Called once per plugin, when the first of its components is looked up, with a registrar
    (:class:`bondflow.plugins.Registrar`).

    ``register.api(spec)`` declares the range of the plugin API (:data:`bondflow.API_VERSION`) the plugin
    is written for, e.g. ``">=1.0,<2"``; a core outside it refuses the plugin at load, naming both.
    The components come from the plugin's ``bondflow.components`` entry points, each naming its class;
    ``register.component(cls, name=None)`` adds one that is not declared there (an in-process plugin's,
    or a name made at run time: it cannot be found before the plugin is loaded).
    ``register.domain(domain)`` adds a physical domain (a :class:`bondflow.Domain`).
    ``register.effect(name, description)`` declares an effect name that the plugin's components offer
    (each component still lists it in its ``effects``), so a scene that selects it for the whole model
    can be checked against what is installed.
    ``register.port_effect(effect)`` adds a cross-domain effect (:class:`bondflow.effects.PortEffect`):
    ports and equations that an effect of that name gives to components of any plugin.

    Return nothing. Nothing registered takes effect if the hook raises; the error is reported with the
    plugin's distribution name and version, and other plugins are unaffected. A component name claimed
    by two plugins is an error naming both distributions (for that name only).
    """


@hookspec
def bondflow_component_names() -> list[str]:
    """Optional: the component names this plugin registers, as a consistency check.

    Called right after :func:`bondflow_register`. The manager compares the list with the names the
    plugin provides (its entry points and what it registered), and reports any difference as a problem
    of the plugin (``bondflow plugins --load`` shows it; ``bondflow.testing.check_plugin`` fails on it).
    Never used for discovery, which must not import the plugin. A plugin whose entry points name its
    classes needs no such list (the shipped plugins have none). Return a list of names.
    """


def component_hooks(components: "Iterable[tuple[str, type]]") -> tuple[Callable[..., None], Callable[[], list[str]]]:
    """Both hooks for an in-process plugin that registers a fixed list of (name, component class) pairs
    (an installed plugin names its classes in its entry points instead)::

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
