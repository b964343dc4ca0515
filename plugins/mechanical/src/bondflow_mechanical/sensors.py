"""Ideal sensors: position, velocity and force (angle, speed and torque).

The one-flange sensors draw no force (``flange.e = 0``); the force sensor sits
in series (rigid, massless) and passes the force on.
"""

from __future__ import annotations

from bondflow import Signal, State
from bondflow.interfaces import AcrossSensor, ThroughSensor

from .interfaces import OneFlange, RotationalOneFlange, flange, rotational_flange

__all__ = ["PositionSensor", "VelocitySensor", "ForceSensor", "AngleSensor", "SpeedSensor", "TorqueSensor"]


class PositionSensor(OneFlange):
    """The position of a point, as the integral of its velocity.

    Ports: flange (translational); y (signal out, m).
    Parameters: none.
    States: x [m] = 0.0 (position; give the point's initial position).
    Effects: none.
    Equations: flange.e = 0; x' = flange.f; y = x.
    """

    ports = (flange("flange"), Signal("y", "out", "m", "position"))
    states = (State("x", "m", 0.0, "position"),)

    def equations(self, s):
        return [s.flange.e, s.der(s.x) - s.flange.f, s.y - s.x]


class VelocitySensor(AcrossSensor, OneFlange):
    """The velocity of a point.

    Ports: flange (translational); y (signal out, m/s).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.e = 0; y = flange.f.
    """

    ports = (flange("flange"), Signal("y", "out", "m/s", "velocity"))


class ForceSensor(ThroughSensor):
    """The force passed through a rigid massless link from a to b.

    Ports: a, b (translational flanges); y (signal out, N): b.e, positive when the link is in tension.
    Parameters: none.
    States: none.
    Effects: none.
    Equations: a.f = b.f; a.e + b.e = 0; y = b.e.
    """

    ports = (flange("a"), flange("b"), Signal("y", "out", "N", "force (tension positive)"))


class AngleSensor(RotationalOneFlange):
    """The angle of a shaft, as the integral of its angular velocity.

    Ports: flange (rotational); y (signal out, rad).
    Parameters: none.
    States: phi [rad] = 0.0 (angle).
    Effects: none.
    Equations: flange.e = 0; phi' = flange.f; y = phi.
    """

    ports = (rotational_flange("flange"), Signal("y", "out", "rad", "angle"))
    states = (State("phi", "rad", 0.0, "angle"),)

    def equations(self, s):
        return [s.flange.e, s.der(s.phi) - s.flange.f, s.y - s.phi]


class SpeedSensor(AcrossSensor, RotationalOneFlange):
    """The angular velocity of a shaft.

    Ports: flange (rotational); y (signal out, rad/s).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.e = 0; y = flange.f.
    """

    ports = (rotational_flange("flange"), Signal("y", "out", "rad/s", "angular velocity"))


class TorqueSensor(ThroughSensor):
    """The torque passed through a rigid massless shaft from a to b.

    Ports: a, b (rotational flanges); y (signal out, N*m): b.e.
    Parameters: none.
    States: none.
    Effects: none.
    Equations: a.f = b.f; a.e + b.e = 0; y = b.e.
    """

    ports = (rotational_flange("a"), rotational_flange("b"), Signal("y", "out", "N*m", "torque"))
