"""Thermal ports and the partial base of heat-exchanging two-ports.

A thermal port carries the temperature T [K] (absolute: the laws below need it) as its effort and the
entropy flow [W/K] *into* the component as its flow, so that effort times flow is the heat flow into the
component [W], the core's power-in convention (the core's ``thermal`` domain). Ports at one point are
joined with ``model.node(...)`` (a 0-junction: one temperature, entropy flows sum to zero).

:class:`HeatExchange` holds what every conductor between two ports shares: heat is conserved, entropy is
not. A heat flow Q [W] from a to b enters at a as the entropy flow Q/Ta and leaves at b as Q/Tb, so the
equations are ``Ta a.f = Q`` and ``Tb b.f = -Q``; the entropy produced, Q/Tb - Q/Ta, is >= 0 when the
heat flows from hot to cold (Karnopp, Margolis & Rosenberg, *System Dynamics*, 2012, ch. 12). A concrete
element adds only its heat flow law Q(Ta, Tb).
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Power
from bondflow.interfaces import pin

THERMAL = "thermal"


def tport(name: str, doc: str = "") -> Power:
    """A thermal port: effort = temperature [K], flow = entropy flow into the component [W/K]."""
    return pin(name, THERMAL, doc or f"port {name}: temperature [K], entropy flow into the component [W/K]")


class HeatExchange(Component):
    """Partial base of a heat flow Q from port a to port b (conduction, convection, radiation).

    Ports: a, b (thermal).
    Equations: ``a.e a.f = Q``; ``b.e b.f = -Q``, with the subclass's :meth:`heat_flow` Q [W] in the
    temperatures ``Ta = a.e``, ``Tb = b.e`` [K].
    """

    ports = (tport("a"), tport("b"))

    def heat_flow(self, s: Any, Ta: Any, Tb: Any) -> Any:
        """The heat flow from a to b [W], a sympy expression of the temperatures [K] and parameters."""
        raise NotImplementedError(f"{type(self).__name__} defines no heat flow")

    def equations(self, s: Any) -> list[Any]:
        q = self.heat_flow(s, s.a.e, s.b.e)
        return [s.a.e * s.a.f - q, s.b.e * s.b.f + q]

    def energy(self, s: Any) -> int:
        return 0  # heat is conserved: Ta a.f + Tb b.f = 0 (the entropy it produces is no energy lost)


__all__ = ["THERMAL", "tport", "HeatExchange"]
