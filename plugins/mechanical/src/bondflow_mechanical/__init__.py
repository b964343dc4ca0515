"""bondflow-mechanical: translational and rotational mechanics for bondflow.

Translational: Mass, Fixed, Spring, CubicSpring, NonlinearSpring, Damper, TranslationalSpringDamper,
Friction (stick-slip), HardStop (stiff or impact), ConstantForce, ForceSource, ConstantVelocity,
VelocitySource, PositionSensor, VelocitySensor, ForceSensor. Rotational: Inertia, RotationalFixed,
TorsionSpring, TorsionDamper, RotationalFriction, Gear, ConstantTorque, TorqueSource, ConstantSpeed,
SpeedSource, AngleSensor, SpeedSensor, TorqueSensor. Between the two: RackPinion, Lever.
"""

from .components import *  # noqa: F401,F403
from .components import __all__ as _components
from .sensors import *  # noqa: F401,F403
from .sensors import __all__ as _sensors
from .sources import *  # noqa: F401,F403
from .sources import __all__ as _sources

__all__ = [*_components, *_sources, *_sensors]
__version__ = "0.1.0"
