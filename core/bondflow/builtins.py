"""The core's own components, registered through the same path as every plugin's.

:data:`ENTRY_POINTS` is the one list of the core's component names: each name with what it loads
(``module:Class``), as a plugin's ``bondflow.components`` entry points are. The plugin manager reads it
in place of installed metadata (the core is always there, installed or run from a source tree), so
listing the names imports nothing but this module; looking one up imports its module, as for any plugin.
:data:`COMPONENTS` and :data:`NAMES` are read from it.
"""

from __future__ import annotations

from typing import Any

from .hookspecs import hookimpl

#: registered name -> ``module:attribute`` of its class, in the order ``bondflow plugins`` lists them
ENTRY_POINTS: dict[str, str] = {
    **{n: f"bondflow.elements:{n}" for n in ("C", "I", "R", "SE", "SF", "TF", "GY", "MTF", "MGY", "MR", "MSE",
                                             "MSF", "NonlinearC", "NonlinearI", "NonlinearR")},
    **{n: f"bondflow.junctions:{n}" for n in ("Zero", "One")},
    **{n: f"bondflow.signals:{n}" for n in ("Constant", "Step", "Ramp", "Sine", "Expression", "EffortSensor",
                                            "FlowSensor")},
}

#: the names, in order
NAMES = tuple(ENTRY_POINTS)

#: the plugin API range the core's own components are written for (always the core's own API)
API = ">=1.0,<2"


@hookimpl
def bondflow_register(register) -> None:
    """The core's components come from :data:`ENTRY_POINTS`; the hook declares the API and the core's
    cross-domain effect (``thermal``: a heat port on dissipative components, :mod:`bondflow.effects`)."""
    from .effects import HEAT_PORT

    register.api(API)
    register.port_effect(HEAT_PORT)


def __getattr__(name: str) -> Any:
    # PEP 562: ``COMPONENTS`` (name, class) pairs, made on first use so that importing this module (to list
    # the names) imports no component module
    if name == "COMPONENTS":
        from .plugins import load_target

        return tuple((n, load_target(target)) for n, target in ENTRY_POINTS.items())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
