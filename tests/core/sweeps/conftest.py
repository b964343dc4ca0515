"""A capacitor with a leakage effect (its resistance 1 kohm by default), registered for a test."""

from __future__ import annotations


import pytest

import bondflow
from tests.core.scenes.conftest import LeakyC, in_process_plugin


class LeakyC1k(LeakyC):
    """LeakyC with R_leak = 1 kohm by default (so that a scene can switch the effect alone)."""

    parameters = (bondflow.Param("C", "{port.f}*s/{port.e}", 1.0),
                  bondflow.Param("R_leak", "{port.e}/{port.f}", 1e3, effect="leakage"))


@pytest.fixture
def leaky_1k():
    with in_process_plugin("sweeptest", LeakyC1k) as cls:
        yield cls
