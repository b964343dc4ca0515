"""Power and control ports, and the physical domains that power ports carry.

A power port carries n effort/flow pairs of one domain (n = 1 for most; the
planar domain carries (Fx, Fy, M) with (vx, vy, w)). Port variables follow the
*power-in* convention: e . f is the power flowing into the component. A control
(signal) port carries one real signal, in or out, with a unit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:  # pragma: no cover
    from .components import Component


@dataclass(frozen=True)
class Domain:
    """A physical domain: names and SI units of its effort and flow components.

    ``effort_units[i]`` and ``flow_units[i]`` belong to pair i; the product of
    the two is a power (W) for every pair.
    """

    name: str
    effort_names: tuple[str, ...]
    effort_units: tuple[str, ...]
    flow_names: tuple[str, ...]
    flow_units: tuple[str, ...]
    #: the junction that joins several ports at one point of the system: "0" where the effort is the
    #: across variable (a node of common voltage or pressure), "1" where the flow is (a point of common
    #: velocity in mechanics)
    node: str = "0"

    @property
    def size(self) -> int:
        return len(self.effort_units)


DOMAINS: dict[str, Domain] = {}


def register_domain(domain: Domain) -> Domain:
    """Make a domain known by its name. Registering the same definition twice is harmless."""
    old = DOMAINS.get(domain.name)
    if old is not None and old != domain:
        raise ValueError(f"domain {domain.name!r} is already registered with other units: {old}")
    DOMAINS[domain.name] = domain
    return domain


def scalar_domain(name: str, effort: str, effort_unit: str, flow: str, flow_unit: str, node: str = "0") -> Domain:
    return Domain(name, (effort,), (effort_unit,), (flow,), (flow_unit,), node)


for _d in (
    scalar_domain("electrical", "voltage", "V", "current", "A"),
    scalar_domain("translational", "force", "N", "velocity", "m/s", "1"),
    scalar_domain("rotational", "torque", "N*m", "angular velocity", "rad/s", "1"),
    scalar_domain("hydraulic", "pressure", "Pa", "volume flow", "m**3/s"),
    scalar_domain("thermal", "temperature", "K", "entropy flow", "W/K"),
    Domain("planar", ("Fx", "Fy", "M"), ("N", "N", "N*m"), ("vx", "vy", "w"), ("m/s", "m/s", "rad/s"), "1"),
):
    register_domain(_d)


def get_domain(name: str, where: str = "") -> Domain:
    try:
        return DOMAINS[name]
    except KeyError:
        pass
    from . import plugins  # a plugin may declare the domain (entry-point group bondflow.domains): load it

    if plugins.load_domain(name) and name in DOMAINS:
        return DOMAINS[name]
    known = ", ".join(sorted(DOMAINS))
    raise KeyError(f"{where}unknown domain {name!r}; known domains: {known}") from None


@dataclass(frozen=True)
class Power:
    """Declaration of a power port.

    ``domain=None`` makes the port generic (the elementary components): its
    domain is taken from what it is bonded to. ``size`` is checked against the
    domain's number of pairs; a generic port takes its size from the bond.
    """

    name: str
    domain: str | None = None
    doc: str = ""
    #: a pin or flange (Modelica-like): its flow is the velocity of a point, so two of them joined directly
    #: meet at a point (the domain's node junction), not through a bond (equal efforts, opposite flows)
    pin: bool = False

    kind: Literal["power"] = field(default="power", init=False)


@dataclass(frozen=True)
class Signal:
    """Declaration of a control port: one real signal, ``"in"`` or ``"out"``, with an SI unit. The unit may
    name the component's generic power ports' units (``"{port.e}"``: an effort sensor's output), filled in
    when the model is compiled."""

    name: str
    direction: Literal["in", "out"]
    unit: str = ""
    doc: str = ""

    kind: Literal["signal"] = field(default="signal", init=False)


PortSpec = Power | Signal


class PortRef:
    """A port of one component instance (what a model connects)."""

    __slots__ = ("owner", "name", "_spec")

    def __init__(self, owner: Component, name: str, spec: PortSpec | None = None):
        self.owner = owner
        self.name = name
        self._spec = spec

    @property
    def spec(self) -> PortSpec:
        if self._spec is None:
            self._spec = self.owner.port_spec(self.name)
        return self._spec

    @property
    def path(self) -> str:
        return f"{self.owner.path}.{self.name}" if self.owner.path else self.name

    def __repr__(self) -> str:
        return f"<port {self.path}>"
