"""Flanges and the partial bases every mechanical component builds on.

A flange is a mechanical power port. Its effort is the force [N] (torque
[N*m]) exerted *on the component* at that flange and its flow is the flange's
velocity [m/s] (angular velocity [rad/s]); ``e * f`` is then the power into
the component, the core's power-in convention.

Flanges at one point are joined with ``model.node(flange1, flange2, ...)``: a
1-junction (common velocity, forces on the joined components sum to zero,
which is Newton's third law). Join mechanical flanges with ``node`` even when
there are only two: a bare ``model.connect(a, b)`` bond makes the two flange
velocities opposite in sign, because a bond's flow counts into its head and
out of its tail.

:class:`TwoFlange` (and :class:`RotationalTwoFlange`) hold what every
two-flange element without mass shares: ports ``a`` and ``b``, the force
balance ``a.e + b.e = 0`` and the relative velocity ``v = b.f - a.f``; a
concrete element adds only its law in terms of ``v`` and ``f = b.e`` (the
force on the element at b: positive when the element is pulled apart, i.e. in
tension).
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Power
from bondflow.interfaces import TwoPort

TRANSLATIONAL = "translational"
ROTATIONAL = "rotational"


def flange(name: str, doc: str = "") -> Power:
    """A translational flange: effort = force on the component [N], flow = flange velocity [m/s]."""
    return Power(name, TRANSLATIONAL, doc or f"flange {name}: force on the component [N], velocity [m/s]", pin=True)


def rotational_flange(name: str, doc: str = "") -> Power:
    """A rotational flange: effort = torque on the component [N*m], flow = angular velocity [rad/s]."""
    return Power(name, ROTATIONAL, doc or f"flange {name}: torque on the component [N*m], angular velocity [rad/s]",
                 pin=True)


class OneFlange(Component):
    """Partial base of one-flange translational components (a mass, a fixed point, a source).

    Ports: flange (translational).
    """

    ports = (flange("flange"),)


class RotationalOneFlange(Component):
    """Partial base of one-flange rotational components (an inertia, a fixed point, a source).

    Ports: flange (rotational).
    """

    ports = (rotational_flange("flange"),)


class _TwoFlangeBase(TwoPort):
    def law(self, s: Any, v: Any, f: Any) -> list[Any]:
        """The element's own residuals in the relative velocity v = b.f - a.f and the force f = b.e (the
        core's :class:`bondflow.interfaces.TwoPort` writes the force balance a.e + b.e = 0)."""
        raise NotImplementedError(f"{type(self).__name__} defines no law")


class TwoFlange(_TwoFlangeBase):
    """Partial base of massless two-flange translational elements.

    Ports: a, b (translational flanges).
    Equations: ``a.e + b.e = 0`` (massless: the forces on the element balance), then the
    subclass's :meth:`law` in the relative velocity ``v = b.f - a.f`` [m/s] and the force
    ``f = b.e`` [N] (positive in tension).
    """

    ports = (flange("a"), flange("b"))


class RotationalTwoFlange(_TwoFlangeBase):
    """Partial base of massless two-flange rotational elements.

    Ports: a, b (rotational flanges).
    Equations: ``a.e + b.e = 0``, then the subclass's :meth:`law` in the relative angular
    velocity ``v = b.f - a.f`` [rad/s] and the torque ``f = b.e`` [N*m].
    """

    ports = (rotational_flange("a"), rotational_flange("b"))


__all__ = ["TRANSLATIONAL", "ROTATIONAL", "flange", "rotational_flange", "OneFlange", "RotationalOneFlange",
           "TwoFlange", "RotationalTwoFlange"]
