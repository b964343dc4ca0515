"""bondflow: acausal bond-graph modelling and simulation of mechatronic systems.

The core: ports and bonds (:mod:`.ports`), the component protocol
(:mod:`.components`), the elementary components (:mod:`.elements`,
:mod:`.junctions`, :mod:`.signals`), word models (:mod:`.models`), the
compiler (:mod:`.compile`), the DAE protocol (:mod:`.dae`), units
(:mod:`.units`) and the BDF solver (:mod:`.solver`).

``import bondflow`` imports none of them: each name below is imported from its module when it is first
read (a module ``__getattr__``, PEP 562), so ``bondflow --version`` and ``bondflow plugins --names`` pay
for nothing they do not use, and a run pays for what it uses.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: The version of the plugin API: what a plugin may use (the component protocol of :mod:`.components`, the
#: hooks of :mod:`.hookspecs` and their registrar, :mod:`.effects`, :mod:`.interfaces`, :mod:`.testing`, and
#: the names exported here). MAJOR.MINOR: the minor grows when the API gains something, the major when
#: something a plugin may use changes or goes. A plugin declares the range it is written for in its hook
#: (``register.api(">=1.0,<2")``); a core outside that range refuses it at load, naming both.
API_VERSION = "1.0"

#: exported name -> the module it is read from
_EXPORTS = {
    **dict.fromkeys(("Component", "EventContext", "Mode", "ModelError", "Param", "State", "Var"), "components"),
    **dict.fromkeys(("CompiledDAE", "StructuralError", "compile_model"), "compile"),
    **dict.fromkeys(("One", "Zero"), "junctions"),
    "Model": "models",
    **dict.fromkeys(("Domain", "Power", "Signal", "register_domain"), "ports"),
    **dict.fromkeys(("UnitError", "ureg"), "units"),
}

#: the submodules, imported when first read as attributes (``bondflow.elements.C`` after ``import bondflow``)
_SUBMODULES = frozenset({"analysis", "builtins", "cache", "cli", "compile", "components", "dae", "dimensions",
                         "effects", "elements", "hookspecs", "interfaces", "junctions", "matching", "models",
                         "plugins", "ports", "scenes", "si", "signals", "solver", "testing", "units", "validation"})

__all__ = ["Component", "EventContext", "Mode", "ModelError", "Param", "State", "Var", "CompiledDAE",
           "StructuralError", "compile_model", "One", "Zero", "Model", "Domain", "Power", "Signal",
           "register_domain", "UnitError", "ureg", "API_VERSION"]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        if name in _SUBMODULES:
            return importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module 'bondflow' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    if name != "ureg":  # (the unit registry stays a lookup: it is built when first used)
        globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS, *_SUBMODULES})


if TYPE_CHECKING:  # pragma: no cover
    from .compile import CompiledDAE, StructuralError, compile_model
    from .components import Component, EventContext, Mode, ModelError, Param, State, Var
    from .junctions import One, Zero
    from .models import Model
    from .ports import Domain, Power, Signal, register_domain
    from .units import UnitError, ureg
