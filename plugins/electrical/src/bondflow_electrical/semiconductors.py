"""Semiconductor devices and the ideal op-amp: ideal diode (events), Shockley diode,
NPN transistor (Ebers-Moll), ideal operational amplifier (nullor).

Exponential laws are continued linearly above ``maxexp`` (the argument of the
exponential), as SPICE and the Modelica diode do, so Newton iterates far from
the solution cannot overflow; below ``maxexp`` the law is the textbook one.
"""

from __future__ import annotations

import sympy

from bondflow import Component, Mode, Param

from .interfaces import TwoPin, pin

#: kT/q at 300 K [V] (k = 1.380649e-23 J/K, q = 1.602176634e-19 C, exact SI values).
THERMAL_VOLTAGE_300K = 1.380649e-23 * 300.0 / 1.602176634e-19


def limited_exp(x: sympy.Expr, xmax: sympy.Expr) -> sympy.Expr:
    """exp(x) for x <= xmax, its tangent exp(xmax) (1 + x - xmax) above (C1-continuous)."""
    return sympy.Piecewise((sympy.exp(x), x <= xmax), (sympy.exp(xmax) * (1 + x - xmax), True))


class IdealDiode(TwoPin):
    """Ideal diode with two modes switched by events.

    Ports: p (anode), n (cathode) (pins).
    Parameters: Ron [ohm] = 0 (resistance when on); Goff [S] = 0 (conductance when off);
    Vknee [V] = 0 (forward voltage at which it turns on).
    States: none.
    Modes: on = 0 (1: conducting; give ``on=1`` if the diode conducts at the start).
    Effects: none.
    Equations: ``p.f + n.f = 0``; on: ``v = Vknee + Ron i``; off: ``i = Goff v``
    (one residual ``on (v - Vknee - Ron i) + (1 - on) (i - Goff v)``).
    Events: on and the current i falls through 0 -> off; off and v rises through Vknee -> on;
    a start check at t = 0 (the function t, at zero and rising there, fires at once by the
    solver's rule for functions departing from zero at a start): a diode that starts off with
    v > Vknee turns on, one that starts on with i < 0 turns off, so the initial mode need not
    be given (``on``) for the circuit's initial state; a consistent one is kept without an event.
    With Goff = 0 a node that only off diodes join to the circuit floats (singular system):
    give Goff a tiny value (1e-9 S) there, e.g. in a bridge rectifier.
    """

    parameters = (Param("Ron", "ohm", 0.0, "resistance when on", bounds=">=0"),
                  Param("Goff", "S", 0.0, "conductance when off", bounds=">=0"),
                  Param("Vknee", "V", 0.0, "forward voltage at which the diode turns on"))
    modes = (Mode("on", 0.0, "1 while conducting"),)

    def law(self, s, v, i):
        return [s.on * (v - s.Vknee - s.Ron * i) + (1 - s.on) * (i - s.Goff * v)]

    def events(self, s):
        v, i = s.p.e - s.n.e, s.p.f
        return [(s.on * i + (1 - s.on), -1, "turns off"), ((1 - s.on) * (v - s.Vknee) - s.on, 1, "turns on"),
                (s.t, 1, "start check")]

    def on_event(self, which, ctx):
        if which < 2:
            ctx.modes["on"] = 0.0 if which == 0 else 1.0
            return
        # the start check: the mode consistent with the initial state (an exact tie keeps the mode)
        v, i = ctx.values["p.e"] - ctx.values["n.e"], ctx.values["p.f"]
        if ctx.modes["on"] == 0.0 and v > self.si_value(self._param("Vknee"), "V"):
            ctx.modes["on"] = 1.0
        elif ctx.modes["on"] == 1.0 and i < 0.0:
            ctx.modes["on"] = 0.0

    def _param(self, name):
        return next(p for p in self.active_parameters() if p.name == name)

    def dissipation(self, s):
        return (s.p.e - s.n.e) * s.p.f


class ShockleyDiode(TwoPin):
    """Junction diode with the Shockley law (and an optional parallel conductance).

    Ports: p (anode), n (cathode) (pins).
    Parameters: Is [A] = 1e-12 (saturation current); N [1] = 1 (emission coefficient);
    Vt [V] = 0.025852 (thermal voltage kT/q at 300 K); Gmin [S] = 0 (parallel conductance);
    maxexp [1] = 40 (exponent above which the law is continued linearly).
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``i = Is (exp(v / (N Vt)) - 1) + Gmin v``
    (exp continued linearly above maxexp).
    """

    parameters = (Param("Is", "A", 1e-12, "saturation current", bounds=">0"),
                  Param("N", "", 1.0, "emission coefficient", bounds=">0"),
                  Param("Vt", "V", THERMAL_VOLTAGE_300K, "thermal voltage kT/q", bounds=">0"),
                  Param("Gmin", "S", 0.0, "parallel conductance", bounds=">=0"),
                  Param("maxexp", "", 40.0, "exponent above which exp is continued linearly", bounds=">0"))

    def law(self, s, v, i):
        return [i - s.Is * (limited_exp(v / (s.N * s.Vt), s.maxexp) - 1) - s.Gmin * v]

    def dissipation(self, s):
        return (s.p.e - s.n.e) * s.p.f


class NPN(Component):
    """NPN bipolar transistor, Ebers-Moll injection model.

    Ports: c (collector), b (base), e (emitter) (pins; flow = current into the pin).
    Parameters: IES [A] = 1e-14 (base-emitter diode saturation current);
    alphaF [1] = 0.99 (forward common-base current gain);
    Vt [V] = 0.025852 (thermal voltage); maxexp [1] = 40 (see the module);
    with the effect ``reverse``: ICS [A] = 1.98e-14 (base-collector diode saturation current;
    reciprocity alphaF IES = alphaR ICS holds for the defaults), alphaR [1] = 0.5 (reverse gain).
    States: none.
    Effects: reverse (default on): the base-collector diode and the reverse transport current;
    without it the model is forward-active only (I_R = 0).
    Equations: (Ebers & Moll 1954, injection form) with
    ``I_F = IES (exp(v_be / Vt) - 1)``, ``I_R = ICS (exp(v_bc / Vt) - 1)`` (0 without ``reverse``):
    ``c.f = alphaF I_F - I_R``; ``e.f = -(I_F - alphaR I_R)``; ``b.f + c.f + e.f = 0``,
    so the base takes ``(1 - alphaF) I_F + (1 - alphaR) I_R``.
    """

    ports = (pin("c", "collector"), pin("b", "base"), pin("e", "emitter"))
    parameters = (Param("IES", "A", 1e-14, "base-emitter saturation current", bounds=">0"),
                  Param("alphaF", "", 0.99, "forward common-base current gain", bounds="(0, 1]"),
                  Param("Vt", "V", THERMAL_VOLTAGE_300K, "thermal voltage kT/q", bounds=">0"),
                  Param("maxexp", "", 40.0, "exponent above which exp is continued linearly", bounds=">0"),
                  Param("ICS", "A", 1.98e-14, "base-collector saturation current", effect="reverse", bounds=">0"),
                  Param("alphaR", "", 0.5, "reverse common-base current gain", effect="reverse", bounds="(0, 1]"))
    effects = {"reverse": "base-collector diode and reverse transport (off: forward-active only)"}
    default_effects = ("reverse",)

    def equations(self, s):
        i_f = s.IES * (limited_exp((s.b.e - s.e.e) / s.Vt, s.maxexp) - 1)
        if "reverse" in s.effects:
            i_r = s.ICS * (limited_exp((s.b.e - s.c.e) / s.Vt, s.maxexp) - 1)
            alpha_r = s.alphaR
        else:
            i_r, alpha_r = 0, 0
        return [s.c.f - (s.alphaF * i_f - i_r), s.e.f + i_f - alpha_r * i_r, s.b.f + s.c.f + s.e.f]

    def dissipation(self, s):
        return s.c.e * s.c.f + s.b.e * s.b.f + s.e.e * s.e.f


class PNP(Component):
    """PNP bipolar transistor, Ebers-Moll injection model (the NPN with all polarities reversed).

    Ports: c (collector), b (base), e (emitter) (pins; flow = current into the pin).
    Parameters: as :class:`NPN`: IES [A] = 1e-14; alphaF [1] = 0.99; Vt [V] = 0.025852;
    maxexp [1] = 40; with the effect ``reverse``: ICS [A] = 1.98e-14, alphaR [1] = 0.5.
    States: none.
    Effects: reverse (default on), as for the NPN.
    Equations: with ``I_F = IES (exp(v_eb / Vt) - 1)``, ``I_R = ICS (exp(v_cb / Vt) - 1)``:
    ``c.f = -(alphaF I_F - I_R)``; ``e.f = I_F - alphaR I_R``; ``b.f + c.f + e.f = 0``.
    """

    ports = NPN.ports
    parameters = NPN.parameters
    effects = NPN.effects
    default_effects = NPN.default_effects

    def equations(self, s):
        i_f = s.IES * (limited_exp((s.e.e - s.b.e) / s.Vt, s.maxexp) - 1)
        if "reverse" in s.effects:
            i_r = s.ICS * (limited_exp((s.c.e - s.b.e) / s.Vt, s.maxexp) - 1)
            alpha_r = s.alphaR
        else:
            i_r, alpha_r = 0, 0
        return [s.c.f + (s.alphaF * i_f - i_r), s.e.f - i_f + alpha_r * i_r, s.b.f + s.c.f + s.e.f]

    def dissipation(self, s):
        return s.c.e * s.c.f + s.b.e * s.b.f + s.e.e * s.e.f


class IdealOpAmp(Component):
    """Ideal operational amplifier (a nullor): no input voltage, no input current, free output.

    Ports: in_p (non-inverting input), in_n (inverting input), out (output) (pins).
    The output current returns through the (implicit) supply to the ground; use the
    amplifier with negative feedback, otherwise the circuit is singular.
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``in_p.e - in_n.e = 0``; ``in_p.f = 0``; ``in_n.f = 0``
    (out.e and out.f are set by the circuit).
    """

    ports = (pin("in_p", "non-inverting input"), pin("in_n", "inverting input"), pin("out", "output"))

    def equations(self, s):
        return [s.in_p.e - s.in_n.e, s.in_p.f, s.in_n.f]


__all__ = ["IdealDiode", "ShockleyDiode", "NPN", "PNP", "IdealOpAmp", "THERMAL_VOLTAGE_300K", "limited_exp"]
