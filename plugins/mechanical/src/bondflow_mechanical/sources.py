"""Force, velocity, torque and speed sources (constant, or from a control signal).

A force source applies its force F to the point it is joined to: the force on
the source itself is -F (``flange.e = -F``). A velocity source imposes the
velocity of its flange (``flange.f = v``); with an inertia on the same point
this is a constraint of index two, which the solver handles.
"""

from __future__ import annotations

from bondflow import Param, Signal

from .interfaces import OneFlange, RotationalOneFlange, flange, rotational_flange

__all__ = ["ConstantForce", "ForceSource", "ConstantVelocity", "VelocitySource", "ConstantTorque", "TorqueSource",
           "ConstantSpeed", "SpeedSource"]


class ConstantForce(OneFlange):
    """A constant force on the point the flange is joined to.

    Ports: flange (translational).
    Parameters: F [N] = 0.0 (force along the axis).
    States: none.
    Effects: none.
    Equations: flange.e = -F.
    """

    parameters = (Param("F", "N", 0.0, "force applied along the axis"),)

    def equations(self, s):
        return [s.flange.e + s.F]


class ForceSource(OneFlange):
    """A force set by a control signal.

    Ports: flange (translational); u (signal in, N): the force applied along the axis.
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.e = -u.
    """

    ports = (flange("flange"), Signal("u", "in", "N", "force applied"))

    def equations(self, s):
        return [s.flange.e + s.u]


class ConstantVelocity(OneFlange):
    """A constant velocity imposed on a point (a conveyor belt, a driven slider).

    Ports: flange (translational).
    Parameters: v [m/s] = 0.0 (velocity).
    States: none.
    Effects: none.
    Equations: flange.f = v.
    """

    parameters = (Param("v", "m/s", 0.0, "imposed velocity"),)

    def equations(self, s):
        return [s.flange.f - s.v]


class VelocitySource(OneFlange):
    """A velocity set by a control signal.

    Ports: flange (translational); u (signal in, m/s).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.f = u.
    """

    ports = (flange("flange"), Signal("u", "in", "m/s", "imposed velocity"))

    def equations(self, s):
        return [s.flange.f - s.u]


class ConstantTorque(RotationalOneFlange):
    """A constant torque on the shaft the flange is joined to.

    Ports: flange (rotational).
    Parameters: tau [N*m] = 0.0 (torque).
    States: none.
    Effects: none.
    Equations: flange.e = -tau.
    """

    parameters = (Param("tau", "N*m", 0.0, "torque applied"),)

    def equations(self, s):
        return [s.flange.e + s.tau]


class TorqueSource(RotationalOneFlange):
    """A torque set by a control signal.

    Ports: flange (rotational); u (signal in, N*m).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.e = -u.
    """

    ports = (rotational_flange("flange"), Signal("u", "in", "N*m", "torque applied"))

    def equations(self, s):
        return [s.flange.e + s.u]


class ConstantSpeed(RotationalOneFlange):
    """A constant angular velocity imposed on a shaft (an ideal motor).

    Ports: flange (rotational).
    Parameters: w [rad/s] = 0.0 (angular velocity).
    States: none.
    Effects: none.
    Equations: flange.f = w.
    """

    parameters = (Param("w", "rad/s", 0.0, "imposed angular velocity"),)

    def equations(self, s):
        return [s.flange.f - s.w]


class SpeedSource(RotationalOneFlange):
    """An angular velocity set by a control signal.

    Ports: flange (rotational); u (signal in, rad/s).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.f = u.
    """

    ports = (rotational_flange("flange"), Signal("u", "in", "rad/s", "imposed angular velocity"))

    def equations(self, s):
        return [s.flange.f - s.u]
