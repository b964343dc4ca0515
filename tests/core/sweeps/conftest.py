"""A capacitor with a leakage effect (its resistance 1 kohm by default), registered for a test."""

from __future__ import annotations

import types

import pytest

import bondflow
from bondflow import plugins
from bondflow.hookspecs import hookimpl
from tests.core.scenes.conftest import LeakyC


class LeakyC1k(LeakyC):
    """LeakyC with R_leak = 1 kohm by default (so that a scene can switch the effect alone)."""

    parameters = (bondflow.Param("C", "{port.f}*s/{port.e}", 1.0),
                  bondflow.Param("R_leak", "{port.e}/{port.f}", 1e3, effect="leakage"))


@pytest.fixture
def leaky_1k():
    mod = types.ModuleType("sweeptest_plugin")

    @hookimpl
    def bondflow_register(register):
        register.component(LeakyC1k, "LeakyC1k")

    mod.bondflow_register = bondflow_register
    plugins.register_plugin(mod, "sweeptest", "1.0", "bondflow-sweeptest")
    try:
        yield LeakyC1k
    finally:
        plugins.unregister_plugin("sweeptest")
