"""Applied loads and the spring-damper between two points."""

from __future__ import annotations

from typing import Any

import sympy

from bondflow import Component, ModelError, Param, Power, Signal, State


def _time_law(where: str, expr: str, params: tuple[str, ...]) -> None:
    allowed = {"t", *params}
    try:
        parsed = sympy.sympify(expr, locals={n: sympy.Symbol(n, real=True) for n in allowed})
    except (sympy.SympifyError, SyntaxError, TypeError) as exc:
        raise ModelError(f"{where}: cannot read the law {expr!r}: {exc}") from None
    unknown = {str(x) for x in parsed.free_symbols} - allowed
    if unknown:
        raise ModelError(f"{where}: the law {expr!r} uses {sorted(unknown)}; it may use t and the parameters "
                         f"given by keyword ({', '.join(params) or 'none'})")


class _Load(Component):
    """Shared: a law given as an expression of t and SI parameters, or signal inputs."""

    _signals: tuple[str, ...] = ()

    def __init__(self, name: str | None = None, /, *, expr: str | tuple[str, ...] | None = None,
                 **values: Any):
        where = f"{type(self).__name__}{' ' + repr(name) if name else ''}"
        laws = (expr,) if isinstance(expr, str) else expr
        if laws is not None and len(laws) != len(self._signals):
            raise ModelError(f"{where}: expr needs {len(self._signals)} laws ({', '.join(self._signals)}), "
                             f"got {len(laws)}")
        own = {k for k in values if k not in ("W",)}
        self._laws = None if laws is None else tuple(laws)
        self._law_params = tuple(sorted(own)) if laws is not None else ()
        for law in self._laws or ():
            _time_law(where, law, self._law_params)
        super().__init__(name, **values)

    def port_specs(self):
        sig = () if self._laws is not None else tuple(Signal(n, "in", self._units) for n in self._signals)
        return (Power("port", "planar"), *sig)

    def active_parameters(self):
        return [Param(n, "", None, "law parameter (SI)") for n in getattr(self, "_law_params", ())]

    def options(self):
        return (getattr(self, "_laws", None), getattr(self, "_law_params", ()))

    def _values(self, s):
        if self._laws is None:
            return [getattr(s, n) for n in self._signals]
        env = {n: getattr(s, n) for n in self._law_params}
        env["t"] = s.t
        return [sympy.sympify(law, locals=env) for law in self._laws]

    def energy_terms(self, get):
        return {"work": get("W")}


class Torque(_Load):
    """An applied torque T(t) on the point it is joined to.

    ``Torque(expr="T0*sin(2*pi*t/Tp)*Heaviside(Tp - t)", T0=1.0, Tp=2.0)`` or ``Torque()`` with a
    signal input ``T``.

    Ports
        port (planar): the effort is the load on the torque element, i.e. minus what it applies;
        T (signal in, N m) when no ``expr`` is given.
    Parameters
        those named in ``expr`` (SI).
    States
        W [J]: work done by the torque on the system.
    Effects
        none.
    Equations
        Fx = Fy = 0, M = -T; W' = T w.
    """

    _signals = ("T",)
    _units = "N*m"
    states = (State("W", "J", 0.0, "work done on the system"),)

    def equations(self, s):
        (T,) = self._values(s)
        p = s.port
        return [p.e[0], p.e[1], p.e[2] + T, s.der(s.W) - T * p.f[2]]


class Force(_Load):
    """An applied force (Fx(t), Fy(t)) in the global frame on the point it is joined to.

    Ports
        port (planar); Fx, Fy (signal in, N) when no ``expr`` pair is given.
    Parameters
        those named in ``expr`` (SI).
    States
        W [J]: work done on the system.
    Effects
        none.
    Equations
        (Fx_port, Fy_port) = -(Fx, Fy), M = 0; W' = Fx vx + Fy vy.
    """

    _signals = ("Fx", "Fy")
    _units = "N"
    states = (State("W", "J", 0.0, "work done on the system"),)

    def equations(self, s):
        fx, fy = self._values(s)
        p = s.port
        return [p.e[0] + fx, p.e[1] + fy, p.e[2], s.der(s.W) - fx * p.f[0] - fy * p.f[1]]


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
