"""The bondflow plugin module of bondflow-beam (entry point ``beam``)."""

from bondflow.hookspecs import component_hooks

from .components import Beam, BeamElement, Link

# Beam and Link are word models, made by their constructor like components
bondflow_register, bondflow_component_names = component_hooks((c.__name__, c) for c in (BeamElement, Beam, Link))
