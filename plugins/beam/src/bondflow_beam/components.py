"""The beam element component, the self-meshing beam and the rigid-or-flexible link."""

from __future__ import annotations

import math
from typing import Any
from collections.abc import Iterable

from bondflow import Component, Model, ModelError, Param, Power, State, Var
from bondflow.units import to_si
from bondflow_joint import Body

from .element import EFFECTS, Q_NAMES, V_NAMES, derive, energy_functions


class BeamElement(Component):
    """A co-rotational planar Euler-Bernoulli beam element with consistent mass (see :mod:`.element`).

    Ports
        a, b (planar): node 1 and node 2; effort = force and moment on the element there, flow =
        node velocity and angular velocity (global frame).
    Variables
        l [m], c, s: chord length and direction; t1, t2 [rad]: end rotations relative to the chord;
        ul1, wl1, ul2, wl2 [m/s]: node velocities in
        the chord frame.
    Parameters
        E [Pa], A [m^2], I [m^4], rho [kg/m^3], l0 [m] (undeformed length); eta [s] Kelvin-Voigt time
        constant (effect ``damping``); gx, gy [m/s^2] (effect ``gravity``).
    States
        x1, y1 [m], a1 [rad], x2, y2 [m], a2 [rad]: node positions and cross-section angles (integrals
        of the velocities); u1, v1 [m/s], w1 [rad/s], u2, v2, w2: node velocities; Ed [J]: energy
        dissipated (effect ``damping``).
    Effects
        geometric_stiffening, rotary_inertia, damping, gravity (see :data:`.element.EFFECTS`).
    Equations
        q' = v; port flows = v; port efforts = d/dt(dT/dv) - dT/dq + dU/dq (+ dD/dv) (- gravity);
        Ed' = 2 D.
    """

    ports = (Power("a", "planar", "node 1"), Power("b", "planar", "node 2"))
    #: axial and high bending modes of a fine mesh are undamped and far faster than the motion: BDF orders
    #: above 2 are unstable for them (the step collapsed to ~1e-5 s); orders 1-2 are A-stable
    max_order = 2
    #: and an error estimate filtered by the iteration matrix, so that those modes, which the A-stable
    #: step damps, do not hold the step down to their period (a scene may ask for more passes: see
    #: docs/solver.md, "Error filter")
    error_filter = 1
    parameters = (Param("E", "Pa", 2.1e11, "Young's modulus", bounds=">0"),
                  Param("A", "m**2", 1e-4, "cross-section area", bounds=">0"),
                  Param("I", "m**4", 1e-9, "second moment of area", bounds=">0"),
                  Param("rho", "kg/m**3", 7850.0, "density", bounds=">0"),
                  Param("l0", "m", 1.0, "undeformed length", bounds=">0"),
                  Param("eta", "s", 0.0, "Kelvin-Voigt time constant", effect="damping", bounds=">=0"),
                  Param("gx", "m/s**2", 0.0, "gravity, x", effect="gravity"),
                  Param("gy", "m/s**2", -9.81, "gravity, y", effect="gravity"))
    states = (*(State(n, "rad" if n.startswith("a") else "m", 0.0, "node coordinate") for n in Q_NAMES),
              *(State(n, "rad/s" if n.startswith("w") else "m/s", 0.0, "node velocity") for n in V_NAMES),
              State("Ed", "J", 0.0, "energy dissipated by structural damping", effect="damping"))
    #: the chord quantities are derived from the node coordinates and velocities, so they are out of the
    #: local error test: the local velocities, near 0 where the beam turns fast, would be held to atol
    #: while the nodes they are computed from move at their full speed (benchmarks/notes/flexible.md)
    variables = (Var("l", "m", 1.0, "chord length", error_test=False),
                 Var("c", "", 1.0, "chord direction, cos", error_test=False),
                 Var("s", "", 0.0, "chord direction, sin", error_test=False),
                 Var("t1", "rad", 0.0, "node-1 rotation from the chord", error_test=False),
                 Var("t2", "rad", 0.0, "node-2 rotation from the chord", error_test=False),
                 Var("ul1", "m/s", 0.0, "node-1 velocity along the chord", error_test=False),
                 Var("wl1", "m/s", 0.0, "node-1 velocity across the chord", error_test=False),
                 Var("ul2", "m/s", 0.0, "node-2 velocity along the chord", error_test=False),
                 Var("wl2", "m/s", 0.0, "node-2 velocity across the chord", error_test=False))
    effects = EFFECTS
    default_effects = ("geometric_stiffening", "rotary_inertia")

    def equations(self, s):
        d = derive(frozenset(s.effects))
        q = [getattr(s, n) for n in Q_NAMES]
        v = [getattr(s, n) for n in V_NAMES]
        f = d["forces"]
        eqs = [s.der(q[k]) - v[k] for k in range(6)]
        eqs += [s.a.f[k] - v[k] for k in range(3)] + [s.b.f[k] - v[3 + k] for k in range(3)]
        eqs += [s.a.e[k] - f[k] for k in range(3)] + [s.b.e[k] - f[3 + k] for k in range(3)]
        if "damping" in s.effects:
            eqs.append(s.der(s.Ed) - 2 * d["D"])
        return eqs + list(d["internal_equations"])

    def point_position(self, get, port: str):
        return (get("x1"), get("y1")) if port == "a" else (get("x2"), get("y2"))

    def energy_terms(self, get):
        fT, fU, _fP, fV = energy_functions(self.active_effects)
        args = [get(n) for n in (*Q_NAMES, *V_NAMES)]
        pars = [get(n) if (n not in ("eta", "gx", "gy") or self._has(n)) else 0.0
                for n in ("E", "A", "I", "rho", "l0", "eta", "gx", "gy")]
        out = {"kinetic": fT(*args, *pars), "potential": fU(*args, *pars) + fV(*args, *pars)}
        if "damping" in self.active_effects:
            out["dissipated"] = get("Ed")
        return out

    def _has(self, pname: str) -> bool:
        return any(p.name == pname for p in self.active_parameters())


_ELEMENT_KEYS = ("E", "A", "I", "rho", "eta", "gx", "gy")


def _si(value: Any, unit: str, name: str, where: str) -> float:
    """A word model's argument in SI: a number, or a quantity of ``unit``; finite. (Its leaves check their own
    parameters; these also shape the mesh, before any leaf exists.)"""
    x = to_si(value, unit, f"{where}: {name}")
    if not math.isfinite(x):
        raise ModelError(f"{where}: {name} must be a finite number (in {unit or 'dimensionless'}), got {value!r}")
    return x


def _point(value: Any, name: str, where: str) -> tuple[float, float]:
    """(x, y) [m] of a point given as two numbers or lengths."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ModelError(f"{where}: {name} must be a point [x, y] (two lengths in m), got {value!r}")
    return _si(value[0], "m", f"{name}[0]", where), _si(value[1], "m", f"{name}[1]", where)


class Beam(Model):
    """A straight beam meshed into n :class:`BeamElement` s, with planar ports at its two ends.

    ``Beam(n=10, L=1.8, E=6.9e10, A=2.5e-4, I=1.3021e-10, rho=2766, x=0.05, y=0, angle=0)``

    Ports
        a (the end at (x, y)), b (the other end).
    Parameters
        n (elements), L [m] length, E, A, I, rho (and eta, gx, gy with their effects), x, y [m] the
        start, angle [rad] the direction; all elements share them.
    Effects
        those of :class:`BeamElement`, passed to every element (``effects=`` as for a component).
    Equations
        neighbouring elements share a node (a planar 1-junction: common velocity, forces balance).
    """

    #: the effects a scene can switch on every element (read by the scenes layer like a component's)
    effects = EFFECTS
    default_effects = BeamElement.default_effects

    def __init__(self, name: str | None = None, /, *, n: int = 10, L: float = 1.0, x: float = 0.0,
                 y: float = 0.0, angle: float = 0.0, effects: Iterable[str] | None = None, **params: Any):
        super().__init__(name)
        where = f"Beam {name or ''}".strip()
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ModelError(f"{where}: n (number of elements) must be a positive integer, got {n!r}")
        L, x, y, angle = (_si(L, "m", "L", where), _si(x, "m", "x", where), _si(y, "m", "y", where),
                          _si(angle, "rad", "angle", where))
        if not L > 0:
            raise ModelError(f"{where}: L must be a positive length in m, got {L!r}")
        for k in params:
            if k not in _ELEMENT_KEYS:
                raise ModelError(f"{where}: unknown parameter {k!r}; it takes n, L, x, y, angle, effects and "
                                 f"{', '.join(_ELEMENT_KEYS)}")
        self.n, self.L = n, float(L)
        le = self.L / n
        c, s = math.cos(angle), math.sin(angle)
        elems = []
        for k in range(n):
            x1, y1 = x + k * le * c, y + k * le * s
            init = dict(x1=x1, y1=y1, a1=angle, x2=x1 + le * c, y2=y1 + le * s, a2=angle, l=le, c=c, s=s)
            elems.append(self.add(f"e{k + 1}", BeamElement(effects=effects, l0=le, **params, **init)))
        for k in range(n - 1):
            self.node(elems[k].b, elems[k + 1].a, name=f"n{k + 1}")
        self.expose("a", elems[0].a)
        self.expose("b", elems[-1].b)
        self.elements = elems


class Link(Model):
    """A slender link between two points, rigid or (effect ``flexible``) a meshed :class:`Beam`.

    ``Link(p=(0, 0), q=(0.2, 0), m=0.68, J=2.27e-3, A=1.257e-3, I=1.257e-7, E=2.1e11, n=1)``;
    ``effects=["flexible"]`` (plus any beam effects) makes it flexible: that one word switches a
    mechanism from rigid to flexible bodies.

    Ports
        a (at p), b (at q).
    Parameters
        p, q [m] end points; m [kg] mass; J [kg m^2] centroidal inertia (rigid; default m L^2/12);
        A [m^2], I [m^4], E [Pa], n (elements), eta [s] (flexible; rho = m / (A L)).
    Effects
        flexible; with it, the beam effects (geometric_stiffening, rotary_inertia, damping) and
        gravity; rigid: gravity.
    Equations
        those of :class:`bondflow_joint.Body` or of :class:`Beam`.
    """

    #: offered to scenes: ``[effects] on = ["flexible"]`` makes every link of a mechanism flexible
    effects = {"flexible": "the link is a meshed co-rotational beam instead of a rigid body", **EFFECTS}
    default_effects: tuple[str, ...] = ()

    def __init__(self, name: str | None = None, /, *, p: tuple[float, float], q: tuple[float, float], m: float,
                 J: float | None = None, A: float | None = None, I: float | None = None, E: float | None = None,
                 n: int = 4, eta: float | None = None, effects: Iterable[str] | None = None):
        super().__init__(name)
        where = f"Link {name or ''}".strip()
        effects = list(effects or ())
        p, q = _point(p, "p", where), _point(q, "q", where)
        m = _si(m, "kg", "m", where)
        J, A, I, E, eta = (None if v is None else _si(v, u, k, where) for v, u, k in
                           ((J, "kg*m**2", "J"), (A, "m**2", "A"), (I, "m**4", "I"), (E, "Pa", "E"), (eta, "s", "eta")))
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ModelError(f"{where}: n (number of elements) must be a positive integer, got {n!r}")
        L = math.dist(p, q)
        if not L > 0:
            raise ModelError(f"{where}: the end points p and q coincide ({p!r})")
        angle = math.atan2(q[1] - p[1], q[0] - p[0])
        self.flexible = "flexible" in effects
        if self.flexible:
            missing = [k for k, v in (("A", A), ("I", I), ("E", E)) if v is None]
            if missing:
                raise ModelError(f"{where}: a flexible link needs {', '.join(missing)} (area m^2, second moment "
                                 f"m^4, Young's modulus Pa)")
            beam_effects = [e for e in effects if e != "flexible"] or list(BeamElement.default_effects)
            extra = {"eta": eta} if eta is not None else {}
            body = self.add("beam", Beam(n=n, L=L, x=p[0], y=p[1], angle=angle, E=E, A=A, I=I,
                                         rho=m / (A * L), effects=beam_effects, **extra))
        else:
            bad = [e for e in effects if e != "gravity"]
            if bad:
                raise ModelError(f"{where}: rigid links take only the effects 'gravity' and 'flexible', got {bad}")
            body = self.add("body", Body(points={"a": (-L / 2, 0.0), "b": (L / 2, 0.0)}, m=m,
                                         J=m * L * L / 12 if J is None else J, x=(p[0] + q[0]) / 2,
                                         y=(p[1] + q[1]) / 2, theta=angle, effects=effects))
        self.expose("a", body.a)
        self.expose("b", body.b)
        self.part = body
