"""The core's own components, registered through the same hook as every plugin.

The core distribution declares this module as its plugin in the ``bondflow`` entry-point group and
each name below in ``bondflow.components`` (root ``pyproject.toml``); :data:`NAMES` is the same list,
used when the core runs from a source tree without installed metadata. A test checks the two agree.
"""

from __future__ import annotations

from . import elements, junctions, signals
from .hookspecs import hookimpl

#: (registered name, class), in the order ``bondflow plugins`` lists them
COMPONENTS = (
    ("C", elements.C), ("I", elements.I), ("R", elements.R), ("SE", elements.SE), ("SF", elements.SF),
    ("TF", elements.TF), ("GY", elements.GY), ("MTF", elements.MTF), ("MGY", elements.MGY),
    ("MR", elements.MR), ("MSE", elements.MSE), ("MSF", elements.MSF),
    ("NonlinearC", elements.NonlinearC), ("NonlinearI", elements.NonlinearI), ("NonlinearR", elements.NonlinearR),
    ("Zero", junctions.Zero), ("One", junctions.One),
    ("Constant", signals.Constant), ("Step", signals.Step), ("Ramp", signals.Ramp), ("Sine", signals.Sine),
    ("Expression", signals.Expression), ("EffortSensor", signals.EffortSensor),
    ("FlowSensor", signals.FlowSensor),
)

NAMES = tuple(name for name, _ in COMPONENTS)


@hookimpl
def bondflow_register(register) -> None:
    for name, cls in COMPONENTS:
        register.component(cls, name)
