"""Planar bodies: the rigid body with body-fixed ports, the point mass, the ground."""

from __future__ import annotations

from typing import Any
from collections.abc import Callable, Mapping

import numpy as np
import sympy

from bondflow import Component, ModelError, Param, Power, State

#: names a body point may not take (they are the body's own symbols)
_RESERVED = {"m", "J", "gx", "gy", "vx", "vy", "w", "x", "y", "theta", "t"}

Getter = Callable[[str], np.ndarray]


class Body(Component):
    """A planar rigid body with body-fixed ports (BondSim's rod: 1-junction and modulated transformers).

    ``Body(m=2.0, J=0.1, points={"a": (-0.5, 0), "b": (0.5, 0)}, x=0, y=0, theta=0)``.

    Ports
        one planar port per body point (``points``: name -> (x, y) [m] in the body frame, from the
        centre of mass): effort (Fx, Fy, M) = force and moment on the body there, flow (vx, vy, w) =
        velocity of that point, global frame.
    Parameters
        m [kg] mass; J [kg m^2] centroidal moment of inertia; ``<point>_x``, ``<point>_y`` [m] the
        body-frame coordinates of each point; gx, gy [m/s^2] gravity (effect ``gravity``, default
        (0, -9.81)).
    States
        vx, vy [m/s], w [rad/s]: centre-of-mass velocity and angular velocity; x, y [m], theta [rad]:
        centre-of-mass position and angle, integrals of the velocities.
    Effects
        gravity: a uniform field (gx, gy) acting at the centre of mass.
    Equations
        for each point r_i: v_i = v + w ez x R(theta) r_i, w_i = w;
        m v' = sum F_i (+ m g); J w' = sum (M_i + (R r_i) x F_i); x' = vx, y' = vy, theta' = w.
    """

    parameters = (Param("m", "kg", 1.0, "mass", bounds=">0"),
                  Param("J", "kg*m**2", 1.0, "centroidal moment of inertia", bounds=">0"),
                  Param("gx", "m/s**2", 0.0, "gravity, x", effect="gravity"),
                  Param("gy", "m/s**2", -9.81, "gravity, y", effect="gravity"))
    states = (State("vx", "m/s", 0.0, "centre-of-mass velocity, x"),
              State("vy", "m/s", 0.0, "centre-of-mass velocity, y"),
              State("w", "rad/s", 0.0, "angular velocity"),
              State("x", "m", 0.0, "centre-of-mass position, x"),
              State("y", "m", 0.0, "centre-of-mass position, y"),
              State("theta", "rad", 0.0, "angle of the body frame"))
    effects = {"gravity": "uniform gravity (gx, gy) at the centre of mass"}

    def __init__(self, name: str | None = None, /, *, points: Mapping[str, Any] | None = None,
                 effects=None, **values: Any):
        where = f"Body{' ' + repr(name) if name else ''}"
        if points is None:
            points = {"a": (0.0, 0.0)}
        if not isinstance(points, Mapping) or not points:
            raise ModelError(f"{where}: points must be a non-empty mapping name -> (x, y) in metres, got {points!r}")
        for pname, xy in points.items():
            if not isinstance(pname, str) or not pname.isidentifier() or pname in _RESERVED:
                raise ModelError(f"{where}: point name {pname!r} must be an identifier other than "
                                 f"{sorted(_RESERVED)}")
            try:
                px, py = xy
            except (TypeError, ValueError):
                raise ModelError(f"{where}: point {pname!r} must be a pair (x, y) in metres, got {xy!r}") from None
            values.setdefault(f"{pname}_x", px)
            values.setdefault(f"{pname}_y", py)
        self._points = tuple(points)
        super().__init__(name, effects=effects, **values)

    def port_specs(self):
        return tuple(Power(p, "planar", "force/moment on the body, velocity of the point") for p in self._points)

    def active_parameters(self):
        own = [Param(f"{p}_{c}", "m", 0.0, f"body-frame {c} of point {p}") for p in self._points for c in "xy"]
        return [*self._active(self.parameters), *own]

    def options(self):
        return self._points

    def equations(self, s):
        c, sn = sympy.cos(s.theta), sympy.sin(s.theta)
        eqs, fx, fy, mz = [], 0, 0, 0
        for p in self._points:
            port = getattr(s, p)
            ax, ay = getattr(s, f"{p}_x"), getattr(s, f"{p}_y")
            rx, ry = c * ax - sn * ay, sn * ax + c * ay
            eqs += [port.f[0] - (s.vx - s.w * ry), port.f[1] - (s.vy + s.w * rx), port.f[2] - s.w]
            fx, fy = fx + port.e[0], fy + port.e[1]
            mz = mz + port.e[2] + rx * port.e[1] - ry * port.e[0]
        gx, gy = (s.gx, s.gy) if "gravity" in s.effects else (0, 0)
        eqs += [s.m * s.der(s.vx) - fx - s.m * gx, s.m * s.der(s.vy) - fy - s.m * gy, s.J * s.der(s.w) - mz,
                s.der(s.x) - s.vx, s.der(s.y) - s.vy, s.der(s.theta) - s.w]
        return eqs

    # ----- post-processing ----------------------------------------------------------------
    def point_position(self, get: Getter, port: str) -> tuple[np.ndarray, np.ndarray]:
        """Global position [m] of point ``port`` (arrays over the output times)."""
        th, ax, ay = get("theta"), get(f"{port}_x"), get(f"{port}_y")
        return get("x") + np.cos(th) * ax - np.sin(th) * ay, get("y") + np.sin(th) * ax + np.cos(th) * ay

    def energy_terms(self, get: Getter) -> dict[str, np.ndarray]:
        """kinetic and (gravity) potential energy [J]."""
        m = get("m")
        out = {"kinetic": 0.5 * m * (get("vx") ** 2 + get("vy") ** 2) + 0.5 * get("J") * get("w") ** 2}
        if "gravity" in self.active_effects:
            out["potential"] = -m * (get("gx") * get("x") + get("gy") * get("y"))
        return out


class PointMass(Component):
    """A point mass (no rotary inertia) with one planar port.

    It sets no angular velocity: join it to something that does (a beam node, a body point).

    Ports
        port (planar): force on the mass, velocity of the mass; the moment there is zero.
    Parameters
        m [kg]; gx, gy [m/s^2] (effect ``gravity``).
    States
        vx, vy [m/s]; x, y [m].
    Effects
        gravity.
    Equations
        m v' = F (+ m g); M = 0; port velocity = v; x' = vx, y' = vy.
    """

    ports = (Power("port", "planar"),)
    parameters = (Param("m", "kg", 1.0, "mass", bounds=">0"),
                  Param("gx", "m/s**2", 0.0, "gravity, x", effect="gravity"),
                  Param("gy", "m/s**2", -9.81, "gravity, y", effect="gravity"))
    states = (State("vx", "m/s"), State("vy", "m/s"), State("x", "m"), State("y", "m"))
    effects = {"gravity": "uniform gravity (gx, gy)"}

    def equations(self, s):
        p = s.port
        gx, gy = (s.gx, s.gy) if "gravity" in s.effects else (0, 0)
        return [s.m * s.der(s.vx) - p.e[0] - s.m * gx, s.m * s.der(s.vy) - p.e[1] - s.m * gy, p.e[2],
                p.f[0] - s.vx, p.f[1] - s.vy, s.der(s.x) - s.vx, s.der(s.y) - s.vy]

    def point_position(self, get: Getter, port: str):
        return get("x"), get("y")

    def energy_terms(self, get: Getter):
        m = get("m")
        out = {"kinetic": 0.5 * m * (get("vx") ** 2 + get("vy") ** 2)}
        if "gravity" in self.active_effects:
            out["potential"] = -m * (get("gx") * get("x") + get("gy") * get("y"))
        return out


class Ground(Component):
    """The fixed frame at one point.

    Ports
        port (planar): zero velocity; the effort is the reaction on the ground.
    Parameters
        x, y [m]: where the point is (used only to report positions and constraint drift).
    States
        none.
    Effects
        none.
    Equations
        vx = vy = w = 0.
    """

    ports = (Power("port", "planar"),)
    parameters = (Param("x", "m", 0.0, "position, x"), Param("y", "m", 0.0, "position, y"))

    def equations(self, s):
        return list(s.port.f)

    def point_position(self, get: Getter, port: str):
        return get("x"), get("y")
