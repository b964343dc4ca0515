"""Ideal sensors: the temperature at a point, the heat flow through a line."""

from __future__ import annotations

from typing import Any

from bondflow import Component, Signal
from bondflow.interfaces import AcrossSensor

from .interfaces import tport


class TemperatureSensor(AcrossSensor):
    """The temperature at a point (draws no heat).

    Ports: port (thermal); T (signal out, K).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = 0; T = port.e.
    """

    ports = (tport("port"), Signal("T", "out", "K", "temperature"))


class HeatFlowSensor(Component):
    """The heat flow through a line from a to b (no temperature drop).

    Ports: a, b (thermal); Q (signal out, W).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: a.e = b.e; a.f + b.f = 0; Q = a.e a.f.
    """

    ports = (tport("a"), tport("b"), Signal("Q", "out", "W", "heat flow from a to b"))

    def equations(self, s: Any) -> list[Any]:
        return [s.a.e - s.b.e, s.a.f + s.b.f, s.Q - s.a.e * s.a.f]

    def energy(self, s: Any) -> int:
        return 0  # in line, no drop: the heat in at a leaves at b


__all__ = ["TemperatureSensor", "HeatFlowSensor"]
