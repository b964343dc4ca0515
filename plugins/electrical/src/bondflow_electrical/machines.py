"""Electromechanical converters and machines: the EMF (an electrical-rotational
gyrator), a rotor (inertia with viscous friction) and the DC motor word model.

A rotational flange follows the mechanical-library convention: effort = torque
on the component at the flange [N*m], flow = the flange's angular velocity
[rad/s] (power in = torque * speed). Two flanges on one shaft are joined with
``model.node(f1, f2, ...)`` (a 1-junction: common speed, torques on the
components sum to zero), never with a bare ``connect``.
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Model, Param, State

from .interfaces import flange, pin
from .passive import Inductor, Resistor


class EMF(Component):
    """Ideal electromechanical converter (a gyrator between pins and a flange).

    Ports: p, n (pins); flange (rotational).
    Parameters: k [N*m/A] = 0.05 (torque constant = back-emf constant in V*s/rad).
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.e - n.e = k w`` with ``w = flange.f``;
    ``flange.e = -k i`` with ``i = p.f`` (the torque k i acts on the load, so
    ``v i + flange.e w = 0``: lossless).
    """

    ports = (pin("p"), pin("n"), flange("flange"))
    parameters = (Param("k", "N*m/A", 0.05, "torque constant (= back-emf constant, V*s/rad)"),)

    def equations(self, s):
        return [s.p.f + s.n.f, s.p.e - s.n.e - s.k * s.flange.f, s.flange.e + s.k * s.p.f]

    def energy(self, s):
        return 0  # lossless


class Rotor(Component):
    """A rigid rotor with viscous friction to the housing, flanges a and b on one shaft.

    Ports: a, b (rotational flanges).
    Parameters: J [kg*m**2] = 1e-3 (moment of inertia); d [N*m*s/rad] = 0 (viscous friction coefficient).
    States: w [rad/s] = 0 (speed).
    Effects: none.
    Equations: ``a.f = w``; ``b.f = w``; ``J w' = a.e + b.e - d w``.
    """

    ports = (flange("a"), flange("b"))
    parameters = (Param("J", "kg*m**2", 1e-3, "moment of inertia", bounds=">0"),
                  Param("d", "N*m*s/rad", 0.0, "viscous friction coefficient", bounds=">=0"))
    states = (State("w", "rad/s", 0.0, "speed"),)

    def equations(self, s):
        return [s.a.f - s.w, s.b.f - s.w, s.J * s.der(s.w) - s.a.e - s.b.e + s.d * s.w]

    def energy(self, s):
        return s.J * s.w**2 / 2

    def dissipation(self, s):
        return s.d * s.w**2


class DCMotor(Component):
    """Permanent-magnet DC motor as one component (the same equations as :class:`DCMotorModel`).

    Ports: p, n (armature pins); flange (rotational: torque on the motor at the
    flange [N*m], shaft speed [rad/s]).
    Parameters: R [ohm] = 1 (armature resistance); L [H] = 1e-3 (armature inductance);
    k [N*m/A] = 0.05 (torque and back-emf constant, V*s/rad); J [kg*m**2] = 1e-4 (rotor inertia);
    b [N*m*s/rad] = 1e-5 (viscous friction).
    States: i [A] = 0 (armature current p -> n); w [rad/s] = 0 (shaft speed).
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.f = i``; ``L i' = (p.e - n.e) - R i - k w``;
    ``J w' = k i - b w + flange.e``; ``flange.f = w``.
    Unloaded, at a constant voltage V the speed settles at ``k V / (R b + k^2)``, with
    the mechanical time constant ``J R / (R b + k^2)`` when L / R is much smaller.
    """

    ports = (pin("p"), pin("n"), flange("flange"))
    parameters = (Param("R", "ohm", 1.0, "armature resistance", bounds=">=0"),
                  Param("L", "H", 1e-3, "armature inductance", bounds=">0"),
                  Param("k", "N*m/A", 0.05, "torque constant (= back-emf constant, V*s/rad)"),
                  Param("J", "kg*m**2", 1e-4, "rotor moment of inertia", bounds=">0"),
                  Param("b", "N*m*s/rad", 1e-5, "viscous friction coefficient", bounds=">=0"))
    states = (State("i", "A", 0.0, "armature current p -> n"), State("w", "rad/s", 0.0, "shaft speed"))

    def equations(self, s):
        v = s.p.e - s.n.e
        return [s.p.f + s.n.f, s.p.f - s.i, s.flange.f - s.w,
                s.L * s.der(s.i) - v + s.R * s.i + s.k * s.w,
                s.J * s.der(s.w) - s.k * s.i + s.b * s.w - s.flange.e]

    def energy(self, s):
        return s.L * s.i**2 / 2 + s.J * s.w**2 / 2

    def dissipation(self, s):
        return s.R * s.i**2 + s.b * s.w**2


class DCMotorModel(Model):
    """Permanent-magnet DC motor (word model of library parts; not a registered component,
    as the registry holds components; use :class:`DCMotor` in scenes).

    Ports: p, n (armature pins); flange (rotational: torque on the motor at the
    flange [N*m], shaft speed [rad/s]).
    Parameters (keywords; floats SI, or quantities/strings with units):
    R [ohm] = 1 (armature resistance); L [H] = 1e-3 (armature inductance);
    k [N*m/A] = 0.05 (torque and back-emf constant); J [kg*m**2] = 1e-4 (rotor inertia);
    b [N*m*s/rad] = 1e-5 (viscous friction); i0 [A] = 0, w0 [rad/s] = 0 (initial current, speed).
    States: ``inductance.i`` [A] (armature current), ``rotor.w`` [rad/s] (speed).
    Effects: none.
    Inside: p -> resistance (Resistor) -> inductance (Inductor) -> emf (EMF) -> n;
    emf.flange and rotor.a on one shaft; rotor.b is the flange.
    Equations: ``L i' = v - R i - k w``; ``J w' = k i - b w + flange.e``; ``flange.f = w``.
    Unloaded, at a constant voltage V the speed settles at ``k V / (R b + k^2)``, with
    the mechanical time constant ``J R / (R b + k^2)`` when L / R is much smaller.
    """

    def __init__(self, name: str | None = None, /, *, R: Any = 1.0, L: Any = 1e-3, k: Any = 0.05,
                 J: Any = 1e-4, b: Any = 1e-5, i0: Any = 0.0, w0: Any = 0.0) -> None:
        super().__init__(name)
        self.add("resistance", Resistor(R=R))
        self.add("inductance", Inductor(L=L, i=i0))
        self.add("emf", EMF(k=k))
        self.add("rotor", Rotor(J=J, d=b, w=w0))
        self.connect(self.resistance.n, self.inductance.p)
        self.connect(self.inductance.n, self.emf.p)
        self.node(self.emf.flange, self.rotor.a, name="shaft")
        self.expose("p", self.resistance.p)
        self.expose("n", self.emf.n)
        self.expose("flange", self.rotor.b)


__all__ = ["EMF", "Rotor", "DCMotor", "DCMotorModel"]
