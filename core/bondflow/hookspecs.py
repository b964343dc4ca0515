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

import re
from typing import TYPE_CHECKING, Any
from collections.abc import Callable, Iterable

import pluggy

if TYPE_CHECKING:  # pragma: no cover
    from .plugins import PluginInfo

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


def api_hook(spec: str) -> Callable[..., None]:
    """The ``bondflow_register`` hook of a plugin whose components are all named by its entry points: it
    declares the range ``spec`` of the plugin API (:data:`bondflow.API_VERSION`) and nothing else::

        bondflow_register = api_hook(">=1.0,<2")
    """

    @hookimpl
    def bondflow_register(register) -> None:
        register.api(spec)

    return bondflow_register


def component_hooks(components: Iterable[tuple[str, type]]) -> tuple[Callable[..., None], Callable[[], list[str]]]:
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


class Registrar:
    """The ``register`` object a plugin's ``bondflow_register(register)`` hook receives.

    ``register.api(spec)``, ``register.component(cls, name=None)``, ``register.domain(domain)``,
    ``register.effect(name, description)``, ``register.port_effect(effect)``. Nothing takes effect until
    the hook returns without error.
    """

    def __init__(self, plugin: PluginInfo):
        self._plugin = plugin
        self.api_range: str | None = None
        self.components: dict[str, type] = {}
        self.domains: list[Any] = []
        self.effects: dict[str, str] = {}
        self.port_effects: list[Any] = []

    def api(self, spec: str) -> None:
        """Declare the range of the plugin API (:data:`bondflow.API_VERSION`) this plugin is written for,
        a PEP 440 specifier set such as ``">=1.0,<2"``. A core whose API lies outside refuses the plugin."""
        from .versions import check_spec

        self.api_range = check_spec(spec, f"{self._plugin.label}: register.api")

    def component(self, cls: type, name: str | None = None) -> type:
        """Make component type ``cls`` (a :class:`bondflow.Component` subclass, or a reusable word model: a
        :class:`bondflow.Model` subclass) available as ``name`` (default: ``cls.__name__``); returns ``cls``.
        An installed plugin names its classes in its entry points instead; this is for in-process
        plugins and for names made at run time."""
        from .components import Component
        from .models import Model

        who = self._plugin.label
        if not (isinstance(cls, type) and issubclass(cls, (Component, Model))):
            raise TypeError(f"{who}: register.component expects a bondflow.Component or bondflow.Model "
                            f"subclass, got {cls!r}")
        name = cls.__name__ if name is None else name
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", name):
            raise ValueError(f"{who}: component name {name!r} for {cls.__name__} must be an identifier "
                             f"(letters, digits, '_' and '.')")
        if name in self.components and self.components[name] is not cls:
            raise ValueError(f"{who}: registers two different classes as {name!r}: "
                             f"{self.components[name].__qualname__} and {cls.__qualname__}")
        self.components[name] = cls
        return cls

    def domain(self, domain: Any) -> Any:
        """Add a physical domain (a :class:`bondflow.Domain`); returns it."""
        from .ports import Domain

        if not isinstance(domain, Domain):
            raise TypeError(f"{self._plugin.label}: register.domain expects a bondflow.Domain, got {domain!r}")
        self.domains.append(domain)
        return domain

    def effect(self, name: str, description: str) -> None:
        """Declare an effect name this plugin's components understand (e.g. ``"gravity"``), so a scene
        that selects it globally can be checked; the components still list it in ``effects``."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self._plugin.label}: effect name must be a non-empty string, got {name!r}")
        self.effects[name] = str(description)

    def port_effect(self, effect: Any) -> Any:
        """Add a cross-domain effect (:class:`bondflow.effects.PortEffect`): the ports and equations an
        effect of its name gives to the components it applies to, whichever plugin they come from."""
        from .effects import PortEffect

        if not isinstance(effect, PortEffect):
            raise TypeError(f"{self._plugin.label}: register.port_effect expects a bondflow.effects.PortEffect, "
                            f"got {effect!r}")
        self.port_effects.append(effect)
        self.effects[effect.name] = effect.description
        return effect



#: every hook above, by name (a test checks each is documented and exercised)
HOOKS = ("bondflow_register", "bondflow_component_names")
