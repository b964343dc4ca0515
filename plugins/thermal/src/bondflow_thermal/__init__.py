"""bondflow-thermal: heat capacity, conduction, convection, radiation, sources and sensors on the core's
``thermal`` domain (temperature [K] x entropy flow [W/K] = heat flow [W]).

Dissipative components of other libraries (an electrical resistor, a mechanical damper, a hydraulic
orifice) take the core's ``thermal`` effect, a heat port through which the power they dissipate leaves
as heat (:data:`bondflow.effects.HEAT_PORT`); this library is the network that heat flows into.
"""

from .components import STEFAN_BOLTZMANN, Convection, HeatCapacity, Radiation, ThermalConductance, ThermalResistance
from .interfaces import THERMAL, HeatExchange, tport
from .sensors import HeatFlowSensor, TemperatureSensor
from .sources import HeatFlowSource, TemperatureSource

__all__ = ["HeatCapacity", "ThermalConductance", "ThermalResistance", "Convection", "Radiation", "HeatFlowSource",
           "TemperatureSource", "TemperatureSensor", "HeatFlowSensor", "HeatExchange", "tport", "THERMAL",
           "STEFAN_BOLTZMANN"]
