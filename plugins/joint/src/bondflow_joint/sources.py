"""Planar sources: a point moved along a prescribed motion, a revolute joint turned to a prescribed
angle, and the free end (a point on which nothing acts).

A prescribed motion is a flow source of the planar domain (it sets the velocity (vx, vy, w) of the point
it is joined to, whatever force that takes); given at position level (x(t), y(t), theta(t)) its
velocities are the exact time derivatives of the laws, so the velocity formulation integrates them
without drift. The force and moment it takes are its port's efforts (on the source: minus what it
applies), and the work it does is integrated in the state ``W``. The laws are read by
:mod:`bondflow_joint.laws` (units inline, checked; corners handed to the solver as stop times).
"""

from __future__ import annotations

from typing import Any

import sympy

from bondflow import Component, ModelError, Power, State, Var

from .laws import Law, add_inline_parameters, declared, law_parameters, law_stop_times, parse_law

#: (position law, velocity law, SI unit of the position, of the velocity) for the three directions
_AXES = (("x", "vx", "m", "m/s"), ("y", "vy", "m", "m/s"), ("theta", "w", "rad", "rad/s"))
_INITIAL = {"x": "x0", "y": "y0", "theta": "theta0"}


class PrescribedMotion(Component):
    """A point moved along a prescribed planar motion: velocities or positions as laws of t.

    ``PrescribedMotion(theta="0.4 rad/s**2 * t**2 / 2")`` spins the point about a fixed place;
    ``PrescribedMotion(vx="0.1 m * 2*pi*5 Hz * cos(2*pi*5 Hz * t)")`` shakes it along x;
    ``PrescribedMotion(vx="2 m/s", w="0.5 rad/s", axes="body")`` drives it forward along its own
    heading while it turns. Join its port to a body point, beam node or joint (``model.node``).

    Ports
        port (planar): efforts (Fx, Fy, M) [N, N, N m] = the force and moment on the source (minus
        what it applies to the system); flows (vx, vy, w) = the prescribed velocity of the point.
    Parameters
        for each direction at most one law, a number (SI) or an expression of t with units inline
        (structural, given by keyword): ``x`` or ``vx``, ``y`` or ``vy`` [m, m/s], ``theta`` or ``w``
        [rad, rad/s]; a direction without a law is held (velocity 0). x0, y0 [m], theta0 [rad] = 0
        (keywords): the position at t = 0 of a direction given by its velocity or held. axes = "world"
        (default) or
        "body": vx, vy in the frame turned by theta (position laws x, y need "world"). Parameters the
        laws name, by keyword (a quantity "6 rad/s" keeps its unit; a plain number is SI).
    States
        x, y [m], theta [rad]: the position, integrals of the velocity laws (a direction given by its
        position has it as a variable, equal to its law); W [J]: work done on the system.
    Effects
        none.
    Equations
        world axes: (vx, vy, w) = (v_x(t), v_y(t), w(t)), a position law's derivative where the
        position is given (x' = vx ..., or x = x(t) ...); body axes: (vx, vy) = R(theta) (v_x(t), v_y(t));
        W' = -(Fx vx + Fy vy + M w).
    """

    ports = (Power("port", "planar", "force/moment on the source; velocity of the point"),)
    #: (listed for ``bondflow plugins show``; which of x, y, theta are states or variables follows the laws)
    states = (State("x", "m", 0.0, "position x"), State("y", "m", 0.0, "position y"),
              State("theta", "rad", 0.0, "angle"), State("W", "J", 0.0, "work done on the system"))

    def __init__(self, name: str | None = None, /, *, axes: str = "world", effects: Any = None,
                 **values: Any) -> None:
        where = f"PrescribedMotion{' ' + repr(name) if name else ''}"
        if axes not in ("world", "body"):
            raise ModelError(f"{where}: axes must be \"world\" or \"body\", got {axes!r}")
        laws_given = {k: values.pop(k) for k in ("x", "vx", "y", "vy", "theta", "w") if k in values}
        for pos, vel, _, _ in _AXES:
            if pos in laws_given and vel in laws_given:
                raise ModelError(f"{where}: give {pos} (the position) or {vel} (the velocity), not both")
        if axes == "body" and ("x" in laws_given or "y" in laws_given):
            raise ModelError(f"{where}: axes=\"body\" turns the velocity laws vx, vy into the moving frame; a "
                             f"position law x or y needs axes=\"world\"")
        self.axes = axes
        # the initial positions of directions given by their velocity: the states x, y, theta
        for (pos, vel, _, _) in _AXES:
            start = _INITIAL[pos]
            if start in values:
                if vel not in laws_given and pos in laws_given:
                    raise ModelError(f"{where}: {start} is the value at t = 0 of a direction given by its "
                                     f"velocity ({vel}); {pos} is given by its law")
                values[pos] = values.pop(start)
        self._params = law_parameters(where, values, reserved=("x", "y", "theta", "W"),
                                      taken=("port", "vx", "vy", "w"))
        self._laws: dict[str, Law] = {}
        for key, raw in laws_given.items():
            unit = next(u_p if key == p else u_v for p, v, u_p, u_v in _AXES if key in (p, v))
            self._laws[key] = parse_law(where, key, raw, target=unit, params=self._params)
        self._given = tuple(sorted((k, law.text) for k, law in self._laws.items()))
        add_inline_parameters(self._laws.values(), self._params, values)
        super().__init__(name, effects=effects, **values)

    # ----- declarations that follow the laws ---------------------------------------------------
    def _levels(self) -> list[str]:
        """Per direction: "position", "velocity" or "held"."""
        out = []
        for pos, vel, _, _ in _AXES:
            out.append("position" if pos in self._laws else "velocity" if vel in self._laws else "held")
        return out

    def active_parameters(self):
        return declared(getattr(self, "_params", {}))

    def active_states(self):
        levels = self._levels() if hasattr(self, "_laws") else ["velocity"] * 3
        own = [State(pos, u_p, 0.0, f"position {pos}") for (pos, _, u_p, _), lv in zip(_AXES, levels)
               if lv != "position"]
        return [*own, State("W", "J", 0.0, "work done on the system")]

    def active_variables(self):
        levels = self._levels() if hasattr(self, "_laws") else ["velocity"] * 3
        return [Var(pos, u_p, 0.0, f"position {pos} (its law)") for (pos, _, u_p, _), lv in zip(_AXES, levels)
                if lv == "position"]

    def options(self):
        return (self.axes, self._given, tuple(sorted(self._params.items(), key=lambda kv: kv[0])))

    # ----- equations -------------------------------------------------------------------------------
    def equations(self, s):
        f, e = s.port.f, s.port.e
        velocity = []
        eqs = []
        for (pos, vel, _, _), level in zip(_AXES, self._levels()):
            q = getattr(s, pos)
            if level == "position":
                law = self._laws[pos].expr
                eqs.append(q - law)
                velocity.append(sympy.diff(law, s.t))
            else:
                v = self._laws[vel].expr if level == "velocity" else sympy.Integer(0)
                velocity.append(v)
        vx, vy, w = velocity
        if self.axes == "body":
            c, sn = sympy.cos(s.theta), sympy.sin(s.theta)
            vx, vy = c * vx - sn * vy, sn * vx + c * vy
        flows = [f[0] - vx, f[1] - vy, f[2] - w]
        # positions given by velocity laws integrate the port's flows
        for (pos, _, _, _), level, k in zip(_AXES, self._levels(), range(3)):
            if level != "position":
                eqs.append(s.der(getattr(s, pos)) - f[k])
        return [*flows, *eqs, s.der(s.W) + e[0] * f[0] + e[1] * f[1] + e[2] * f[2]]

    def stop_times(self, p, t0, t_end):
        return law_stop_times(self._laws.values(), p, t0, t_end)

    def energy(self, s):
        # the contract kit's bookkeeping, d/dt energy = power in through the port, holds for -W (what the
        # source has given away): it checks the work integral W against the port's power
        return -s.W

    # ----- post-processing ------------------------------------------------------------------------
    def point_position(self, get, port: str):
        return get("x"), get("y")

    def energy_terms(self, get):
        return {"work": get("W")}


class PrescribedAngle(Component):
    """A revolute joint driven to a prescribed relative angle (or angular velocity) of t.

    The two points move together (a pin); body b turns relative to body a by theta(t), whatever
    torque that takes, which the joint applies (T on b, -T on a). ``PrescribedAngle(theta=
    "0.4 rad/s**2 * t**2 / 2")`` or ``PrescribedAngle(w="6 rad/s * (1 - exp(-t / (2 s)))")``; join a
    to the base (a ground or hub point) and b to the driven body, like :class:`Revolute`.

    Ports
        a, b (planar): force/moment on the joint from the body at a (b), velocity of that point.
    Parameters
        one law (structural, given by keyword): ``theta`` [rad], the angle of b relative to a, or
        ``w`` [rad/s], its rate; a number (SI) or an expression of t with units inline. theta0 [rad]
        = 0 (keyword): theta at t = 0 with a law w. Parameters the law names, by keyword.
    States
        theta [rad]: the relative angle (a variable equal to its law when the law is theta); W [J]:
        work done by the drive on the system.
    Effects
        none.
    Equations
        v_a = v_b (x and y); F_a + F_b = 0; M_a + M_b = 0; w_b - w_a = theta'(t) (or w(t));
        T = -M_b (the torque on body b); W' = T (w_b - w_a).
    """

    ports = (Power("a", "planar", "force/moment on the joint from body a; velocity of the point"),
             Power("b", "planar", "force/moment on the joint from body b; velocity of the point"))
    #: (listed for ``bondflow plugins show``; theta is a variable when the law gives it)
    states = (State("theta", "rad", 0.0, "angle of b relative to a"), State("W", "J", 0.0, "work done on the system"))
    variables = (Var("T", "N*m", 0.0, "torque on body b"),)

    def __init__(self, name: str | None = None, /, *, effects: Any = None, **values: Any) -> None:
        where = f"PrescribedAngle{' ' + repr(name) if name else ''}"
        laws = {k: values.pop(k) for k in ("theta", "w") if k in values}
        if len(laws) != 1:
            raise ModelError(f"{where}: give one law, theta (the angle of b relative to a, rad) or w (its rate, "
                             f"rad/s); got {sorted(laws) or 'none'}")
        (key, raw), = laws.items()
        if "theta0" in values:
            if key == "theta":
                raise ModelError(f"{where}: theta0 is the value at t = 0 of theta given by its rate w; here "
                                 f"theta is given by its law")
            values["theta"] = values.pop("theta0")
        self._params = law_parameters(where, values, reserved=("theta", "W"), taken=("a", "b", "w", "T"))
        self._law = parse_law(where, key, raw, target="rad" if key == "theta" else "rad/s", params=self._params)
        add_inline_parameters([self._law], self._params, values)
        super().__init__(name, effects=effects, **values)

    def active_parameters(self):
        return declared(getattr(self, "_params", {}))

    def active_states(self):
        own = [] if getattr(self, "_law", None) is not None and self._law.key == "theta" \
            else [State("theta", "rad", 0.0, "angle of b relative to a")]
        return [*own, State("W", "J", 0.0, "work done on the system")]

    def active_variables(self):
        own = [Var("theta", "rad", 0.0, "angle of b relative to a (its law)")] \
            if getattr(self, "_law", None) is not None and self._law.key == "theta" else []
        return [*own, Var("T", "N*m", 0.0, "torque on body b")]

    def options(self):
        return (self._law.key, self._law.text, tuple(sorted(self._params.items(), key=lambda kv: kv[0])))

    def equations(self, s):
        a, b = s.a, s.b
        law = self._law.expr
        if self._law.key == "theta":
            rate, angle = sympy.diff(law, s.t), [s.theta - law]
        else:
            rate, angle = law, [s.der(s.theta) - (b.f[2] - a.f[2])]
        return [a.f[0] - b.f[0], a.f[1] - b.f[1], a.e[0] + b.e[0], a.e[1] + b.e[1], a.e[2] + b.e[2],
                b.f[2] - a.f[2] - rate, *angle, s.T + b.e[2], s.der(s.W) - s.T * (b.f[2] - a.f[2])]

    def stop_times(self, p, t0, t_end):
        return law_stop_times([self._law], p, t0, t_end)

    def energy(self, s):
        return -s.W  # (as PrescribedMotion's: checks the work integral against the ports' power)

    def energy_terms(self, get):
        return {"work": get("W")}


class FreeEnd(Component):
    """A free end: a planar point on which nothing acts (closes a port that is otherwise left open).

    ``FreeEnd()`` joined to a beam's tip (``model.node(beam.b, end.port)`` or a bond) makes it a
    cantilever; a port must be bonded, so a free end says so explicitly.

    Ports
        port (planar): zero force and moment; the velocity of the point is whatever the rest sets.
    Parameters
        none.
    States
        none.
    Effects
        none.
    Equations
        Fx = Fy = M = 0.
    """

    ports = (Power("port", "planar", "zero force and moment; velocity of the point"),)

    def equations(self, s):
        return list(s.port.e)

    def energy(self, s):
        return 0  # takes no power: its efforts are zero
