"""The bondflow plugin module of bondflow-hydraulic (entry point ``bondflow: hydraulic``).

Its components are its ``bondflow.components`` entry points (pyproject.toml), each naming the class it
loads, so the plugin manager lists them from metadata and needs no list here; the hook declares the range
of the plugin API (``bondflow.API_VERSION``) this library is written for.
"""

from bondflow.hookspecs import api_hook

#: the range of bondflow.API_VERSION this plugin is written for
API = ">=1.0,<2"

bondflow_register = api_hook(API)
