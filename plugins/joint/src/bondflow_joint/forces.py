"""Applied loads and the spring-damper between two points."""

from __future__ import annotations

from typing import Any

import sympy

from bondflow import Component, ModelError, Param, Power, Signal, State

from .laws import add_inline_parameters, declared, law_parameters, motion_of_port, parse_law


#: what a load's law may read of the point it acts on, and the SI units
MOTION = {"vx": "m/s", "vy": "m/s", "w": "rad/s", "x": "m", "y": "m", "theta": "rad"}
_POSITIONS = (("x", 0), ("y", 1), ("theta", 2))


class _Load(Component):
    """Shared: laws of t, of SI parameters given by keyword and of the motion of the point (read by
    :mod:`bondflow_joint.laws`), or signal inputs."""

    _signals: tuple[str, ...] = ()
    _units = ""

    def __init__(self, name: str | None = None, /, *, expr: Any = None, **values: Any):
        where = f"{type(self).__name__}{' ' + repr(name) if name else ''}"
        laws = (expr,) if isinstance(expr, (str, int, float)) else expr
        if laws is not None and len(laws) != len(self._signals):
            raise ModelError(f"{where}: expr needs {len(self._signals)} laws ({', '.join(self._signals)}), "
                             f"got {len(laws)}")
        # the positions' initial values are x0, y0, theta0 (the states x, y, theta); a keyword named as the
        # motion (w, x, ...) is a law parameter, which then hides that part of the motion from the laws
        starts = {n: values.pop(f"{n}0") for n, _ in _POSITIONS if f"{n}0" in values}
        if laws is None:
            self._laws, self._params = None, {}
            if starts:
                raise ModelError(f"{where}: {', '.join(f'{n}0' for n in starts)} set the initial position a law "
                                 f"reads; this load has no law (its input is a signal)")
        else:
            self._params = law_parameters(where, values, reserved=("W",), taken=("port", *self._signals))
            motion = {n: u for n, u in MOTION.items() if n not in self._params}
            self._laws = tuple(parse_law(where, key, law, target=self._units, params=self._params, motion=motion)
                               for key, law in zip(self._signals, laws))
            add_inline_parameters(self._laws, self._params, values)
        used = set().union(*(law.expr.free_symbols for law in self._laws or ())) if self._laws else set()
        #: the positions a law reads (integrated from the port's velocities, from their given initial values)
        self._positions = tuple(n for n, _ in _POSITIONS
                                if n not in self._params and sympy.Symbol(n, real=True) in used)
        for n in starts:
            if n not in self._positions:
                raise ModelError(f"{where}: {n}0 is the initial value of the position {n}, which only a law that "
                                 f"reads it has; the laws here read {', '.join(self._positions) or 'no position'}")
        values.update(starts)
        super().__init__(name, **values)

    def port_specs(self):
        sig = () if self._laws is not None else tuple(Signal(n, "in", self._units) for n in self._signals)
        return (Power("port", "planar"), *sig)

    def active_parameters(self):
        return declared(getattr(self, "_params", {}))

    def active_states(self):
        own = [State(n, MOTION[n], 0.0, f"position {n} of the point (integral of its velocity)")
               for n in getattr(self, "_positions", ())]
        return [*self._active(self.states), *own]

    def options(self):
        laws = None if getattr(self, "_laws", None) is None else tuple(law.text for law in self._laws)
        return (laws, tuple(sorted(getattr(self, "_params", {}).items())))

    def _values(self, s):
        if self._laws is None:
            return [getattr(s, n) for n in self._signals]
        used = {str(x) for law in self._laws for x in law.expr.free_symbols} - set(self._params)
        return [law.expr.xreplace(motion_of_port(s.port, used)) for law in self._laws]

    def _position_equations(self, s):
        return [s.der(getattr(s, n)) - s.port.f[k] for n, k in _POSITIONS if n in self._positions]

    def energy_terms(self, get):
        return {"work": get("W")}


class Torque(_Load):
    """An applied torque T on the point it is joined to: a law of t, or of the point's motion, or a signal.

    ``Torque(expr="T0*sin(2*pi*t/Tp)*Heaviside(Tp - t, 0)", T0=1.0, Tp=2.0)`` (parameters SI, or
    quantities: ``T0="1 N*m"``); a state-dependent law reads the point's angular velocity ``w`` and
    angle ``theta``: ``Torque(expr="-k*(theta - 0.5 rad) - c*w", k="20 N*m/rad", c="0.4 N*m*s/rad",
    theta0=0.0)`` is a torsion spring and damper to the ground; ``Torque()`` has a signal input ``T``.
    A parameter given by keyword with one of those names (``w=0.01``) is a parameter: the law then
    reads it, not the motion.

    Ports
        port (planar): the effort is the load on the torque element, i.e. minus what it applies;
        T (signal in, N m) when no ``expr`` is given.
    Parameters
        those named in ``expr`` (a number is SI; a quantity keeps its unit and the law's unit is then
        checked against N m).
    States
        W [J]: work done by the torque on the system; with a law that reads them, the point's position
        x, y [m] and angle theta [rad], integrals of its velocity from the initial values x0, y0,
        theta0 (keywords; e.g. the body's initial angle).
    Effects
        none.
    Equations
        Fx = Fy = M + T = 0 (T the law at t, vx, vy, w, x, y, theta); W' = T w; x' = vx, y' = vy,
        theta' = w for the positions the law reads.
    """

    _signals = ("T",)
    _units = "N*m"
    states = (State("W", "J", 0.0, "work done on the system"),)

    def equations(self, s):
        (T,) = self._values(s)
        p = s.port
        return [p.e[0], p.e[1], p.e[2] + T, s.der(s.W) - T * p.f[2], *self._position_equations(s)]


class Force(_Load):
    """An applied force (Fx, Fy) in the global frame on the point it is joined to: laws or signals.

    ``Force(expr=("0", "-m*9.81 m/s**2"), m="2 kg")``; a state-dependent law reads the point's velocity
    (``vx``, ``vy``, ``w``) and position (``x``, ``y``, ``theta``): ``Force(expr=("-k*x - c*vx", "0"),
    k="400 N/m", c="2 N*s/m", x0=0.05)`` is a spring and damper along x to the origin.

    Ports
        port (planar); Fx, Fy (signal in, N) when no ``expr`` pair is given.
    Parameters
        those named in ``expr`` (a number is SI; a quantity keeps its unit and each law's unit is then
        checked against N).
    States
        W [J]: work done on the system; with laws that read them, the point's position x, y [m] and
        angle theta [rad], integrals of its velocity from the initial values x0, y0, theta0 (keywords).
    Effects
        none.
    Equations
        (Fx_port, Fy_port) = -(Fx, Fy), M = 0; W' = Fx vx + Fy vy; x' = vx, y' = vy, theta' = w for the
        positions the laws read.
    """

    _signals = ("Fx", "Fy")
    _units = "N"
    states = (State("W", "J", 0.0, "work done on the system"),)

    def equations(self, s):
        fx, fy = self._values(s)
        p = s.port
        return [p.e[0] + fx, p.e[1] + fy, p.e[2], s.der(s.W) - fx * p.f[0] - fy * p.f[1],
                *self._position_equations(s)]


class SpringDamper(Component):
    """A linear spring and damper between two points (no moment).

    Ports
        a, b (planar).
    Parameters
        k [N/m] stiffness, >= 0 (0, the default: a damper alone); c [N s/m] damping, >= 0; L0 [m] free
        length, >= 0.
    States
        dx, dy [m]: position of b relative to a (give their initial values); Ed [J]: energy dissipated.
    Effects
        none.
    Equations
        (dx, dy)' = v_b - v_a; l = |(dx, dy)|, u = (dx, dy)/l; F = k (l - L0) + c l';
        F_b = F u, F_a = -F u (forces on the element), M_a = M_b = 0; Ed' = c l'^2.
    """

    ports = (Power("a", "planar"), Power("b", "planar"))
    parameters = (Param("k", "N/m", 0.0, "stiffness (0: a damper alone)", bounds=">=0"),
                  Param("c", "N*s/m", 0.0, "damping", bounds=">=0"),
                  Param("L0", "m", 0.0, "free length", bounds=">=0"))
    states = (State("dx", "m", 1.0, "b - a, x"), State("dy", "m", 0.0, "b - a, y"),
              State("Ed", "J", 0.0, "energy dissipated"))

    def equations(self, s):
        a, b = s.a, s.b
        dvx, dvy = b.f[0] - a.f[0], b.f[1] - a.f[1]
        ln = sympy.sqrt(s.dx ** 2 + s.dy ** 2)
        ux, uy = s.dx / ln, s.dy / ln
        ldot = ux * dvx + uy * dvy
        F = s.k * (ln - s.L0) + s.c * ldot
        return [s.der(s.dx) - dvx, s.der(s.dy) - dvy, b.e[0] - F * ux, b.e[1] - F * uy, a.e[0] + F * ux,
                a.e[1] + F * uy, a.e[2], b.e[2], s.der(s.Ed) - s.c * ldot ** 2]

    def energy_terms(self, get):
        import numpy as np
        ln = np.hypot(get("dx"), get("dy"))
        return {"potential": 0.5 * get("k") * (ln - get("L0")) ** 2, "dissipated": get("Ed")}
