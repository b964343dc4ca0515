"""Boundary conditions: a prescribed heat flow and a prescribed temperature."""

from __future__ import annotations

from typing import Any

from bondflow import Component, Param

from .interfaces import tport


class HeatFlowSource(Component):
    """A prescribed heat flow Q into the network at its port (a heater; Q < 0 cools).

    Ports: port (thermal).
    Parameters: Q [W] = 0 (heat flow delivered into the network).
    States: none.
    Effects: none.
    Equations: port.e port.f + Q = 0 (the power into the source is -Q).
    """

    ports = (tport("port"),)
    parameters = (Param("Q", "W", 0.0, "heat flow delivered into the network"),)

    def equations(self, s: Any) -> list[Any]:
        return [s.port.e * s.port.f + s.Q]


class TemperatureSource(Component):
    """A prescribed temperature at its port (an ambient, a bath): any heat flow passes.

    Ports: port (thermal).
    Parameters: T [K] = 293.15 (temperature, > 0).
    States: none.
    Effects: none.
    Equations: port.e = T.
    """

    ports = (tport("port"),)
    parameters = (Param("T", "K", 293.15, "temperature", bounds=">0"),)

    def equations(self, s: Any) -> list[Any]:
        return [s.port.e - s.T]


__all__ = ["HeatFlowSource", "TemperatureSource"]
