"""Published DAE test problems with reference solutions, on the DAE protocol
of :mod:`bondflow.dae` (numpy and scipy only).

Problems: :class:`Robertson`, :class:`Pendulum` (index 2), :class:`Transistor`,
:class:`SliderCrank` (index 2), :class:`CarAxis` (index-2 GGL form),
:class:`RCLadder`. Scores: :func:`scd`, :func:`mescd`.
"""

from ._base import ODEForm, Reference, ReferenceProblem
from .car_axis import CarAxis
from .pendulum import Pendulum
from .rc_ladder import RCLadder
from .robertson import Robertson
from .slider_crank import SliderCrank
from .transistor import Transistor
from .scores import mescd, scd

__all__ = ["CarAxis", "ODEForm", "Reference", "Pendulum", "RCLadder", "ReferenceProblem", "Robertson", "SliderCrank", "Transistor", "mescd", "scd"]
