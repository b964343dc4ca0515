"""Hydraulic components: restrictions, pipes, volumes, accumulators, valves, pump, cylinders.

Ports carry pressure [Pa] and volume flow into the component [m**3/s] (see
:mod:`.interfaces`); translational flanges force on the component [N] and
velocity [m/s]; rotational flanges torque [N*m] and angular velocity [rad/s].
Fluid defaults describe a mineral oil (ISO VG 46 near 40 C): density 850
kg/m**3, dynamic viscosity 0.04 Pa*s, effective bulk modulus 1.5 GPa.

Every class docstring has the same sections: Ports, Parameters (SI unit,
default), States (unit, default initial value), Effects, Equations.
"""

from __future__ import annotations

import math

from typing import Any

import sympy

from bondflow import Component, EventContext, Mode, ModelError, Param, Signal, State
from bondflow.units import to_si

from .interfaces import OnePort, TwoPort, hport, orifice_flow
from bondflow import Power

__all__ = ["Tank", "Chamber", "Accumulator", "Orifice", "Pipe", "CheckValve", "ReliefValve", "Pump",
           "SingleActingCylinder", "DoubleActingCylinder", "DirectionalValve43"]

RHO, MU, BETA = 850.0, 0.04, 1.5e9


def _pressures_to_strains(cls_name: str, name: str | None, values: dict[str, Any],
                          pairs: tuple[tuple[str, str], ...]) -> dict[str, Any]:
    """Turn initial pressures given by keyword (``p=...``) into the strain states p / beta.

    The compressible volumes integrate the volumetric compression (strain = p / beta, of order
    1e-3) instead of the pressure: in SI a pressure derivative (~1e9 Pa/s) and a volume flow
    (~1e-4 m**3/s) in one Newton system differ by 13 orders of magnitude, too many for the
    consistent initialisation to resolve.
    """
    out = dict(values)
    for p_key, strain_key in pairs:
        if p_key in out:
            if strain_key in out:
                raise ModelError(f"{cls_name} {name or ''}: give the initial pressure {p_key!r} or the strain "
                                 f"{strain_key!r}, not both")
            where = f"{cls_name} {name or ''}: initial pressure {p_key!r}"
            beta = to_si(out.get("beta", BETA), "Pa", f"{cls_name} {name or ''}: parameter 'beta'")
            out[strain_key] = to_si(out.pop(p_key), "Pa", where) / beta
    return out


def _fluid_rho(effect=None) -> Param:
    return Param("rho", "kg/m**3", RHO, "fluid density", effect=effect, bounds=">0")


def _flange(name: str, doc: str) -> Power:
    return Power(name, "translational", doc)


class Tank(OnePort):
    """A reservoir at a fixed pressure that keeps count of the fluid it receives.

    Ports: port (hydraulic).
    Parameters: p [Pa] = 0.0 (tank pressure, gauge).
    States: V [m**3] = 0.0 (volume received since the start).
    Effects: none.
    Equations: port.e = p; V' = port.f.
    """

    parameters = (Param("p", "Pa", 0.0, "tank pressure"),)
    states = (State("V", "m**3", 0.0, "volume received"),)

    def equations(self, s):
        return [s.port.e - s.p, s.der(s.V) - s.port.f]


class Chamber(OnePort):
    """A fixed volume of compressible fluid (a hydraulic capacitance).

    Ports: port (hydraulic).
    Parameters: V [m**3] = 1e-3 (volume); beta [Pa] = 1.5e9 (effective bulk modulus).
    States: strain [1] = 0.0 (volumetric compression p / beta; give the initial pressure as
      ``p="50 bar"`` instead).
    Effects: none.
    Equations: V strain' = port.f; port.e = beta strain (so (V / beta) p' = port.f).
    """

    parameters = (Param("V", "m**3", 1e-3, "volume", bounds=">0"),
                  Param("beta", "Pa", BETA, "effective bulk modulus", bounds=">0"))
    states = (State("strain", "", 0.0, "volumetric compression p / beta"),)

    def __init__(self, name: str | None = None, /, **kw: Any):
        effects = kw.pop("effects", None)
        super().__init__(name, effects=effects, **_pressures_to_strains("Chamber", name, kw, (("p", "strain"),)))

    def equations(self, s):
        return [s.V * s.der(s.strain) - s.port.f, s.port.e - s.beta * s.strain]

    def energy(self, s):
        return s.V * s.beta * s.strain ** 2 / 2


class Accumulator(OnePort):
    """A gas-charged (bladder) accumulator, polytropic gas law.

    Valid while the bladder holds fluid (pressure at or above the precharge p0); start it with
    the fluid volume that matches the initial pressure, Vf = V0 (1 - (p0/p)**(1/n)).

    Ports: port (hydraulic).
    Parameters: p0 [Pa] = 5e6 (gas precharge pressure); V0 [m**3] = 1e-3 (gas volume at
      precharge); n [1] = 1.4 (polytropic exponent: 1 isothermal, 1.4 adiabatic).
    States: Vf [m**3] = 0.0 (fluid volume inside).
    Effects: none.
    Equations: Vf' = port.f; port.e = p0 (V0 / (V0 - Vf))**n.
    """

    parameters = (Param("p0", "Pa", 5e6, "gas precharge pressure", bounds=">0"),
                  Param("V0", "m**3", 1e-3, "gas volume at precharge", bounds=">0"),
                  Param("n", "", 1.4, "polytropic exponent", bounds=">0"))
    states = (State("Vf", "m**3", 0.0, "fluid volume"),)

    def equations(self, s):
        return [s.der(s.Vf) - s.port.f, s.port.e - s.p0 * (s.V0 / (s.V0 - s.Vf)) ** s.n]

    def energy(self, s):
        # work done on the gas from Vg = V0: integral of p dVf (n != 1)
        vg = s.V0 - s.Vf
        return s.p0 * s.V0 ** s.n * (vg ** (1 - s.n) - s.V0 ** (1 - s.n)) / (s.n - 1)


class Orifice(TwoPort):
    """A sharp-edged orifice: turbulent square-root law, laminar (linear) near zero flow.

    Ports: a, b (hydraulic).
    Parameters: A [m**2] = 1e-5 (opening area); Cd [1] = 0.61 (discharge coefficient);
      rho [kg/m**3] = 850 (density); dp_tr [Pa] = 1e3 (laminar-turbulent transition pressure
      drop: the law is linear well below it and turbulent, within 1 %, above 5 dp_tr).
    States: none.
    Effects: none.
    Equations: a.f + b.f = 0; a.f = Cd A sqrt(2/rho) dp / (dp**2 + dp_tr**2)**(1/4), dp = a.e - b.e.
    """

    parameters = (Param("A", "m**2", 1e-5, "opening area", bounds=">=0"),
                  Param("Cd", "", 0.61, "discharge coefficient", bounds=">0"),
                  _fluid_rho(), Param("dp_tr", "Pa", 1e3, "laminar-turbulent transition pressure drop", bounds=">0"))

    def law(self, s, dp, Q):
        return [Q - orifice_flow(s.Cd, s.A, s.rho, dp, s.dp_tr)]

    def dissipation(self, s):
        return (s.a.e - s.b.e) * s.a.f


class Pipe(Component):
    """A lumped pipe segment: friction and fluid inertia in series, then the line's compliance at b.

    Ports: a, b (hydraulic).
    Parameters: L [m] = 1.0 (length); d [m] = 0.01 (inner diameter); "friction": mu [Pa*s] =
      0.04 (dynamic viscosity); "inertia": rho [kg/m**3] = 850 (density); "compliance": beta
      [Pa] = 1.5e9 (effective bulk modulus of fluid and wall).
    States: "inertia": Q [m**3/s] = 0.0 (flow through the segment); "compliance": strain [1] = 0.0
      (compression p / beta of the line volume, at b; give ``p=`` the initial pressure instead).
    Effects: "friction" (default): laminar (Hagen-Poiseuille) loss R = 128 mu L / (pi d**4);
      "inertia": I = rho L / A of the fluid column; "compliance": C = A L / beta.
      With none the pipe is an ideal connection (a.e = b.e).
    Equations: a.e - b.e = R a.f (+ I Q', Q = a.f with inertia);
      compliance: A L strain' = a.f + b.f, b.e = beta strain; otherwise a.f + b.f = 0.
    """

    ports = (hport("a"), hport("b"))
    parameters = (Param("L", "m", 1.0, "length", bounds=">0"), Param("d", "m", 0.01, "inner diameter", bounds=">0"),
                  Param("mu", "Pa*s", MU, "dynamic viscosity", effect="friction", bounds=">=0"),
                  _fluid_rho("inertia"),
                  Param("beta", "Pa", BETA, "effective bulk modulus", effect="compliance", bounds=">0"))
    states = (State("Q", "m**3/s", 0.0, "flow through the segment", effect="inertia"),
              State("strain", "", 0.0, "compression p / beta of the line volume", effect="compliance"))
    effects = {"friction": "laminar wall friction (Hagen-Poiseuille)", "inertia": "fluid inertia",
               "compliance": "compressibility of the line volume"}
    default_effects = ("friction",)

    def __init__(self, name: str | None = None, /, **kw: Any):
        effects = kw.pop("effects", None)
        super().__init__(name, effects=effects, **_pressures_to_strains("Pipe", name, kw, (("p", "strain"),)))

    def equations(self, s):
        area = sympy.pi * s.d ** 2 / 4
        drop = s.a.e - s.b.e
        out = []
        if "friction" in s.effects:
            drop = drop - 128 * s.mu * s.L / (sympy.pi * s.d ** 4) * s.a.f
        if "inertia" in s.effects:
            out += [s.rho * s.L / area * s.der(s.Q) - drop, s.a.f - s.Q]
        else:
            out += [drop]
        if "compliance" in s.effects:
            out += [area * s.L * s.der(s.strain) - (s.a.f + s.b.f), s.b.e - s.beta * s.strain]
        else:
            out += [s.a.f + s.b.f]
        return out

    def energy(self, s):
        area = sympy.pi * s.d ** 2 / 4
        e = 0
        if "inertia" in s.effects:
            e += s.rho * s.L / area * s.Q ** 2 / 2
        if "compliance" in s.effects:
            e += area * s.L * s.beta * s.strain ** 2 / 2
        return e

    def dissipation(self, s):
        if "friction" not in s.effects:
            return 0
        return 128 * s.mu * s.L / (sympy.pi * s.d ** 4) * s.a.f ** 2


class _PressureValve(TwoPort):
    """Opens when dp = a.e - b.e rises to p_open, closes when the flow through it falls to zero.

    Subclasses name the opening pressure parameter (``_p_open``).
    """

    _p_open = "p_open"
    modes = (Mode("open", 0.0, "1 open, 0 closed (give open=1 if it starts above its opening pressure)"),)

    def law(self, s, dp, Q):
        po = getattr(s, self._p_open)
        return [Q - s.open * s.G * (dp - po) - (1 - s.open) * s.G_leak * dp]

    def events(self, s):
        po = getattr(s, self._p_open)
        dp = s.a.e - s.b.e
        return [((1 - s.open) * (dp - po) - s.open * po, 1, "opens"),  # closed: dp reaches the opening pressure
                (s.open * (dp - po) + (1 - s.open) * po, -1, "closes")]  # open: the flow G (dp - p_open) falls to 0

    def on_event(self, which: int, ctx: EventContext) -> None:
        ctx.modes["open"] = 1.0 if which == 0 else 0.0

    def dissipation(self, s):
        return (s.a.e - s.b.e) * s.a.f


class CheckValve(_PressureValve):
    """A check (non-return) valve: flow from a to b only, once dp exceeds the cracking pressure (events).

    Ports: a (inlet), b (outlet) (hydraulic).
    Parameters: p_crack [Pa] = 1e4 (cracking pressure); G [m**3/(s*Pa)] = 1e-9 (conductance when
      open, per Pa above cracking); G_leak [m**3/(s*Pa)] = 1e-15 (leakage when closed).
    States: none.
    Modes: open = 0.0.
    Effects: none.
    Equations: a.f + b.f = 0; open: a.f = G (dp - p_crack); closed: a.f = G_leak dp;
      closed -> open when dp rises to p_crack, open -> closed when dp falls to p_crack (a.f -> 0).
    """

    _p_open = "p_crack"
    parameters = (Param("p_crack", "Pa", 1e4, "cracking pressure"),
                  Param("G", "m**3/(s*Pa)", 1e-9, "conductance when open", bounds=">=0"),
                  Param("G_leak", "m**3/(s*Pa)", 1e-15, "leakage conductance when closed", bounds=">=0"))


class ReliefValve(_PressureValve):
    """A direct pressure-relief valve: opens from a to b at its set pressure (events).

    Ports: a (pressure line), b (tank) (hydraulic).
    Parameters: p_set [Pa] = 1e7 (set / cracking pressure, 100 bar); G [m**3/(s*Pa)] = 1e-9
      (pressure-override conductance: flow per Pa above p_set); G_leak [m**3/(s*Pa)] = 1e-15.
    States: none.
    Modes: open = 0.0.
    Effects: none.
    Equations: a.f + b.f = 0; open: a.f = G (dp - p_set); closed: a.f = G_leak dp.
    """

    _p_open = "p_set"
    parameters = (Param("p_set", "Pa", 1e7, "set pressure"),
                  Param("G", "m**3/(s*Pa)", 1e-9, "pressure-override conductance", bounds=">=0"),
                  Param("G_leak", "m**3/(s*Pa)", 1e-15, "leakage conductance when closed", bounds=">=0"))


class Pump(Component):
    """A fixed-displacement pump driven by a shaft (run backwards it is a motor).

    Ports: shaft (rotational flange); a (suction), b (pressure) (hydraulic).
    Parameters: D [m**3/rad] = 1.59e-7 (displacement, 1 cm**3/rev; give "10 cm**3/revolution");
      "leakage": G_leak [m**3/(s*Pa)] = 1e-12 (internal leakage from b back to a).
    States: none.
    Effects: "leakage": internal leakage proportional to the pressure rise.
    Equations: a.f + b.f = 0; -b.f = D shaft.f (- G_leak (b.e - a.e)); shaft.e = D (b.e - a.e).
    """

    ports = (Power("shaft", "rotational", "drive shaft: torque on the pump [N*m], speed [rad/s]"),
             hport("a", "suction"), hport("b", "pressure side"))
    parameters = (Param("D", "m**3/rad", 1e-6 / (2 * math.pi), "displacement"),
                  Param("G_leak", "m**3/(s*Pa)", 1e-12, "internal leakage conductance", effect="leakage", bounds=">=0"))
    effects = {"leakage": "internal leakage from the pressure side back to suction"}

    def equations(self, s):
        rise = s.b.e - s.a.e
        leak = s.G_leak * rise if "leakage" in s.effects else 0
        return [s.a.f + s.b.f, -s.b.f - s.D * s.shaft.f + leak, s.shaft.e - s.D * rise]

    def dissipation(self, s):
        return s.G_leak * (s.b.e - s.a.e) ** 2 if "leakage" in s.effects else 0


class SingleActingCylinder(Component):
    """A single-acting (plunger) cylinder: pressure on the cap side pushes the rod out.

    The body is fixed; the rod flange moves, extension positive.

    Ports: a (hydraulic, cap chamber); rod (translational flange).
    Parameters: A [m**2] = 1e-3 (piston area); "compliance": V0 [m**3] = 1e-4 (dead volume at
      x = 0), beta [Pa] = 1.5e9 (bulk modulus).
    States: x [m] = 0.0 (extension); "compliance": strain [1] = 0.0 (compression p / beta of the
      chamber; give ``p=`` the initial pressure instead).
    Effects: "compliance": the chamber's fluid is compressible (volume V0 + A x).
    Equations: x' = rod.f; rod.e = -A a.e; ideal: a.f = A rod.f;
      compliance: (V0 + A x) strain' = a.f - A rod.f, a.e = beta strain.
    """

    ports = (hport("a", "cap chamber"), _flange("rod", "rod: force on the cylinder [N], rod velocity [m/s]"))
    parameters = (Param("A", "m**2", 1e-3, "piston area", bounds=">0"),
                  Param("V0", "m**3", 1e-4, "dead volume", effect="compliance", bounds=">0"),
                  Param("beta", "Pa", BETA, "bulk modulus", effect="compliance", bounds=">0"))
    states = (State("x", "m", 0.0, "extension"),
              State("strain", "", 0.0, "volumetric compression p / beta", effect="compliance"))
    effects = {"compliance": "compressible chamber"}

    def __init__(self, name: str | None = None, /, **kw: Any):
        effects = kw.pop("effects", None)
        super().__init__(name, effects=effects,
                         **_pressures_to_strains("SingleActingCylinder", name, kw, (("p", "strain"),)))

    def equations(self, s):
        v = s.rod.f
        out = [s.der(s.x) - v]
        if "compliance" in s.effects:
            out += [(s.V0 + s.A * s.x) * s.der(s.strain) - (s.a.f - s.A * v), s.a.e - s.beta * s.strain,
                    s.rod.e + s.A * s.a.e]
        else:
            out += [s.a.f - s.A * v, s.rod.e + s.A * s.a.e]
        return out


class DoubleActingCylinder(Component):
    """A double-acting cylinder with a single rod: pressure on either side of the piston.

    The body is fixed; the rod flange moves, extension positive.

    Ports: a (hydraulic, cap side), b (hydraulic, rod side); rod (translational flange).
    Parameters: A_a [m**2] = 1e-3 (piston area); A_b [m**2] = 5e-4 (annulus area, piston minus rod);
      "compliance": V_a0 [m**3] = 1e-4, V_b0 [m**3] = 1e-4 (dead volumes), stroke [m] = 0.5 (the
      rod side holds V_b0 + A_b (stroke - x)), beta [Pa] = 1.5e9.
    States: x [m] = 0.0 (extension); "compliance": strain_a, strain_b [1] = 0.0 (compressions
      p / beta of the chambers; give ``p_a=``, ``p_b=`` the initial pressures instead).
    Effects: "compliance": both chambers compressible.
    Equations: x' = rod.f; rod.e = -(A_a p_a - A_b p_b); ideal: a.f = A_a rod.f, b.f = -A_b rod.f,
      p_a = a.e, p_b = b.e; compliance: V_a strain_a' = a.f - A_a rod.f, V_b strain_b' = b.f + A_b rod.f
      (V_a = V_a0 + A_a x, V_b = V_b0 + A_b (stroke - x)), p_a = a.e = beta strain_a, p_b = b.e = beta strain_b.
    """

    ports = (hport("a", "cap side"), hport("b", "rod side"),
             _flange("rod", "rod: force on the cylinder [N], rod velocity [m/s]"))
    parameters = (Param("A_a", "m**2", 1e-3, "piston area", bounds=">0"),
                  Param("A_b", "m**2", 5e-4, "annulus area", bounds=">0"),
                  Param("V_a0", "m**3", 1e-4, "cap-side dead volume", effect="compliance", bounds=">0"),
                  Param("V_b0", "m**3", 1e-4, "rod-side dead volume", effect="compliance", bounds=">0"),
                  Param("stroke", "m", 0.5, "stroke", effect="compliance", bounds=">0"),
                  Param("beta", "Pa", BETA, "bulk modulus", effect="compliance", bounds=">0"))
    states = (State("x", "m", 0.0, "extension"),
              State("strain_a", "", 0.0, "cap-side compression p_a / beta", effect="compliance"),
              State("strain_b", "", 0.0, "rod-side compression p_b / beta", effect="compliance"))
    effects = {"compliance": "compressible chambers"}

    def __init__(self, name: str | None = None, /, **kw: Any):
        effects = kw.pop("effects", None)
        super().__init__(name, effects=effects, **_pressures_to_strains(
            "DoubleActingCylinder", name, kw, (("p_a", "strain_a"), ("p_b", "strain_b"))))

    def equations(self, s):
        v = s.rod.f
        out = [s.der(s.x) - v]
        if "compliance" in s.effects:
            va = s.V_a0 + s.A_a * s.x
            vb = s.V_b0 + s.A_b * (s.stroke - s.x)
            out += [va * s.der(s.strain_a) - (s.a.f - s.A_a * v), vb * s.der(s.strain_b) - (s.b.f + s.A_b * v),
                    s.a.e - s.beta * s.strain_a, s.b.e - s.beta * s.strain_b,
                    s.rod.e + s.A_a * s.a.e - s.A_b * s.b.e]
        else:
            out += [s.a.f - s.A_a * v, s.b.f + s.A_b * v, s.rod.e + s.A_a * s.a.e - s.A_b * s.b.e]
        return out


class DirectionalValve43(Component):
    """A 4/3 closed-centre directional valve driven by a control signal.

    u = +1 connects P to A and B to T, u = -1 connects P to B and A to T, u = 0 blocks all
    ports (apart from leakage); in between each path opens in proportion to |u| (u is clipped to
    [-1, 1]). Each path is an orifice (:func:`~bondflow_hydraulic.interfaces.orifice_flow`).

    Ports: P (supply), T (tank), A, B (hydraulic); u (signal in, 1): spool command.
    Parameters: A_max [m**2] = 1e-5 (opening of each path at |u| = 1); A_leak [m**2] = 1e-9
      (opening of every path when closed); Cd [1] = 0.61; rho [kg/m**3] = 850; dp_tr [Pa] = 1e3.
    States: none.
    Effects: none.
    Equations: with c = clip(u, -1, 1), a+ = A_max max(c, 0) + A_leak, a- = A_max max(-c, 0) + A_leak,
      Q_PA = q(a+, p_P - p_A), Q_BT = q(a+, p_B - p_T), Q_PB = q(a-, p_P - p_B), Q_AT = q(a-, p_A - p_T);
      P.f = Q_PA + Q_PB; A.f = Q_AT - Q_PA; B.f = Q_BT - Q_PB; T.f = -(Q_AT + Q_BT).
    """

    ports = (hport("P", "supply"), hport("T", "tank"), hport("A", "work port A"), hport("B", "work port B"),
             Signal("u", "in", "", "spool command in [-1, 1]"))
    parameters = (Param("A_max", "m**2", 1e-5, "opening of each path at full stroke", bounds=">=0"),
                  Param("A_leak", "m**2", 1e-9, "leakage opening of every path", bounds=">=0"),
                  Param("Cd", "", 0.61, "discharge coefficient", bounds=">0"), _fluid_rho(),
                  Param("dp_tr", "Pa", 1e3, "laminar-turbulent transition pressure drop", bounds=">0"))

    def equations(self, s):
        c = (sympy.Abs(s.u + 1) - sympy.Abs(s.u - 1)) / 2
        plus = s.A_max * (c + sympy.Abs(c)) / 2 + s.A_leak
        minus = s.A_max * (sympy.Abs(c) - c) / 2 + s.A_leak

        def q(area, dp):
            return orifice_flow(s.Cd, area, s.rho, dp, s.dp_tr)

        pP, pT, pA, pB = s.P.e, s.T.e, s.A.e, s.B.e
        qpa, qbt, qpb, qat = q(plus, pP - pA), q(plus, pB - pT), q(minus, pP - pB), q(minus, pA - pT)
        return [s.P.f - qpa - qpb, s.A.f - qat + qpa, s.B.f - qbt + qpb, s.T.f + qat + qbt]

    def dissipation(self, s):
        return s.P.e * s.P.f + s.T.e * s.T.f + s.A.e * s.A.f + s.B.e * s.B.f
