"""Hydraulic ports and the partial bases every hydraulic component builds on.

A hydraulic port carries the pressure [Pa] at the port (gauge or absolute, as
long as one model is consistent; the library's defaults are gauge, tank = 0 Pa)
and the volume flow [m**3/s] *into* the component through the port (the core's
power-in convention: ``p * Q`` is hydraulic power into the component). Ports
at one point are joined with ``model.node(port1, port2, ...)`` (a 0-junction:
one pressure, flows sum to zero).

:class:`TwoPort` holds what every two-port restriction shares: ports ``a`` and
``b``, the volume balance ``a.f + b.f = 0`` and the flow ``Q = a.f`` from a to
b driven by ``dp = a.e - b.e``; a concrete element adds only its law.
"""

from __future__ import annotations

from typing import Any

import sympy

from bondflow import Component, Power
from bondflow.interfaces import TwoPort as _TwoPort

HYDRAULIC = "hydraulic"
TRANSLATIONAL = "translational"
ROTATIONAL = "rotational"


def hport(name: str, doc: str = "") -> Power:
    """A hydraulic port: effort = pressure [Pa], flow = volume flow into the component [m**3/s]."""
    return Power(name, HYDRAULIC, doc or f"port {name}: pressure [Pa], volume flow into the component [m**3/s]",
                 pin=True)


class OnePort(Component):
    """Partial base of one-port hydraulic components (sources, tanks, volumes, accumulators).

    Ports: port (hydraulic).
    """

    ports = (hport("port"),)


class TwoPort(_TwoPort):
    """Partial base of two-port restrictions (orifice, valves).

    Ports: a, b (hydraulic).
    Equations: ``a.f + b.f = 0`` (no storage), then the subclass's :meth:`law` in the pressure
    drop ``dp = a.e - b.e`` [Pa] and the flow ``Q = a.f`` [m**3/s] from a to b.
    """

    ports = (hport("a"), hport("b"))

    def law(self, s: Any, dp: Any, Q: Any) -> list[Any]:
        """The element's own residuals in dp [Pa] and Q [m**3/s] (the core's
        :class:`bondflow.interfaces.TwoPort` writes the volume balance)."""
        raise NotImplementedError(f"{type(self).__name__} defines no law")


def orifice_flow(Cd: Any, area: Any, rho: Any, dp: Any, dp_tr: Any) -> sympy.Expr:
    """Volume flow [m**3/s] through a sharp-edged orifice, smooth through dp = 0.

    Turbulent: Q = Cd A sqrt(2 |dp| / rho) sign(dp) (Merritt, *Hydraulic Control Systems*, 1967,
    eq. 3-7). Near zero flow the square root has an infinite slope; the law used here,
    Q = Cd A sqrt(2/rho) dp / (dp**2 + dp_tr**2)**(1/4), equals the turbulent law within 1 % for
    |dp| > 5 dp_tr and is linear (laminar) for |dp| << dp_tr, with a finite, continuous slope.
    """
    return Cd * area * sympy.sqrt(2 / rho) * dp / (dp ** 2 + dp_tr ** 2) ** sympy.Rational(1, 4)


__all__ = ["HYDRAULIC", "TRANSLATIONAL", "ROTATIONAL", "hport", "OnePort", "TwoPort", "orifice_flow"]
