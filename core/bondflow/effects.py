"""Cross-domain effects: ports and equations that an effect gives to components of any plugin.

An ordinary effect is a component's own (its ``effects`` dict names it, its ``equations`` read
``s.effects``). A :class:`PortEffect` is written once and given to many components, whichever plugin they
come from: when a scene switches it on for a component, the component gets the effect's ports and their
equations, and nothing else changes; when it is off, the component is exactly as without it (the same
kernel: an effect is part of a component type's key, so nothing is derived or compiled for it).

A component takes a port effect in one of two ways:

* its class lists the effect object among its effects (``effects = {"thermal": HEAT_PORT}``): the plugin
  that owns the component opts in;
* the effect's ``applies_to(cls)`` says so: a plugin offers the effect for another plugin's components
  without editing them (registered in its hook with ``register.port_effect(effect)``; it applies once
  that plugin is loaded).

The core's one port effect is :data:`HEAT_PORT` (``thermal``): a heat port on a dissipative component,
through which the power it dissipates leaves as heat, so that an electrical resistor, a mechanical damper
or a hydraulic orifice heats a thermal network (the thermal domain: temperature [K] times entropy flow
[W/K] is a power). The component's ``dissipation(s)`` [W] is the heat; with the effect on the component
dissipates nothing itself (the contract kit's energy check then counts the heat port as a port like any
other): the heat port's equation ``heat.e * heat.f + dissipation = 0`` is the RS element of thermal bond
graphs (Karnopp, Margolis & Rosenberg, *System Dynamics*, 5th ed., 2012, section 12.3; Thoma 1975).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any
from collections.abc import Callable

from .ports import Power

if TYPE_CHECKING:  # pragma: no cover
    from .components import Component, Symbols

__all__ = ["PortEffect", "HEAT_PORT", "register", "unregister_from", "port_effect", "port_effects_for",
           "offered"]


@dataclass(frozen=True, eq=False)
class PortEffect:
    """An effect that adds power ports, and one equation per added port, to the components it applies to.

    ``name``: the effect's name in scenes (``effects = ["thermal"]``); ``description``: one line (what
    ``str()`` gives, so it reads as any effect's description); ``ports``: the :class:`~bondflow.Power`
    ports added; ``equations(component, s) -> list``: the added residuals (sympy, = 0), one per added port,
    in the symbols ``s`` of the component's :meth:`~bondflow.Component.equations` (the added ports are
    ``s.<port>``); ``dissipation(component, s)``: the component's dissipation [W] while the effect is on
    (None: unchanged), for the energy bookkeeping of the contract kit; ``applies_to(cls) -> bool``: the
    component classes of other plugins it is offered to (None: only those that list it); ``doc``: the
    added equations as text, for the components' documentation.
    """

    name: str
    description: str
    ports: tuple[Power, ...]
    equations: Callable[[Component, Symbols], list[Any]]
    dissipation: Callable[[Component, Symbols], Any] | None = None
    applies_to: Callable[[type], bool] | None = None
    doc: str = ""
    #: the modules whose source fixes the equations (the disk cache's key of a kernel includes them)
    modules: tuple[str, ...] = field(default=())

    def __str__(self) -> str:
        return self.description

    def offered_to(self, cls: type) -> bool:
        """Whether components of class ``cls`` take this effect (listed by the class, or ``applies_to``)."""
        own = getattr(cls, "effects", {}) or {}
        if own.get(self.name) is self:
            return True
        if self.name in own or self.applies_to is None:
            return False  # (a component's own effect of the same name is its own)
        try:
            return bool(self.applies_to(cls))
        except Exception:  # noqa: BLE001 - a predicate that fails offers nothing
            return False


def _heat_equations(comp: Any, s: Any) -> list[Any]:
    dissipation = getattr(comp, "dissipation", None)
    if not callable(dissipation):
        from .components import ModelError

        raise ModelError(f"{type(comp).__name__}: the effect 'thermal' gives a heat port to a component that "
                         f"dissipates power, and this one defines no dissipation(s)")
    return [s.heat.e * s.heat.f + dissipation(s)]


#: The core's heat port (effect ``thermal``): port ``heat`` (thermal: temperature [K], entropy flow into the
#: component [W/K]) with ``heat.e * heat.f + dissipation = 0``: the power the component dissipates leaves
#: there as heat at the port's temperature.
HEAT_PORT = PortEffect(
    "thermal", "a heat port 'heat' (thermal): the power the component dissipates leaves there as heat",
    (Power("heat", "thermal", "heat port: temperature [K], entropy flow into the component [W/K]"),),
    _heat_equations, dissipation=lambda comp, s: 0,
    doc="heat.e * heat.f + dissipation = 0 (the dissipated power leaves as heat through port heat)",
    modules=(__name__,))

#: effect name -> (effect, the label of the plugin that registered it; None for the core's)
_REGISTRY: dict[str, list[tuple[PortEffect, str | None]]] = {HEAT_PORT.name: [(HEAT_PORT, None)]}
#: bumped by every change of the registry (what components cache per class is keyed by it)
VERSION = [0]


def register(effect: PortEffect, owner: str | None) -> None:
    """Make ``effect`` known (the plugin manager calls it for ``register.port_effect``); ``owner`` is the
    registering plugin's label, removed again with :func:`unregister_from`."""
    entries = _REGISTRY.setdefault(effect.name, [])
    if not any(e is effect for e, _ in entries):
        entries.append((effect, owner))
        VERSION[0] += 1


def unregister_from(owner: str) -> None:
    """Forget the effects plugin ``owner`` registered (not the core's)."""
    for name in list(_REGISTRY):
        kept = [(e, o) for e, o in _REGISTRY[name] if o is None or o != owner]
        if len(kept) != len(_REGISTRY[name]):
            VERSION[0] += 1
        _REGISTRY[name] = kept
        if not kept:
            del _REGISTRY[name]


def port_effect(cls: type, name: str) -> PortEffect | None:
    """The port effect ``name`` that components of ``cls`` take, or None (none, or a component's own)."""
    own = (getattr(cls, "effects", {}) or {}).get(name)
    if isinstance(own, PortEffect):
        return own
    if own is not None:
        return None
    for effect, _ in _REGISTRY.get(name, ()):
        if effect.offered_to(cls):
            return effect
    return None


def port_effects_for(cls: type, active: frozenset[str] | set[str]) -> tuple[PortEffect, ...]:
    """The port effects among ``active`` that components of ``cls`` take, in name order."""
    out = []
    for name in sorted(active):
        effect = port_effect(cls, name)
        if effect is not None:
            out.append(effect)
    return tuple(out)


def offered(cls: type) -> dict[str, str]:
    """The port effects offered to ``cls`` by other plugins (``applies_to``): name -> description."""
    own = getattr(cls, "effects", {}) or {}
    out: dict[str, str] = {}
    for name, entries in _REGISTRY.items():
        for effect, _ in entries:
            if name not in own and effect.applies_to is not None and effect.offered_to(cls):
                out[name] = effect.description
                break
    return out
