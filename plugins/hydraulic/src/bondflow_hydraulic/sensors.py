"""Ideal hydraulic sensors: pressure (draws no flow) and volume flow (in line, no pressure drop)."""

from __future__ import annotations

from bondflow import Signal
from bondflow.interfaces import AcrossSensor, ThroughSensor

from .interfaces import OnePort, hport

__all__ = ["PressureSensor", "VolumeFlowSensor"]


class PressureSensor(AcrossSensor, OnePort):
    """The pressure at a point.

    Ports: port (hydraulic); y (signal out, Pa).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = 0; y = port.e.
    """

    ports = (hport("port"), Signal("y", "out", "Pa", "pressure"))


class VolumeFlowSensor(ThroughSensor):
    """The volume flow through a line, from a to b.

    Ports: a, b (hydraulic); y (signal out, m**3/s).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: a.e = b.e; a.f + b.f = 0; y = a.f.
    """

    ports = (hport("a"), hport("b"), Signal("y", "out", "m**3/s", "volume flow from a to b"))
