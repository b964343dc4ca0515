"""Pins and the partial bases every electrical component builds on.

A pin is an electrical power port whose effort is the pin's potential [V] and
whose flow is the current [A] flowing *into* the component through that pin
(the power-in convention of the core: ``e * f`` is power into the component).
Pins are joined with ``model.node(pin1, pin2, ...)`` (a 0-junction: common
potential, currents sum to zero) or, for exactly two pins, ``model.connect``.

:class:`TwoPin` holds what every two-pin element shares (pins ``p`` and ``n``,
the voltage ``v = p.e - n.e``, the current ``i = p.f`` through it from p to n,
and the current balance ``p.f + n.f = 0``), so a concrete two-pin adds only its
law in :meth:`TwoPin.law`.
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Power
from bondflow.interfaces import TwoPort

#: The domain name of every pin.
ELECTRICAL = "electrical"
#: The domain of the shaft of a machine (effort torque [N*m], flow angular velocity [rad/s]).
ROTATIONAL = "rotational"


def pin(name: str, doc: str = "") -> Power:
    """An electrical pin: effort = potential [V], flow = current into the component [A]."""
    return Power(name, ELECTRICAL, doc or f"pin {name}: potential [V], current into the component [A]", pin=True)


def flange(name: str, doc: str = "") -> Power:
    """A rotational flange: effort = torque on the component at the flange [N*m], flow = its speed [rad/s]."""
    return Power(name, ROTATIONAL, doc or f"flange {name}: torque on the component [N*m], speed [rad/s]", pin=True)


class OnePin(Component):
    """A component with a single pin ``p`` (e.g. the ground).

    Ports: p (electrical pin).
    """

    ports = (pin("p"),)


class TwoPin(TwoPort):
    """Partial base of two-pin elements: pins ``p`` and ``n``, one current through.

    Ports: p, n (electrical pins; effort = potential [V], flow = current into the pin [A]).
    Parameters, States: those of the subclass.
    Effects: those of the subclass.
    Equations: ``p.f + n.f = 0`` (the current entering at p leaves at n), then
    the subclass's :meth:`law` in terms of ``v = p.e - n.e`` [V] and ``i = p.f`` [A].
    """

    ports = (pin("p", "positive pin"), pin("n", "negative pin"))

    def law(self, s: Any, v: Any, i: Any) -> list[Any]:
        """The element's own residuals in the voltage v [V] and the current i [A] from p to n (the core's
        :class:`bondflow.interfaces.TwoPort` writes the current balance)."""
        raise NotImplementedError(f"{type(self).__name__} defines no law")


__all__ = ["ELECTRICAL", "ROTATIONAL", "pin", "flange", "OnePin", "TwoPin"]
