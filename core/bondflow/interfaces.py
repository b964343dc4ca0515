"""Partial bases that domain libraries build on: pins, a two-port element, and ideal sensors.

After the ``Interfaces`` packages of the Modelica Standard Library: what every two-pin (two-flange,
two-port) element and every ideal sensor shares is written once here, and a concrete component adds only
its law. The electrical, mechanical, hydraulic and thermal plugins build on these.

Which variable of a port is *across* (common to every port at one node: a potential, a pressure, a
temperature; in mechanics the velocity of a point) and which is *through* (summing to zero at a node: a
current, a volume flow, an entropy flow; in mechanics a force or torque) follows from the domain's node
junction (:attr:`bondflow.Domain.node`): a ``"0"`` node (efforts common) makes the effort the across
variable, a ``"1"`` node (flows common, mechanics) the flow. Port variables are power-in, as everywhere
in bondflow.
"""

from __future__ import annotations

from typing import Any

from .components import Component
from .ports import Power, Signal, get_domain

__all__ = ["pin", "across", "through", "TwoPort", "AcrossSensor", "ThroughSensor", "RelativeSensor"]


def pin(name: str, domain: str, doc: str = "") -> Power:
    """A port of ``domain`` that joins others at a point (``Power(..., pin=True)``): several meet through
    ``model.node(...)`` (the domain's node junction), and ``model.connect`` of two makes that node too."""
    if not doc:
        d = get_domain(domain)
        doc = f"{domain} port {name}: {d.effort_names[0]} [{d.effort_units[0]}], {d.flow_names[0]} " \
              f"[{d.flow_units[0]}] into the component"
    return Power(name, domain, doc, pin=True)


def _node(spec: Power) -> str:
    return get_domain(spec.domain).node if spec.domain else "0"


def across(s: Any, spec: Power) -> Any:
    """The across variable of port ``spec`` in the symbols ``s``: its effort at a ``"0"`` node, its flow
    at a ``"1"`` node (mechanics)."""
    ps = getattr(s, spec.name)
    return ps.e if _node(spec) == "0" else ps.f


def through(s: Any, spec: Power) -> Any:
    """The through variable of port ``spec`` (into the component): its flow at a ``"0"`` node, its effort
    at a ``"1"`` node (the force or torque on the component)."""
    ps = getattr(s, spec.name)
    return ps.f if _node(spec) == "0" else ps.e


def _power_ports(cls: type) -> list[Power]:
    return [p for p in cls.ports if isinstance(p, Power)]


def _output(cls: type) -> Signal:
    outs = [p for p in cls.ports if isinstance(p, Signal) and p.direction == "out"]
    if not outs:
        raise TypeError(f"{cls.__name__}: a sensor needs an output signal among its ports")
    return outs[0]


class TwoPort(Component):
    """Partial base of a two-port element that stores nothing: what enters at the first port leaves at the
    second, and the subclass writes its law in the across difference and the through value.

    Ports: the first two power ports the subclass declares (``ports = (pin("a", dom), pin("b", dom))``),
    of one domain.
    Equations: at a ``"0"`` node (electrical, hydraulic): ``a.f + b.f = 0``, then :meth:`law` in
    ``across = a.e - b.e`` (the drop from a to b: a voltage, a pressure drop) and ``through = a.f`` (the
    current or flow from a to b); at a ``"1"`` node (mechanics): ``a.e + b.e = 0`` (massless), then
    :meth:`law` in ``across = b.f - a.f`` (b's velocity relative to a's) and ``through = b.e`` (the force on
    the element at b: positive in tension).
    """

    def law(self, s: Any, across: Any, through: Any) -> list[Any]:
        """The element's own residuals (each = 0) in ``across`` and ``through`` (see the class doc)."""
        raise NotImplementedError(f"{type(self).__name__} defines no law")

    def equations(self, s: Any) -> list[Any]:
        a, b = _power_ports(type(self))[:2]
        pa, pb = getattr(s, a.name), getattr(s, b.name)
        if _node(a) == "0":
            return [pa.f + pb.f, *self.law(s, pa.e - pb.e, pa.f)]
        return [pa.e + pb.e, *self.law(s, pb.f - pa.f, pb.e)]


class AcrossSensor(Component):
    """Partial base of an ideal sensor of the across variable at one point (a potential, a pressure, a
    temperature, a velocity): it draws nothing.

    Ports: one power port, and an output signal.
    Equations: ``through = 0``; ``output = across``.
    """

    def equations(self, s: Any) -> list[Any]:
        port = _power_ports(type(self))[0]
        return [through(s, port), getattr(s, _output(type(self)).name) - across(s, port)]

    def energy(self, s: Any) -> int:
        return 0  # an ideal sensor takes no power


class ThroughSensor(Component):
    """Partial base of an ideal sensor in line between two ports (an ammeter, a flow meter, a force
    sensor): the across variable is the same at both ports, what enters at one leaves at the other.

    Ports: two power ports a, b (the first two declared) of one domain, and an output signal.
    Equations: ``across(a) = across(b)``; ``through(a) + through(b) = 0``; ``output = through(a)`` at a
    ``"0"`` node (the current or flow from a to b), ``output = through(b)`` at a ``"1"`` node (the force on
    the sensor at b, positive in tension).
    """

    def equations(self, s: Any) -> list[Any]:
        a, b = _power_ports(type(self))[:2]
        measured = through(s, a) if _node(a) == "0" else through(s, b)
        return [across(s, a) - across(s, b), through(s, a) + through(s, b),
                getattr(s, _output(type(self)).name) - measured]

    def energy(self, s: Any) -> int:
        return 0  # in line, no drop: the power in at one port leaves at the other


class RelativeSensor(TwoPort):
    """Partial base of an ideal sensor of the across difference between two ports (a voltmeter, a
    differential pressure gauge, a relative velocity sensor): it draws nothing.

    Ports: two power ports (as :class:`TwoPort`), and an output signal.
    Equations: those of :class:`TwoPort`, with the law ``through = 0``; ``output = across``.
    """

    def law(self, s: Any, across: Any, through: Any) -> list[Any]:
        return [through, getattr(s, _output(type(self)).name) - across]

    def energy(self, s: Any) -> int:
        return 0  # an ideal sensor takes no power
