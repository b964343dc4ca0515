"""The bondflow plugin module of bondflow-joint (entry point ``joint``)."""

from bondflow.hookspecs import hookimpl

from .components import Body, Ground, PointMass
from .forces import Force, SpringDamper, Torque
from .joints import Prismatic, Revolute, Weld

COMPONENTS = (Body, PointMass, Ground, Revolute, Prismatic, Weld, SpringDamper, Torque, Force)


@hookimpl
def bondflow_register(register):
    for cls in COMPONENTS:
        register.component(cls)


@hookimpl
def bondflow_component_names():
    return [c.__name__ for c in COMPONENTS]
