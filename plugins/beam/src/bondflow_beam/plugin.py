"""The bondflow plugin module of bondflow-beam (entry point ``beam``)."""

from bondflow.hookspecs import hookimpl

from .components import Beam, BeamElement, Link


@hookimpl
def bondflow_register(register):
    register.component(BeamElement)
    for model in (Beam, Link):  # word models, made by their constructor like components
        register.component(model)


@hookimpl
def bondflow_component_names():
    return ["BeamElement", "Beam", "Link"]
