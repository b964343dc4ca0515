"""Passive mechanical components: translational and rotational.

Translational flanges carry force [N] / velocity [m/s], rotational flanges
torque [N*m] / angular velocity [rad/s]; the effort is the force (torque) *on
the component* at the flange (see :mod:`.interfaces`). Positions and angles
are integrals of velocities (the velocity formulation).

Every class docstring has the same sections: Ports, Parameters (SI unit,
default), States (unit, default initial value), Effects, Equations.
"""

from __future__ import annotations

from typing import Any

import sympy

from bondflow import EventContext, Mode, ModelError, Param, State, Var
from bondflow.effects import HEAT_PORT
from bondflow.elements import LawComponent

from .interfaces import (OneFlange, RotationalOneFlange, RotationalTwoFlange, TwoFlange, flange,
                         rotational_flange)
from bondflow import Component

__all__ = ["Mass", "Fixed", "Spring", "CubicSpring", "NonlinearSpring", "Damper", "TranslationalSpringDamper",
           "Friction", "HardStop", "Inertia", "RotationalFixed", "TorsionSpring", "TorsionDamper", "RotationalFriction",
           "Gear", "RackPinion", "Lever"]


# ----- translational ------------------------------------------------------------------------------
class Mass(OneFlange):
    """A sliding mass (a rigid body moving along one axis).

    Ports: flange (translational): the force on the mass [N], its velocity [m/s].
    Parameters: m [kg] = 1.0 (mass); g [m/s**2] = 9.80665 (gravitational acceleration
      along -axis; only with the "gravity" effect).
    States: x [m] = 0.0 (position); v [m/s] = 0.0 (velocity).
    Effects: "gravity": the weight m*g acts along the negative axis.
    Equations: m v' = flange.e (- m g with gravity); flange.f = v; x' = v.
    """

    parameters = (Param("m", "kg", 1.0, "mass", bounds=">0"),
                  Param("g", "m/s**2", 9.80665, "gravitational acceleration (along -axis)", effect="gravity"))
    states = (State("x", "m", 0.0, "position"), State("v", "m/s", 0.0, "velocity"))
    effects = {"gravity": "the weight m*g acts along the negative axis"}

    def equations(self, s):
        weight = s.m * s.g if "gravity" in s.effects else 0
        return [s.m * s.der(s.v) - s.flange.e + weight, s.flange.f - s.v, s.der(s.x) - s.v]

    def energy(self, s):
        return s.m * s.v ** 2 / 2 + (s.m * s.g * s.x if "gravity" in s.effects else 0)


class Fixed(OneFlange):
    """A fixed point (the translational reference, velocity zero).

    Ports: flange (translational).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.f = 0 (the force on it, flange.e, is whatever holds the point).
    """

    def equations(self, s):
        return [s.flange.f]

    def energy(self, s):  # stores nothing and loses nothing
        return 0


class Spring(TwoFlange):
    """A linear translational spring.

    Ports: a, b (translational flanges).
    Parameters: k [N/m] = 1000.0 (stiffness).
    States: x [m] = 0.0 (elongation: x_b - x_a minus the unstretched length).
    Effects: none.
    Equations: a.e + b.e = 0; x' = b.f - a.f; b.e = k x (b.e > 0 in tension).
    """

    parameters = (Param("k", "N/m", 1000.0, "stiffness", bounds=">0"),)
    states = (State("x", "m", 0.0, "elongation"),)

    def law(self, s, v, f):
        return [s.der(s.x) - v, f - s.k * s.x]

    def energy(self, s):
        return s.k * s.x ** 2 / 2


class CubicSpring(TwoFlange):
    """A hardening (k3 > 0) or softening (k3 < 0) spring, the Duffing law.

    Ports: a, b (translational flanges).
    Parameters: k [N/m] = 1000.0 (linear stiffness); k3 [N/m**3] = 0.0 (cubic coefficient).
    States: x [m] = 0.0 (elongation).
    Effects: none.
    Equations: a.e + b.e = 0; x' = b.f - a.f; b.e = k x + k3 x**3.
    """

    parameters = (Param("k", "N/m", 1000.0, "linear stiffness", bounds=">0"),
                  Param("k3", "N/m**3", 0.0, "cubic coefficient"))
    states = (State("x", "m", 0.0, "elongation"),)

    def law(self, s, v, f):
        return [s.der(s.x) - v, f - s.k * s.x - s.k3 * s.x ** 3]

    def energy(self, s):
        return s.k * s.x ** 2 / 2 + s.k3 * s.x ** 4 / 4


class NonlinearSpring(LawComponent):
    """A spring with any force law of the elongation: ``NonlinearSpring(law="k*x + c*sinh(x/x0)", k=..., ...)``.

    Ports: a, b (translational flanges).
    Parameters: those named in ``law``, in SI units (a quantity given is converted to SI base
      units; there are no defaults).
    States: x [m] = 0.0 (elongation).
    Effects: none.
    Equations: a.e + b.e = 0; x' = b.f - a.f; b.e = law(x) [N].
    """

    argument = "x"
    ports = (flange("a"), flange("b"))
    states = (State("x", "m", 0.0, "elongation"),)

    def equations(self, s):
        return [s.a.e + s.b.e, s.der(s.x) - (s.b.f - s.a.f), s.b.e - self._law(s, s.x)]


class Damper(TwoFlange):
    """A linear (viscous) translational damper.

    Ports: a, b (translational flanges).
    Parameters: d [N*s/m] = 10.0 (damping coefficient).
    States: none.
    Effects: thermal (a heat port ``heat``: the power d v**2 leaves there as heat).
    Equations: a.e + b.e = 0; b.e = d (b.f - a.f).
    """

    parameters = (Param("d", "N*s/m", 10.0, "damping coefficient", bounds=">=0"),)
    effects = {"thermal": HEAT_PORT}

    def law(self, s, v, f):
        return [f - s.d * v]

    def dissipation(self, s):
        return s.d * (s.b.f - s.a.f) ** 2


class TranslationalSpringDamper(TwoFlange):
    """A spring and a damper in parallel (Kelvin-Voigt).

    Ports: a, b (translational flanges).
    Parameters: k [N/m] = 1000.0 (stiffness); d [N*s/m] = 10.0 (damping coefficient).
    States: x [m] = 0.0 (elongation).
    Effects: thermal (a heat port ``heat``: the power d v**2 leaves there as heat).
    Equations: a.e + b.e = 0; x' = b.f - a.f; b.e = k x + d (b.f - a.f).
    """

    parameters = (Param("k", "N/m", 1000.0, "stiffness", bounds=">0"),
                  Param("d", "N*s/m", 10.0, "damping coefficient", bounds=">=0"))
    states = (State("x", "m", 0.0, "elongation"),)
    effects = {"thermal": HEAT_PORT}

    def law(self, s, v, f):
        return [s.der(s.x) - v, f - s.k * s.x - s.d * v]

    def energy(self, s):
        return s.k * s.x ** 2 / 2

    def dissipation(self, s):
        return s.d * (s.b.f - s.a.f) ** 2


# ----- friction with stick-slip (shared by both domains) -----------------------------------------
def _friction_parameters(force: str, damping: str) -> tuple[Param, ...]:
    return (
        Param("Fc", force, 1.0, "Coulomb (kinetic) friction force while slipping", bounds=">0"),
        Param("Fs", force, 1.2, "static friction limit while stuck (Fs >= Fc > 0)", bounds=">0"),
        Param("d", damping, 0.0, "viscous friction coefficient while slipping", bounds=">=0"),
        Param("t_arm", "s", 1e-9, "time after sticking before a breakaway can be detected: at a velocity "
                                  "reversal under a force above Fs the stick lasts this long", bounds=">0"),
    )


class _StickSlip:
    """The stick-slip law shared by :class:`Friction` and :class:`RotationalFriction`.

    Stuck, the relative velocity is zero and the friction force ``lam`` is an unknown (a
    constraint force, index 2). Its structure is the same in both modes: an impulse state ``w``
    with ``w' = lam`` carries the velocity constraint while slipping (``w = 0`` then forces
    ``lam = 0``), so the compiler sees one fixed pattern.
    """

    modes = (Mode("stuck", 1.0, "1 stuck (no relative motion), 0 slipping"),
             Mode("dir", 1.0, "slip direction while slipping: +1 or -1"),
             Mode("t_stick", 0.0, "time [s] the current stick began", unit="s"))
    effects = {"thermal": HEAT_PORT}

    def law(self, s, v, f):
        st = s.stuck
        return [f - st * s.lam - (1 - st) * (s.dir * s.Fc + s.d * v),
                s.der(s.w) - s.lam,
                st * v + (1 - st) * s.w]

    def events(self, s):
        st = s.stuck
        v = s.b.f - s.a.f
        armed = sympy.Heaviside(s.t_stick + s.t_arm - s.t, 0)  # 1 during the first t_arm of a stick
        return [((1 - st) * s.dir * v + st, -1, "sticks"),  # slipping: the relative velocity reaches zero
                (st * (sympy.Abs(s.lam) - s.Fs - armed * (sympy.Abs(s.lam) + s.Fs)) - (1 - st), 1, "breaks away")]

    def on_event(self, which: int, ctx: EventContext) -> None:
        if which == 0:
            ctx.modes["stuck"] = 1.0
            ctx.modes["t_stick"] = ctx.t
            ctx.reset["w"] = 0.0
        else:
            lam = ctx.values["lam"]
            ctx.modes["stuck"] = 0.0
            if lam != 0.0:
                ctx.modes["dir"] = 1.0 if lam > 0 else -1.0
            ctx.reset["w"] = 0.0

    def dissipation(self, s):
        return s.b.e * (s.b.f - s.a.f)


class Friction(_StickSlip, TwoFlange):
    """Coulomb plus viscous friction between two flanges, with stick-slip (events).

    Ports: a, b (translational flanges); v = b.f - a.f is the sliding velocity of b on a.
    Parameters: Fc [N] = 1.0 (Coulomb force while slipping); Fs [N] = 1.2 (static limit,
      Fs >= Fc > 0); d [N*s/m] = 0.0 (viscous coefficient while slipping); t_arm [s] = 1e-9
      (minimum stick duration at a velocity reversal).
    States: w [N*s] = 0.0 (impulse of the stick force since the stick began; 0 while slipping).
    Variables: lam [N] (the stick force while stuck, 0 while slipping).
    Modes: stuck = 1.0 (1 stuck, 0 slipping: give stuck=0 and dir=+-1 to start sliding);
      dir = 1.0 (slip direction); t_stick = 0.0 (start of the current stick).
    Effects: thermal (a heat port ``heat``: the friction power b.e v leaves there as heat).
    Equations: a.e + b.e = 0;
      stuck:    b.f - a.f = 0 and b.e = lam (lam is whatever keeps v = 0);
      slipping: b.e = dir Fc + d v with dir = sign(v), and lam = 0 (via w = 0, w' = lam).
    Events: slipping -> stuck when dir*v falls through zero; stuck -> slipping when
      |lam| rises above Fs (dir = sign(lam)). At a reversal under a force above Fs the stick
      lasts t_arm, then the element slips the other way.
    """

    parameters = _friction_parameters("N", "N*s/m")
    states = (State("w", "N*s", 0.0, "impulse of the stick force since the stick began"),)
    variables = (Var("lam", "N", 0.0, "stick force"),)


class HardStop(TwoFlange):
    """A one-sided end stop on the relative position s = x_b - x_a (compose two for both sides).

    Ports: a, b (translational flanges).
    Parameters: s_limit [m] = 0.0 (where the stop is); "stiff": k [N/m] = 1e6 (contact
      stiffness), d [N*s/m] = 100.0 (contact damping); "impact": e [1] = 0.8 (coefficient of
      restitution), v_rest [m/s] = 1e-4 (a rebound slower than this rests on the stop instead
      of bouncing on forever), t_arm [s] = 1e-9 (how long the rebound velocity is held).
    Options: side = "lower" (default: the stop keeps s >= s_limit) or "upper" (s <= s_limit).
    States: s [m] = 0.0 (relative position; set its initial value); "impact": w [N*s] = 0.0
      (impulse while held).
    Variables: "impact": lam [N] (the contact force while held or resting).
    Modes: "stiff": contact = 0.0 (1 in contact: give contact=1 if it starts penetrating);
      "impact": hold, v_in, t_hold (set at the impact).
    Effects: "stiff" (default): a penalty spring-damper while penetrating;
      "impact": an event at contact resets the relative velocity to -e times its value before
      (it replaces "stiff" when both are chosen); with neither the stop is inactive (no force).
    Equations: a.e + b.e = 0; s' = b.f - a.f; with pen = side (s_limit - s) (side +1 lower, -1 upper):
      "stiff": b.e = -side contact (k pen - d side v), contact = 1 while pen > 0 (events);
      "impact": free: b.e = 0; at pen = 0 (closing) hold v = -e v_in for t_arm (the solver
      projects the velocities onto this constraint: the velocity reset) or, when e |v_in| <
      v_rest, rest (v = 0) until the contact force would pull.
    """

    parameters = (
        Param("s_limit", "m", 0.0, "position of the stop (relative position s = x_b - x_a)"),
        Param("k", "N/m", 1e6, "contact stiffness", effect="stiff", bounds=">0"),
        Param("d", "N*s/m", 100.0, "contact damping", effect="stiff", bounds=">=0"),
        Param("e", "", 0.8, "coefficient of restitution", effect="impact", bounds="[0, 1]"),
        Param("v_rest", "m/s", 1e-4, "rebounds slower than this rest on the stop", effect="impact", bounds=">=0"),
        Param("t_arm", "s", 1e-9, "how long the rebound velocity is held", effect="impact", bounds=">0"),
    )
    states = (State("s", "m", 0.0, "relative position x_b - x_a"),
              State("w", "N*s", 0.0, "impulse while held", effect="impact"))
    variables = (Var("lam", "N", 0.0, "contact force while held", effect="impact"),)
    modes = (Mode("contact", 0.0, "stiff: 1 while penetrating"), Mode("hold", 0.0, "impact: 1 while held"),
             Mode("v_in", 0.0, "impact: relative velocity before the impact [m/s]", unit="m/s"),
             Mode("t_hold", 0.0, "impact: time of the impact [s]", unit="s"))
    effects = {"stiff": "penalty spring-damper contact", "impact": "impact with restitution (velocity reset)"}
    default_effects = ("stiff",)

    def __init__(self, name: str | None = None, /, *, side: str = "lower", **kw: Any):
        if side not in ("lower", "upper"):
            raise ModelError(f"HardStop {name or ''}: side must be 'lower' or 'upper', got {side!r}")
        self.side = side
        super().__init__(name, **kw)

    def options(self):
        return (getattr(self, "side", "lower"),)

    @property
    def _sign(self) -> int:
        return 1 if self.side == "lower" else -1

    def _bounce(self, s):
        return sympy.Heaviside(s.e * sympy.Abs(s.v_in) - s.v_rest, 1)

    def law(self, s, v, f):
        sg = self._sign
        pen = sg * (s.s_limit - s.s)
        if "impact" not in s.effects:
            if "stiff" not in s.effects:
                return [s.der(s.s) - v, f]  # no contact effect chosen: the stop is inactive
            return [s.der(s.s) - v, f + sg * s.contact * (s.k * pen - s.d * sg * v)]
        b = self._bounce(s)
        return [s.der(s.s) - v, f - s.hold * s.lam, s.der(s.w) - s.lam,
                s.hold * (v + b * s.e * s.v_in) + (1 - s.hold) * s.w]

    def events(self, s):
        sg = self._sign
        pen = sg * (s.s_limit - s.s)
        if "impact" not in s.effects:
            return [(pen, 1, "contact begins"), (pen, -1, "contact ends")] if "stiff" in s.effects else []
        b = self._bounce(s)
        bounce, rest = s.hold * b, s.hold * (1 - b)
        return [((1 - s.hold) * (-pen) + s.hold, -1, "impact"),  # the gap closes
                (bounce * (s.t - s.t_hold - s.t_arm) - (1 - bounce), 1, "rebound"),  # rebound released
                (rest * sg * s.lam - (1 - rest), 1, "lifts off")]  # resting: the contact force would pull

    def on_event(self, which: int, ctx: EventContext) -> None:
        if "impact" not in self.active_effects:
            ctx.modes["contact"] = 1.0 if which == 0 else 0.0
            return
        if which == 0:
            ctx.modes["hold"] = 1.0
            ctx.modes["v_in"] = ctx.values["b.f"] - ctx.values["a.f"]
            ctx.modes["t_hold"] = ctx.t
        else:
            ctx.modes["hold"] = 0.0
        ctx.reset["w"] = 0.0

    def energy(self, s):
        if "impact" in s.effects or "stiff" not in s.effects:
            return 0
        pen = self._sign * (s.s_limit - s.s)
        return s.contact * s.k * pen ** 2 / 2

    def dissipation(self, s):
        v = s.b.f - s.a.f
        if "impact" in s.effects:
            return s.b.e * v  # what the velocity constraint takes out while held
        return s.contact * s.d * v ** 2 if "stiff" in s.effects else 0


# ----- rotational ---------------------------------------------------------------------------------
class Inertia(RotationalOneFlange):
    """A rotating rigid body.

    Ports: flange (rotational): the torque on the body [N*m], its angular velocity [rad/s].
    Parameters: J [kg*m**2] = 1.0 (moment of inertia).
    States: phi [rad] = 0.0 (angle); w [rad/s] = 0.0 (angular velocity).
    Effects: none.
    Equations: J w' = flange.e; flange.f = w; phi' = w.
    """

    parameters = (Param("J", "kg*m**2", 1.0, "moment of inertia", bounds=">0"),)
    states = (State("phi", "rad", 0.0, "angle"), State("w", "rad/s", 0.0, "angular velocity"))

    def equations(self, s):
        return [s.J * s.der(s.w) - s.flange.e, s.flange.f - s.w, s.der(s.phi) - s.w]

    def energy(self, s):
        return s.J * s.w ** 2 / 2


class RotationalFixed(RotationalOneFlange):
    """A fixed rotational reference (the housing), angular velocity zero.

    Ports: flange (rotational).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: flange.f = 0.
    """

    def equations(self, s):
        return [s.flange.f]

    def energy(self, s):  # stores nothing and loses nothing
        return 0


class TorsionSpring(RotationalTwoFlange):
    """A linear torsion spring.

    Ports: a, b (rotational flanges).
    Parameters: k [N*m/rad] = 1000.0 (torsional stiffness).
    States: phi [rad] = 0.0 (twist: phi_b - phi_a minus the unloaded twist).
    Effects: none.
    Equations: a.e + b.e = 0; phi' = b.f - a.f; b.e = k phi.
    """

    parameters = (Param("k", "N*m/rad", 1000.0, "torsional stiffness", bounds=">0"),)
    states = (State("phi", "rad", 0.0, "twist"),)

    def law(self, s, v, f):
        return [s.der(s.phi) - v, f - s.k * s.phi]

    def energy(self, s):
        return s.k * s.phi ** 2 / 2


class TorsionDamper(RotationalTwoFlange):
    """A linear rotational (viscous) damper.

    Ports: a, b (rotational flanges).
    Parameters: d [N*m*s/rad] = 1.0 (damping coefficient).
    States: none.
    Effects: thermal (a heat port ``heat``: the power d v**2 leaves there as heat).
    Equations: a.e + b.e = 0; b.e = d (b.f - a.f).
    """

    parameters = (Param("d", "N*m*s/rad", 1.0, "damping coefficient", bounds=">=0"),)
    effects = {"thermal": HEAT_PORT}

    def law(self, s, v, f):
        return [f - s.d * v]

    def dissipation(self, s):
        return s.d * (s.b.f - s.a.f) ** 2


class RotationalFriction(_StickSlip, RotationalTwoFlange):
    """Coulomb plus viscous friction between two rotational flanges (a brake, a bearing), with stick-slip.

    Ports: a, b (rotational flanges); v = b.f - a.f [rad/s].
    Parameters: Fc [N*m] = 1.0 (Coulomb torque while slipping); Fs [N*m] = 1.2 (static limit);
      d [N*m*s/rad] = 0.0 (viscous coefficient); t_arm [s] = 1e-9 (see :class:`Friction`).
    States: w [N*m*s] = 0.0 (impulse of the stick torque since the stick began).
    Variables: lam [N*m] (the stick torque).
    Modes: stuck = 1.0, dir = 1.0, t_stick = 0.0.
    Effects: thermal (a heat port ``heat``: the friction power leaves there as heat).
    Equations: as :class:`Friction`, with torques and angular velocities.
    """

    parameters = _friction_parameters("N*m", "N*m*s/rad")
    states = (State("w", "N*m*s", 0.0, "impulse of the stick torque since the stick began"),)
    variables = (Var("lam", "N*m", 0.0, "stick torque"),)


# ----- between shafts and between rotation and translation ----------------------------------------
class Gear(Component):
    """An ideal gear (a transformer): no losses, no inertia, no backlash.

    Ports: a, b (rotational flanges).
    Parameters: ratio [1] = 1.0 (w_a / w_b).
    States: none.
    Effects: none.
    Equations: a.f = ratio b.f; b.e = -ratio a.e (so a.e a.f + b.e b.f = 0).
    """

    ports = (rotational_flange("a"), rotational_flange("b"))
    parameters = (Param("ratio", "", 1.0, "speed ratio w_a / w_b"),)

    def equations(self, s):
        return [s.a.f - s.ratio * s.b.f, s.b.e + s.ratio * s.a.e]

    def energy(self, s):  # stores nothing and loses nothing
        return 0


class RackPinion(Component):
    """An ideal rack and pinion (a transformer between rotation and translation).

    Ports: a (rotational flange, the pinion), b (translational flange, the rack).
    Parameters: r [m] = 0.05 (pinion pitch radius).
    States: none.
    Effects: none.
    Equations: b.f = r a.f; a.e = -r b.e.
    """

    ports = (rotational_flange("a", "pinion"), flange("b", "rack"))
    parameters = (Param("r", "m", 0.05, "pitch radius", bounds=">0"),)

    def equations(self, s):
        return [s.b.f - s.r * s.a.f, s.a.e + s.r * s.b.e]

    def energy(self, s):  # stores nothing and loses nothing
        return 0


class Lever(Component):
    """A rigid lever arm turning about a fixed pivot whose tip drives a slider (a modulated transformer).

    The tip position along the slider axis is L sin(phi), so its velocity is L cos(phi) w.

    Ports: a (rotational flange, the lever shaft), b (translational flange, the slider).
    Parameters: L [m] = 0.1 (arm length).
    States: phi [rad] = 0.0 (lever angle from the perpendicular to the slider axis).
    Effects: none.
    Equations: phi' = a.f; b.f = L cos(phi) a.f; a.e = -L cos(phi) b.e.
    """

    ports = (rotational_flange("a", "lever shaft"), flange("b", "slider"))
    parameters = (Param("L", "m", 0.1, "arm length"),)
    states = (State("phi", "rad", 0.0, "lever angle"),)

    def equations(self, s):
        m = s.L * sympy.cos(s.phi)
        return [s.der(s.phi) - s.a.f, s.b.f - m * s.a.f, s.a.e + m * s.b.e]


    def energy(self, s):  # stores nothing and loses nothing
        return 0
