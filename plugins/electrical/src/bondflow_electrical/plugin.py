"""The bondflow plugin module of bondflow-electrical (entry point ``bondflow: electrical``).

Its components are its ``bondflow.components`` entry points (pyproject.toml), each naming the class it
loads, so the plugin manager lists them from metadata and needs no list here; the hook declares the range
of the plugin API (``bondflow.API_VERSION``) this library is written for.
"""

from __future__ import annotations

from typing import Any

from bondflow.hookspecs import api_hook

#: the range of bondflow.API_VERSION this plugin is written for
API = ">=1.0,<2"

bondflow_register = api_hook(API)


def __getattr__(name: str) -> Any:
    # PEP 562: ``COMPONENTS`` (registered name -> class), read through the plugin manager, for the tests
    if name == "COMPONENTS":
        from bondflow.plugins import components_of

        return components_of("bondflow-electrical")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
