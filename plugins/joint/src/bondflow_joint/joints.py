"""Planar joints between two points: revolute, prismatic, fixed (weld).

A joint's ports a and b are each joined (``model.node``) to one body point.
Efforts are the forces and moments *on the joint* from each side; the joint is
massless, so they balance. Each kinematic relation is at velocity level.
"""

from __future__ import annotations

import sympy

from bondflow import Component, Param, Power, State

_FRICTION = (Param("c", "N*m*s/rad", 0.0, "viscous friction coefficient", effect="friction", bounds=">=0"),
             Param("Tc", "N*m", 0.0, "Coulomb friction torque", effect="friction", bounds=">=0"),
             Param("w_s", "rad/s", 1e-3, "velocity scale of the smoothed Coulomb law", effect="friction", bounds=">0"))


class Revolute(Component):
    """A revolute joint (pin): the two points move together, the bodies turn freely.

    Ports
        a, b (planar): force/moment on the joint from the body at a (b), velocity of that point.
    Parameters
        c [N m s/rad], Tc [N m], w_s [rad/s]: friction (effect ``friction``).
    States
        Ef [J]: energy dissipated by friction (effect ``friction``).
    Effects
        friction: M = c (w_a - w_b) + Tc tanh((w_a - w_b) / w_s) resists the relative rotation.
    Equations
        v_a = v_b (x and y); F_a + F_b = 0; M_a = M_f, M_b = -M_f (M_f = 0 without friction);
        Ef' = M_f (w_a - w_b).
    """

    ports = (Power("a", "planar"), Power("b", "planar"))
    parameters = _FRICTION
    states = (State("Ef", "J", 0.0, "energy dissipated by friction", effect="friction"),)
    effects = {"friction": "viscous plus smoothed Coulomb friction torque"}

    def equations(self, s):
        a, b = s.a, s.b
        eqs = [a.f[0] - b.f[0], a.f[1] - b.f[1], a.e[0] + b.e[0], a.e[1] + b.e[1]]
        if "friction" in s.effects:
            dw = a.f[2] - b.f[2]
            mf = s.c * dw + s.Tc * sympy.tanh(dw / s.w_s)
            return eqs + [a.e[2] - mf, b.e[2] + mf, s.der(s.Ef) - mf * dw]
        return eqs + [a.e[2], b.e[2]]

    def energy_terms(self, get):
        if "friction" in self.active_effects:
            return {"dissipated": get("Ef")}
        return {}


class Weld(Component):
    """A fixed joint: the two points move as one rigid point (a planar 1-junction as a component).

    Ports
        a, b (planar).
    Parameters
        none.
    States
        none.
    Effects
        none.
    Equations
        v_a = v_b, w_a = w_b; F_a + F_b = 0, M_a + M_b = 0.
    """

    ports = (Power("a", "planar"), Power("b", "planar"))

    def equations(self, s):
        a, b = s.a, s.b
        return [a.f[k] - b.f[k] for k in range(3)] + [a.e[k] + b.e[k] for k in range(3)]


class Prismatic(Component):
    """A prismatic joint: point b slides along an axis fixed in the body at a; no relative rotation.

    The axis passes through point a with global angle phi (phi(0) = its initial value; it turns with
    body a); s is the position of b along it (b = a + s t, t = (cos phi, sin phi)).

    Ports
        a, b (planar).
    Parameters
        c [N s/m]: viscous friction along the axis (effect ``friction``).
    States
        phi [rad]: axis angle; s [m]: slider position; Ef [J] friction energy (effect ``friction``).
    Effects
        friction: axial force c s' resists the sliding.
    Equations
        phi' = w_a; w_a = w_b; s' = t . (v_b - v_a); n . (v_b - v_a) = w_a s (n = ez x t);
        F_a + F_b = 0; t . F_b = c s' (0 without friction); M_a + M_b + s t x F_b = 0.
    """

    ports = (Power("a", "planar"), Power("b", "planar"))
    parameters = (Param("c", "N*s/m", 0.0, "viscous friction along the axis", effect="friction", bounds=">=0"),)
    states = (State("phi", "rad", 0.0, "axis angle (global)"), State("s", "m", 0.0, "position of b along the axis"),
              State("Ef", "J", 0.0, "energy dissipated by friction", effect="friction"))
    effects = {"friction": "viscous friction along the axis"}

    def equations(self, s):
        a, b = s.a, s.b
        tx, ty = sympy.cos(s.phi), sympy.sin(s.phi)
        dvx, dvy = b.f[0] - a.f[0], b.f[1] - a.f[1]
        sdot = tx * dvx + ty * dvy
        axial = s.c * sdot if "friction" in s.effects else 0
        eqs = [s.der(s.phi) - a.f[2], a.f[2] - b.f[2], s.der(s.s) - sdot, -ty * dvx + tx * dvy - a.f[2] * s.s,
               a.e[0] + b.e[0], a.e[1] + b.e[1], tx * b.e[0] + ty * b.e[1] - axial,
               a.e[2] + b.e[2] + s.s * (tx * b.e[1] - ty * b.e[0])]
        if "friction" in s.effects:
            eqs.append(s.der(s.Ef) - axial * sdot)
        return eqs

    def energy_terms(self, get):
        return {"dissipated": get("Ef")} if "friction" in self.active_effects else {}
