"""Pressure and flow sources (constant, or from a control signal)."""

from __future__ import annotations

from bondflow import Param, Signal

from .interfaces import OnePort, hport

__all__ = ["PressureSource", "FlowSource", "SignalPressureSource", "SignalFlowSource"]


class PressureSource(OnePort):
    """A constant pressure (an ideal supply).

    Ports: port (hydraulic).
    Parameters: p [Pa] = 1e5 (pressure).
    States: none.
    Effects: none.
    Equations: port.e = p.
    """

    parameters = (Param("p", "Pa", 1e5, "pressure"),)

    def equations(self, s):
        return [s.port.e - s.p]


class FlowSource(OnePort):
    """A constant volume flow delivered into the circuit (an ideal pump).

    Ports: port (hydraulic).
    Parameters: Q [m**3/s] = 1e-4 (flow delivered, 6 L/min).
    States: none.
    Effects: none.
    Equations: port.f = -Q (Q leaves the source).
    """

    parameters = (Param("Q", "m**3/s", 1e-4, "flow delivered"),)

    def equations(self, s):
        return [s.port.f + s.Q]


class SignalPressureSource(OnePort):
    """A pressure set by a control signal.

    Ports: port (hydraulic); u (signal in, Pa).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = u.
    """

    ports = (hport("port"), Signal("u", "in", "Pa", "pressure"))

    def equations(self, s):
        return [s.port.e - s.u]


class SignalFlowSource(OnePort):
    """A volume flow set by a control signal.

    Ports: port (hydraulic); u (signal in, m**3/s): flow delivered.
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = -u.
    """

    ports = (hport("port"), Signal("u", "in", "m**3/s", "flow delivered"))

    def equations(self, s):
        return [s.port.f + s.u]
