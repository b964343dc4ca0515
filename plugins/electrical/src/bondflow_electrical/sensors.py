"""Sensors: ideal voltmeter, ammeter and potential probe with signal outputs."""

from __future__ import annotations

from bondflow import Component, Signal

from .interfaces import TwoPin, pin


class VoltageSensor(TwoPin):
    """Ideal voltmeter (draws no current).

    Ports: p, n (pins); v (signal out, V).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.f = 0``; ``v = p.e - n.e``.
    """

    ports = (pin("p"), pin("n"), Signal("v", "out", "V", "voltage p - n"))

    def law(self, s, v, i):
        return [i, s.v - v]

    def energy(self, s):
        return 0  # an ideal sensor takes no power


class CurrentSensor(TwoPin):
    """Ideal ammeter (no voltage drop), put in series.

    Ports: p, n (pins); i (signal out, A).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.e = n.e``; ``i = p.f`` (current from p to n).
    """

    ports = (pin("p"), pin("n"), Signal("i", "out", "A", "current from p to n"))

    def law(self, s, v, i):
        return [v, s.i - i]

    def energy(self, s):
        return 0  # an ideal sensor takes no power


class PotentialSensor(Component):
    """The potential of one pin against the ground (draws no current).

    Ports: p (pin); phi (signal out, V).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f = 0``; ``phi = p.e``.
    """

    ports = (pin("p"), Signal("phi", "out", "V", "potential of p"))

    def equations(self, s):
        return [s.p.f, s.phi - s.p.e]

    def energy(self, s):
        return 0  # an ideal sensor takes no power


__all__ = ["VoltageSensor", "CurrentSensor", "PotentialSensor"]
