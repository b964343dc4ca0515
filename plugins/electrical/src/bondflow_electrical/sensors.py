"""Sensors: ideal voltmeter, ammeter and potential probe with signal outputs."""

from __future__ import annotations

from bondflow import Signal
from bondflow.interfaces import AcrossSensor, RelativeSensor, ThroughSensor

from .interfaces import TwoPin, pin


class VoltageSensor(RelativeSensor, TwoPin):
    """Ideal voltmeter (draws no current).

    Ports: p, n (pins); v (signal out, V).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.f = 0``; ``v = p.e - n.e``.
    """

    ports = (pin("p"), pin("n"), Signal("v", "out", "V", "voltage p - n"))


class CurrentSensor(ThroughSensor, TwoPin):
    """Ideal ammeter (no voltage drop), put in series.

    Ports: p, n (pins); i (signal out, A).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.e = n.e``; ``p.f + n.f = 0``; ``i = p.f`` (current from p to n).
    """

    ports = (pin("p"), pin("n"), Signal("i", "out", "A", "current from p to n"))


class PotentialSensor(AcrossSensor):
    """The potential of one pin against the ground (draws no current).

    Ports: p (pin); phi (signal out, V).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f = 0``; ``phi = p.e``.
    """

    ports = (pin("p"), Signal("phi", "out", "V", "potential of p"))


__all__ = ["VoltageSensor", "CurrentSensor", "PotentialSensor"]
