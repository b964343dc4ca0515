"""bondflow-hydraulic: hydraulic components for bondflow.

Sources: PressureSource, FlowSource, SignalPressureSource, SignalFlowSource. Storage: Tank,
Chamber, Accumulator. Restrictions and lines: Orifice, Pipe. Valves: CheckValve, ReliefValve,
DirectionalValve43. Machines: Pump, SingleActingCylinder, DoubleActingCylinder. Sensors:
PressureSensor, VolumeFlowSensor.
"""

from .components import *  # noqa: F401,F403
from .components import __all__ as _components
from .sensors import *  # noqa: F401,F403
from .sensors import __all__ as _sensors
from .sources import *  # noqa: F401,F403
from .sources import __all__ as _sources

__all__ = [*_components, *_sources, *_sensors]
__version__ = "0.1.0"
