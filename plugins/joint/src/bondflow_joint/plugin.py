"""The bondflow plugin module of bondflow-joint (entry point ``joint``)."""

from bondflow.hookspecs import component_hooks

from .components import Body, Ground, PointMass
from .forces import Force, SpringDamper, Torque
from .joints import Prismatic, Revolute, Weld
from .sources import FreeEnd, PrescribedAngle, PrescribedMotion

COMPONENTS = (Body, PointMass, Ground, Revolute, Prismatic, Weld, SpringDamper, Torque, Force, PrescribedMotion,
              PrescribedAngle, FreeEnd)

bondflow_register, bondflow_component_names = component_hooks((c.__name__, c) for c in COMPONENTS)
