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
from a control port instead of a parameter. The nonlinear forms (NonlinearC,
NonlinearI, NonlinearR) take a law as an expression string in the state (or
flow) and named parameters, which are SI (a quantity given is converted to SI
base units).
"""

from __future__ import annotations

from typing import Any

import sympy

from .components import Component, ModelError, Param, State
from .ports import Power, Signal
from .units import Quantity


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
    Effects: none.
    Equations: port.e = R port.f.
    """

    parameters = (Param("R", "{port.e}/{port.f}", 1.0, "resistance", bounds=">=0"),)

    def equations(self, s):
        return [s.port.e - s.R * s.port.f]


class SE(OnePort):
    """Effort source.

    Ports: port (generic power port).
    Parameters: E [{port.e}] = 0.
    States: none.
    Effects: none.
    Equations: port.e = E.
    """

    parameters = (Param("E", "{port.e}", 0.0, "effort"),)

    def equations(self, s):
        return [s.port.e - s.E]


class SF(OnePort):
    """Flow source; F is the flow leaving the source.

    Ports: port (generic power port).
    Parameters: F [{port.f}] = 0 (flow delivered).
    States: none.
    Effects: none.
    Equations: port.f = -F (power-in convention).
    """

    parameters = (Param("F", "{port.f}", 0.0, "flow delivered"),)

    def equations(self, s):
        return [s.port.f + s.F]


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

    Ports: p1, p2 (generic power ports, power in); m (signal in, the modulus).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: p1.e = m p2.e; p2.f = -m p1.f.
    """

    ports = (Power("p1"), Power("p2"), Signal("m", "in", "", "modulus"))

    def equations(self, s):
        return [s.p1.e - s.m * s.p2.e, s.p2.f + s.m * s.p1.f]


class MGY(TwoPort):
    """Modulated gyrator: its modulus comes from a control port.

    Ports: p1, p2 (generic power ports, power in); r (signal in, the modulus).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: p1.e = -r p2.f; p2.e = r p1.f.
    """

    ports = (Power("p1"), Power("p2"), Signal("r", "in", "", "modulus"))

    def equations(self, s):
        return [s.p1.e + s.r * s.p2.f, s.p2.e - s.r * s.p1.f]


class MR(OnePort):
    """Modulated resistance: the resistance comes from a control port.

    Ports: port (generic power port, power in); u (signal in, the resistance).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = u port.f.
    """

    ports = (Power("port"), Signal("u", "in", "", "resistance"))

    def equations(self, s):
        return [s.port.e - s.u * s.port.f]


class MSE(OnePort):
    """Modulated effort source.

    Ports: port (generic power port); u (signal in, the effort).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = u.
    """

    ports = (Power("port"), Signal("u", "in", "", "effort"))

    def equations(self, s):
        return [s.port.e - s.u]


class MSF(OnePort):
    """Modulated flow source; u is the flow leaving the source.

    Ports: port (generic power port); u (signal in, the flow).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = -u.
    """

    ports = (Power("port"), Signal("u", "in", "", "flow"))

    def equations(self, s):
        return [s.port.f + s.u]


def _si_base(value: Any) -> Any:
    if isinstance(value, (int, float)):
        return float(value)
    q = Quantity(value) if isinstance(value, str) else value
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
