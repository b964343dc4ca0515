"""The bondflow plugin module of bondflow-thermal (entry point ``bondflow: thermal``).

Its components are its ``bondflow.components`` entry points (pyproject.toml), each naming the class it
loads, so the plugin manager lists them from metadata and needs no list here. The hook declares the range
of the plugin API (``bondflow.API_VERSION``) this library is written for. The ``thermal`` effect that
gives the electrical, mechanical and hydraulic plugins' dissipative components a heat port is the core's
(:data:`bondflow.effects.HEAT_PORT`); this library supplies the thermal network it connects to.
"""

from __future__ import annotations

from typing import Any

from bondflow.hookspecs import hookimpl

#: the range of bondflow.API_VERSION this plugin is written for
API = ">=1.0,<2"


@hookimpl
def bondflow_register(register) -> None:
    register.api(API)


def __getattr__(name: str) -> Any:
    # PEP 562: ``COMPONENTS`` (registered name -> class), read from the installed entry points
    if name == "COMPONENTS":
        from bondflow.plugins import components_of

        return components_of("bondflow-thermal")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
