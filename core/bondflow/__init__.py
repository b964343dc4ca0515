"""bondflow: acausal bond-graph modelling and simulation of mechatronic systems.

The core: ports and bonds (:mod:`.ports`), the component protocol
(:mod:`.components`), the elementary components (:mod:`.elements`,
:mod:`.junctions`, :mod:`.signals`), word models (:mod:`.models`), the
compiler (:mod:`.compile`), the DAE protocol (:mod:`.dae`), units
(:mod:`.units`) and the BDF solver (:mod:`.solver`).
"""

from .components import Component, EventContext, Mode, ModelError, Param, State, Var
from .compile import CompiledDAE, StructuralError, compile_model
from .junctions import One, Zero
from .models import Model
from .ports import Domain, Power, Signal, register_domain
from .units import UnitError, ureg

__version__ = "0.1.0"

__all__ = ["Component", "EventContext", "Mode", "ModelError", "Param", "State", "Var", "CompiledDAE",
           "StructuralError", "compile_model", "One", "Zero", "Model", "Domain", "Power", "Signal",
           "register_domain", "UnitError", "ureg"]
