"""Functions sympy's NumPy printer writes through modules other than numpy evaluate in a kernel."""

import numpy as np
import pytest
import sympy

from bondflow import Component, Param, Power
from bondflow.compile.kernels import kernel_for


class Clipped(Component):
    """A resistor whose resistance is held between two bounds.

    Ports: port (electrical). Parameters: R, lo, hi.
    Equations: e = Min(Max(R f, lo), hi).
    """

    ports = (Power("port"),)
    parameters = (Param("R", "", 2.0), Param("lo", "", -1.0), Param("hi", "", 3.0))

    def equations(self, s):
        return [s.port.e - sympy.Min(sympy.Max(s.R * s.port.f, s.lo), s.hi)]


def test_min_and_max_print_through_functools_and_evaluate():
    k = kernel_for(Clipped(), (1,))
    f = np.array([-2.0, 0.5, 4.0])
    V = np.vstack([np.zeros(3), f])  # port.e, port.f
    P = np.tile([[2.0], [-1.0], [3.0]], (1, 3))
    r = k.residual(0.0, V, np.zeros((0, 3)), P, np.zeros((0, 3)), 3)
    assert r[0] == pytest.approx(-np.clip(2.0 * f, -1.0, 3.0), abs=0)
