"""Heat storage and heat exchange: heat capacity, conduction, convection and radiation.

Every law is in absolute temperatures [K] (the entropy flows divide by them); every parameter carries
its SI unit and its admissible range. sympy is imported where the equations are written, not at the top,
so that a run whose kernels are cached imports none (docs/plugin-authors.md, "Lazy import").
"""

from __future__ import annotations

from typing import Any

from bondflow import Component, Param, State

from .interfaces import HeatExchange, tport

#: the Stefan-Boltzmann constant [W/(m**2*K**4)] (CODATA 2018; exact in the 2019 SI)
STEFAN_BOLTZMANN = 5.670374419e-8


class HeatCapacity(Component):
    """A body of constant heat capacity: its internal energy is c T, so it stores entropy S = c ln(T/T0).

    Ports: port (thermal: temperature [K], entropy flow into the body [W/K]).
    Parameters: c [J/K] = 1000 (heat capacity, > 0); T0 [K] = 293.15 (the temperature at S = 0, > 0:
      give the initial temperature here and leave S at 0).
    States: S [J/K] = 0 (entropy above the body's at T0).
    Effects: none.
    Equations: S' = port.f; port.e = T0 exp(S/c) (so c T' = port.e port.f, the heat flow in).
    """

    ports = (tport("port"),)
    parameters = (Param("c", "J/K", 1000.0, "heat capacity", bounds=">0"),
                  Param("T0", "K", 293.15, "temperature at S = 0 (the initial temperature)", bounds=">0"))
    states = (State("S", "J/K", 0.0, "entropy above the body's at T0"),)

    def equations(self, s: Any) -> list[Any]:
        import sympy

        return [s.der(s.S) - s.port.f, s.port.e - s.T0 * sympy.exp(s.S / s.c)]

    def energy(self, s: Any) -> Any:
        import sympy

        return s.c * s.T0 * sympy.exp(s.S / s.c)  # c T


class ThermalConductance(HeatExchange):
    """Heat conduction by a conductance: Q = G (Ta - Tb) from a to b.

    Ports: a, b (thermal).
    Parameters: G [W/K] = 1 (thermal conductance, >= 0; 0 insulates).
    States: none.
    Effects: none.
    Equations: a.e a.f = Q; b.e b.f = -Q; Q = G (a.e - b.e).
    """

    parameters = (Param("G", "W/K", 1.0, "thermal conductance", bounds=">=0"),)

    def heat_flow(self, s, Ta, Tb):
        return s.G * (Ta - Tb)


class ThermalResistance(HeatExchange):
    """Heat conduction through a resistance: Q = (Ta - Tb) / R from a to b.

    Ports: a, b (thermal).
    Parameters: R [K/W] = 1 (thermal resistance, > 0).
    States: none.
    Effects: none.
    Equations: a.e a.f = Q; b.e b.f = -Q; Q = (a.e - b.e) / R.
    """

    parameters = (Param("R", "K/W", 1.0, "thermal resistance", bounds=">0"),)

    def heat_flow(self, s, Ta, Tb):
        return (Ta - Tb) / s.R


class Convection(HeatExchange):
    """Convective heat transfer from a surface (a) to a fluid (b): Q = h A (Ta - Tb) (Newton's law of cooling).

    Ports: a (the solid's surface), b (the fluid) (thermal).
    Parameters: h [W/(m**2*K)] = 10 (heat transfer coefficient, >= 0); A [m**2] = 1 (area, > 0).
    States: none.
    Effects: none.
    Equations: a.e a.f = Q; b.e b.f = -Q; Q = h A (a.e - b.e).
    """

    parameters = (Param("h", "W/(m**2*K)", 10.0, "heat transfer coefficient", bounds=">=0"),
                  Param("A", "m**2", 1.0, "area", bounds=">0"))

    def heat_flow(self, s, Ta, Tb):
        return s.h * s.A * (Ta - Tb)


class Radiation(HeatExchange):
    """Radiative exchange between two grey surfaces, the first seeing only the second: Q = eps sigma A (Ta**4 - Tb**4).

    Ports: a, b (thermal).
    Parameters: eps [1] = 0.9 (effective emissivity, in (0, 1]); A [m**2] = 1 (area of a, > 0);
      sigma [W/(m**2*K**4)] = 5.670374419e-8 (the Stefan-Boltzmann constant).
    States: none.
    Effects: none.
    Equations: a.e a.f = Q; b.e b.f = -Q; Q = eps sigma A (a.e**4 - b.e**4).
    """

    parameters = (Param("eps", "", 0.9, "effective emissivity", bounds="(0, 1]"),
                  Param("A", "m**2", 1.0, "area", bounds=">0"),
                  Param("sigma", "W/(m**2*K**4)", STEFAN_BOLTZMANN, "Stefan-Boltzmann constant", bounds=">0"))

    def heat_flow(self, s, Ta, Tb):
        return s.eps * s.sigma * s.A * (Ta ** 4 - Tb ** 4)


__all__ = ["HeatCapacity", "ThermalConductance", "ThermalResistance", "Convection", "Radiation",
           "STEFAN_BOLTZMANN"]
