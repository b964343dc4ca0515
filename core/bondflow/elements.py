"""The elementary components on generic ports (their domain comes from the bond).

All port variables are power-in: e * f is the power into the component, so
each law below holds whichever way the bond is drawn.

=========  ==========================================  ================================
component  equations                                   parameters (SI, default, range)
=========  ==========================================  ================================
C          q' = f,  e = q / C                          C [{port.f} s/{port.e}] = 1, > 0
I          p' = e,  f = p / I                          I [{port.e} s/{port.f}] = 1, > 0
R          e = R f                                     R [{port.e}/{port.f}] = 1, >= 0
SE         e = E                                       E [{port.e}] = 0
SF         f = -F  (F leaves the source)               F [{port.f}] = 0
TF         e1 = m e2,  f2 = -m f1                      m [{p1.e}/{p2.e}] = 1
GY         e1 = -r f2,  e2 = r f1                      r [{p1.e}/{p2.f}] = 1
=========  ==========================================  ================================

The modulated forms (MTF, MGY, MR, MSE, MSF) take the modulus or source value
from a control port instead of a parameter.

The sources work component-wise on a vector domain (``domain="planar"``: efforts
(Fx, Fy, M), flows (vx, vy, w)): one value per pair, named after the pair,
``SF(domain="planar", F_vx="1 m/s", F_w="2 rad/s")`` (flows not given are 0;
bonded from the source to a body point, the point moves at that velocity),
``SE``'s ``E_Fx``, ``E_Fy``, ``E_M``, and signal inputs ``u_vx``, ``u_vy``, ``u_w``
(``u_Fx``, ...) of ``MSF`` (``MSE``), each in its pair's unit. The domain must be
given when the source is made, since it names the values. The nonlinear forms (NonlinearC,
NonlinearI, NonlinearR) take a law as an expression string in the state (or
flow) and named parameters, which are SI (a quantity given is converted to SI
base units).
"""

from __future__ import annotations

from typing import Any

from .components import Component, ModelError, Param, State
from .effects import HEAT_PORT
from .ports import Power, Signal, get_domain

# (sympy is imported where a law is read or derived, not here: a run from cached kernels needs none)


class OnePort(Component):
    """What every one-port shares: a single generic power port ``port``."""

    ports = (Power("port", doc="power in"),)


class C(OnePort):
    """Linear capacitance (compliance): electrical capacitor, mechanical spring compliance.

    Ports: port (generic power port, power in).
    Parameters: C [{port.f} s/{port.e}] = 1, > 0.
    States: q [{port.f} s] = 0 (generalised displacement: charge, elongation, volume).
    Effects: none.
    Equations: q' = port.f; port.e = q / C.
    """

    parameters = (Param("C", "{port.f}*s/{port.e}", 1.0, "capacitance / compliance", bounds=">0"),)
    states = (State("q", "{port.f}*s", 0.0, "generalised displacement"),)

    def equations(self, s):
        return [s.der(s.q) - s.port.f, s.port.e - s.q / s.C]


class I(OnePort):
    """Linear inertance: inductance, mass, moment of inertia, fluid inertance.

    Ports: port (generic power port, power in).
    Parameters: I [{port.e} s/{port.f}] = 1, > 0.
    States: p [{port.e} s] = 0 (generalised momentum: flux linkage, momentum).
    Effects: none.
    Equations: p' = port.e; port.f = p / I.
    """

    parameters = (Param("I", "{port.e}*s/{port.f}", 1.0, "inertance / inductance / mass", bounds=">0"),)
    states = (State("p", "{port.e}*s", 0.0, "generalised momentum"),)

    def equations(self, s):
        return [s.der(s.p) - s.port.e, s.port.f - s.p / s.I]


class R(OnePort):
    """Linear resistance: resistor, damper, laminar restriction.

    Ports: port (generic power port, power in).
    Parameters: R [{port.e}/{port.f}] = 1, >= 0 (0: an ideal short).
    States: none.
    Effects: thermal (a heat port ``heat``: the power R port.f**2 leaves there as heat; the RS element).
    Equations: port.e = R port.f; thermal: heat.e heat.f + R port.f**2 = 0.
    """

    parameters = (Param("R", "{port.e}/{port.f}", 1.0, "resistance", bounds=">=0"),)
    effects = {"thermal": HEAT_PORT}

    def equations(self, s):
        return [s.port.e - s.R * s.port.f]

    def dissipation(self, s):
        return s.R * s.port.f ** 2


class _Source(OnePort):
    """What the effort and flow sources share: on a scalar domain one value (the parameter
    ``value_name``, or the signal input ``u``), on a vector domain one per pair, named
    ``<value_name>_<pair>`` (``F_vx``) or ``u_<pair>`` after the domain's effort (``side = "e"``) or
    flow (``"f"``) names, each in its pair's unit."""

    side = "e"
    value_name = "E"
    modulated = False

    def _vector(self) -> Any:
        """The port's vector domain when one was given at construction, else None."""
        name = self._domains.get("port") if self._domains else None
        if name is None:
            return None
        d = get_domain(name)
        return d if d.size > 1 else None

    def _pairs(self, d: Any) -> list[tuple[str, str]]:
        """(name, SI unit) of each pair's effort or flow."""
        names, units = (d.effort_names, d.effort_units) if self.side == "e" else (d.flow_names, d.flow_units)
        return list(zip(names, units))

    def _value_names(self, d: Any) -> list[str]:
        stem = "u" if self.modulated else self.value_name
        return [f"{stem}_{name}" for name, _ in self._pairs(d)]

    def active_parameters(self):
        d = self._vector()
        if d is None or self.modulated:
            return super().active_parameters()
        what = "effort" if self.side == "e" else "flow delivered"
        return [Param(n, u, 0.0, f"{what}, {pair}") for n, (pair, u) in zip(self._value_names(d), self._pairs(d))]

    def port_specs(self):
        d = self._vector()
        if d is None or not self.modulated:
            return super().port_specs()
        what = "effort" if self.side == "e" else "flow delivered"
        return (Power("port", d.name),
                *(Signal(n, "in", u, f"{what}, {pair}") for n, (pair, u) in zip(self._value_names(d), self._pairs(d))))

    def options(self):
        d = self._vector()
        return () if d is None else (d.name,)

    def _values(self, s: Any) -> list[Any]:
        """The source's values, one per pair of the port (a list of one on a scalar domain)."""
        port_side = getattr(s.port, self.side)
        if not isinstance(port_side, tuple):
            return [s.u if self.modulated else getattr(s, self.value_name)]
        d = self._vector()
        if d is None or len(port_side) != d.size:
            size = len(port_side)
            stem = "u" if self.modulated else self.value_name
            raise ModelError(f"{type(self).__name__}{' ' + self.path if self.path else ''}: its port is bonded to "
                             f"a vector port of {size} pairs, so it needs one value per pair, named after them: "
                             f"give the domain when making it (domain=\"planar\" for the planar domain, whose "
                             f"values are then {stem}_vx, {stem}_vy, {stem}_w for flows, {stem}_Fx, {stem}_Fy, "
                             f"{stem}_M for efforts)")
        return [getattr(s, n) for n in self._value_names(d)]

    def _side(self, s: Any) -> list[Any]:
        x = getattr(s.port, self.side)
        return list(x) if isinstance(x, tuple) else [x]


class SE(_Source):
    """Effort source; on a vector domain, component-wise.

    Ports: port (generic power port).
    Parameters: E [{port.e}] = 0. On a vector domain given at construction, one effort per pair
    instead: E_<effort name> [that effort's unit] = 0 (planar: E_Fx [N], E_Fy [N], E_M [N m]).
    States: none.
    Effects: none.
    Equations: port.e = E (each pair: port.e[k] = E_k).
    """

    parameters = (Param("E", "{port.e}", 0.0, "effort"),)

    def equations(self, s):
        return [e - v for e, v in zip(self._side(s), self._values(s))]


class SF(_Source):
    """Flow source; F is the flow leaving the source; on a vector domain, component-wise.

    Ports: port (generic power port).
    Parameters: F [{port.f}] = 0 (flow delivered). On a vector domain given at construction, one
    flow per pair instead: F_<flow name> [that flow's unit] = 0 (planar: F_vx [m/s], F_vy [m/s],
    F_w [rad/s]; bonded from the source to a body point, ``connect(src.port, body.a)``, the point
moves at (F_vx, F_vy) and turns at F_w).
    States: none.
    Effects: none.
    Equations: port.f = -F (power-in convention; each pair: port.f[k] = -F_k).
    """

    side, value_name = "f", "F"
    parameters = (Param("F", "{port.f}", 0.0, "flow delivered"),)

    def equations(self, s):
        return [f + v for f, v in zip(self._side(s), self._values(s))]


class TwoPort(Component):
    """What TF and GY share: ports p1 and p2 (power-in at both)."""

    ports = (Power("p1"), Power("p2"))


class TF(TwoPort):
    """Transformer (gear, lever, ideal electrical transformer).

    Ports: p1, p2 (generic power ports, power in at both).
    Parameters: m [{p1.e}/{p2.e}] = 1 (modulus).
    States: none.
    Effects: none.
    Equations: p1.e = m p2.e; p2.f = -m p1.f (so p1.e p1.f + p2.e p2.f = 0).
    """

    parameters = (Param("m", "{p1.e}/{p2.e}", 1.0, "modulus"),)

    def equations(self, s):
        return [s.p1.e - s.m * s.p2.e, s.p2.f + s.m * s.p1.f]


class GY(TwoPort):
    """Gyrator (electromechanical coupling, e.g. a motor's back-emf constant).

    Ports: p1, p2 (generic power ports, power in at both).
    Parameters: r [{p1.e}/{p2.f}] = 1 (modulus).
    States: none.
    Effects: none.
    Equations: p1.e = -r p2.f; p2.e = r p1.f (so p1.e p1.f + p2.e p2.f = 0).
    """

    parameters = (Param("r", "{p1.e}/{p2.f}", 1.0, "modulus"),)

    def equations(self, s):
        return [s.p1.e + s.r * s.p2.f, s.p2.e - s.r * s.p1.f]


class MTF(TwoPort):
    """Modulated transformer: its modulus comes from a control port.

    Ports: p1, p2 (generic power ports, power in); m (signal in, the modulus [{p1.e}/{p2.e}]).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: p1.e = m p2.e; p2.f = -m p1.f.
    """

    ports = (Power("p1"), Power("p2"), Signal("m", "in", "{p1.e}/{p2.e}", "modulus"))

    def equations(self, s):
        return [s.p1.e - s.m * s.p2.e, s.p2.f + s.m * s.p1.f]


class MGY(TwoPort):
    """Modulated gyrator: its modulus comes from a control port.

    Ports: p1, p2 (generic power ports, power in); r (signal in, the modulus [{p1.e}/{p2.f}]).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: p1.e = -r p2.f; p2.e = r p1.f.
    """

    ports = (Power("p1"), Power("p2"), Signal("r", "in", "{p1.e}/{p2.f}", "modulus"))

    def equations(self, s):
        return [s.p1.e + s.r * s.p2.f, s.p2.e - s.r * s.p1.f]


class MR(OnePort):
    """Modulated resistance: the resistance comes from a control port.

    Ports: port (generic power port, power in); u (signal in, the resistance [{port.e}/{port.f}]).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = u port.f.
    """

    ports = (Power("port"), Signal("u", "in", "{port.e}/{port.f}", "resistance"))

    def equations(self, s):
        return [s.port.e - s.u * s.port.f]


class MSE(_Source):
    """Modulated effort source; on a vector domain, component-wise.

    Ports: port (generic power port); u (signal in, the effort [{port.e}]). On a vector domain given
    at construction, one signal input per pair instead: u_<effort name> (planar: u_Fx [N], u_Fy [N],
    u_M [N m]).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = u (each pair: port.e[k] = u_k).
    """

    modulated = True
    ports = (Power("port"), Signal("u", "in", "{port.e}", "effort"))

    def equations(self, s):
        return [e - v for e, v in zip(self._side(s), self._values(s))]


class MSF(_Source):
    """Modulated flow source; u is the flow leaving the source; on a vector domain, component-wise.

    Ports: port (generic power port); u (signal in, the flow [{port.f}]). On a vector domain given at
    construction, one signal input per pair instead: u_<flow name> (planar: u_vx [m/s],
    u_vy [m/s], u_w [rad/s]).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = -u (each pair: port.f[k] = -u_k).
    """

    side, modulated = "f", True
    ports = (Power("port"), Signal("u", "in", "{port.f}", "flow"))

    def equations(self, s):
        return [f + v for f, v in zip(self._side(s), self._values(s))]


def _si_base(value: Any) -> Any:
    if isinstance(value, (int, float)):
        return float(value)
    from .units import ureg

    q = ureg.Quantity(value) if isinstance(value, str) else value
    return float(q.to_base_units().magnitude)


class LawComponent(OnePort):
    """A one-port whose law is an expression string of one local symbol and named SI parameters.

    Subclasses set ``argument`` (the symbol the law reads) and :meth:`law_equations`.
    """

    argument = ""

    def __init__(self, name: str | None = None, /, *, law: str, effects=None, domain=None, **values: Any):
        self.law = law
        known = {st.name for st in self.states}
        self._law_params = tuple(k for k in values if k not in known)
        import sympy  # (a law written as text needs sympy to be read)

        try:
            expr = sympy.sympify(law, locals={n: sympy.Symbol(n, real=True)
                                              for n in (*self._law_params, self.argument, "t")})
        except (sympy.SympifyError, SyntaxError, TypeError) as exc:
            raise ModelError(f"{type(self).__name__} {name or ''}: cannot read law {law!r}: {exc}") from None
        free = {str(x) for x in expr.free_symbols} - {self.argument, *self._law_params}
        if free:
            raise ModelError(f"{type(self).__name__} {name or ''}: law {law!r} uses {sorted(free)}, "
                             f"which are neither {self.argument!r} nor given parameters {list(self._law_params)}")
        super().__init__(name, effects=effects, domain=domain, **{k: (_si_base(v) if k in self._law_params else v)
                                                   for k, v in values.items()})

    def unchecked_dimensions(self) -> tuple[str, ...]:
        """The law's parameters: given as SI numbers, their units are not declared."""
        return tuple(getattr(self, "_law_params", ()))

    def active_parameters(self):
        if not hasattr(self, "_law_params"):
            return []
        return [Param(n, "", None, "law parameter (SI)") for n in self._law_params]

    def options(self):
        return (self.law, self._law_params)

    def _law(self, s, arg):
        env = {n: getattr(s, n) for n in self._law_params}
        env[self.argument] = arg
        env["t"] = s.t
        import sympy

        return sympy.sympify(self.law, locals=env)


class NonlinearC(LawComponent):
    """Capacitance with a nonlinear law e = phi(q): ``NonlinearC(law="q/C0 + k3*q**3", C0=..., k3=...)``.

    Ports: port (generic power port, power in).
    Parameters: the names the law uses, given by keyword (SI; a quantity is converted to SI base units).
    States: q [{port.f} s] = 0.
    Effects: none.
    Equations: q' = port.f; port.e = phi(q).
    """

    argument = "q"
    states = (State("q", "{port.f}*s", 0.0),)

    def equations(self, s):
        return [s.der(s.q) - s.port.f, s.port.e - self._law(s, s.q)]


class NonlinearI(LawComponent):
    """Inertance with a nonlinear law f = phi(p).

    Ports: port (generic power port, power in).
    Parameters: the names the law uses, given by keyword (SI).
    States: p [{port.e} s] = 0.
    Effects: none.
    Equations: p' = port.e; port.f = phi(p).
    """

    argument = "p"
    states = (State("p", "{port.e}*s", 0.0),)

    def equations(self, s):
        return [s.der(s.p) - s.port.e, s.port.f - self._law(s, s.p)]


class NonlinearR(LawComponent):
    """Resistance with a nonlinear law e = phi(f), e.g. ``law="a*f*Abs(f)"``.

    Ports: port (generic power port, power in).
    Parameters: the names the law uses, given by keyword (SI).
    States: none.
    Effects: none.
    Equations: port.e = phi(port.f).
    """

    argument = "f"

    def equations(self, s):
        return [s.port.e - self._law(s, s.port.f)]
