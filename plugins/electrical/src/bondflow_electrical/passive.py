"""Passive elements: resistor, capacitor, inductor, ground, ideal transformer.

Sign conventions (all components): ``v = p.e - n.e`` is the voltage from p to
n [V], ``i = p.f`` the current entering at p and leaving at n [A], so
``v * i`` is the power the element takes in.
"""

from __future__ import annotations

from bondflow import Component, Param, State

from .interfaces import OnePin, TwoPin, pin


class Ground(OnePin):
    """The reference potential: any current may flow into it.

    Ports: p (pin).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.e = 0``.
    """

    def equations(self, s):
        return [s.p.e]

    def energy(self, s):
        return 0  # takes no power: p.e = 0


class Resistor(TwoPin):
    """Linear resistor.

    Ports: p, n (pins).
    Parameters: R [ohm] = 1 (resistance; 0 is a short circuit).
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``v = R i``.
    """

    parameters = (Param("R", "ohm", 1.0, "resistance", bounds=">=0"),)

    def law(self, s, v, i):
        return [v - s.R * i]

    def dissipation(self, s):
        return s.R * s.p.f**2


class Conductor(TwoPin):
    """Linear conductance (a resistor given by its conductance; G = 0 is an open circuit).

    Ports: p, n (pins).
    Parameters: G [S] = 1 (conductance).
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``i = G v``.
    """

    parameters = (Param("G", "S", 1.0, "conductance", bounds=">=0"),)

    def law(self, s, v, i):
        return [i - s.G * v]

    def dissipation(self, s):
        return s.G * (s.p.e - s.n.e)**2


class Capacitor(TwoPin):
    """Linear capacitor; its state is its voltage.

    Ports: p, n (pins).
    Parameters: C [F] = 1e-6 (capacitance).
    States: v [V] = 0 (voltage p - n; give ``v=...`` for the initial value).
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.e - n.e = v``; ``C v' = i``.
    """

    parameters = (Param("C", "F", 1e-6, "capacitance", bounds=">0"),)
    states = (State("v", "V", 0.0, "capacitor voltage p - n"),)

    def law(self, s, v, i):
        return [v - s.v, s.C * s.der(s.v) - i]

    def energy(self, s):
        return s.C * s.v**2 / 2


class Inductor(TwoPin):
    """Linear inductor; its state is its current.

    Ports: p, n (pins).
    Parameters: L [H] = 1e-3 (inductance).
    States: i [A] = 0 (current from p to n; give ``i=...`` for the initial value).
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.f = i``; ``L i' = p.e - n.e``.
    """

    parameters = (Param("L", "H", 1e-3, "inductance", bounds=">0"),)
    states = (State("i", "A", 0.0, "inductor current p -> n"),)

    def law(self, s, v, i):
        return [i - s.i, s.L * s.der(s.i) - v]

    def energy(self, s):
        return s.L * s.i**2 / 2


class IdealTransformer(Component):
    """Ideal (lossless, no magnetising current) two-winding transformer.

    Ports: p1, n1 (primary pins), p2, n2 (secondary pins).
    Parameters: n [1] = 1 (turns ratio N1/N2; a step-down transformer has n > 1).
    States: none.
    Effects: none.
    Equations: ``p1.f + n1.f = 0``; ``p2.f + n2.f = 0``;
    ``v1 = n v2``; ``i2 = -n i1`` (so ``v1 i1 + v2 i2 = 0``), with
    ``v_k = pk.e - nk.e`` and ``i_k = pk.f``.
    """

    ports = (pin("p1", "primary, positive"), pin("n1", "primary, negative"),
             pin("p2", "secondary, positive"), pin("n2", "secondary, negative"))
    parameters = (Param("n", "", 1.0, "turns ratio N1/N2"),)

    def equations(self, s):
        v1, v2 = s.p1.e - s.n1.e, s.p2.e - s.n2.e
        return [s.p1.f + s.n1.f, s.p2.f + s.n2.f, v1 - s.n * v2, s.p2.f + s.n * s.p1.f]

    def energy(self, s):
        return 0  # lossless


__all__ = ["Ground", "Resistor", "Conductor", "Capacitor", "Inductor", "IdealTransformer"]
