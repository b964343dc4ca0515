"""Functions sympy's NumPy printer writes through modules other than numpy evaluate in a kernel."""

import numpy as np
import pytest
import sympy

from bondflow import Component, ModelError, Param, Power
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
    r = k.residual(0.0, V, np.zeros((0, 3)), k.prepare(P), np.zeros((0, 3)), 3)
    assert r[0] == pytest.approx(-np.clip(2.0 * f, -1.0, 3.0), abs=0)  # (exact: 2 f and clipping round nothing)


class Switch(Component):
    """Conducts for positive effort.

    Ports: port (electrical). Parameters: G.
    Equations: f = G e H(e).
    """

    ports = (Power("port"),)
    parameters = (Param("G", "", 2.0),)

    def equations(self, s):
        return [s.port.f - s.G * s.port.e * sympy.Heaviside(s.port.e)]


def test_the_derivative_of_a_step_is_zero_where_it_is_defined():
    """d/de (G e H(e)) = G H(e) + G e delta(e): the Jacobian takes delta as 0, and matches finite
    differences away from e = 0."""
    k = kernel_for(Switch(), (1,))
    e = np.array([-1.5, -1e-3, 2e-3, 0.7])
    V = np.vstack([e, np.zeros(4)])
    P = np.full((1, 4), 2.0)
    J = k.jacobian(0.0, V, np.zeros((0, 4)), k.prepare(P), np.zeros((0, 4)), 4)
    d_de = J[[i for i, (_, j) in enumerate(k.jac_y) if j == 0][0]]
    h = 1e-7
    up, dn = V.copy(), V.copy()
    up[0] += h
    dn[0] -= h
    fd = (k.residual(0.0, up, np.zeros((0, 4)), k.prepare(P), np.zeros((0, 4)), 4)
          - k.residual(0.0, dn, np.zeros((0, 4)), k.prepare(P), np.zeros((0, 4)), 4))[0] / (2 * h)
    # (G H(e) with G = 2 is exact)
    assert d_de == pytest.approx(fd, rel=1e-6) and d_de == pytest.approx(-2.0 * (e > 0), abs=0)


class Unprintable(Component):
    """Uses a function no numpy code exists for.

    Ports: port (electrical). Equations: e = zeta(f + 2).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - sympy.zeta(s.port.f + 2)]


def test_a_function_numpy_cannot_evaluate_is_named_with_its_component():
    with pytest.raises(ModelError, match=r"Unprintable: its equations .*use zeta, which bondflow cannot "
                                         r"evaluate with numpy"):
        kernel_for(Unprintable(), (1,))


class Floored(Component):
    """e = floor(f): a law sympy cannot differentiate in closed form.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - sympy.floor(s.port.f)]


def test_a_law_without_a_closed_form_derivative_names_the_function_and_the_variable():
    with pytest.raises(ModelError, match=r"Floored: the derivative of floor\(port\.f\) with respect to port\.f, "
                                         r"which the iteration matrix needs, has no closed form"):
        kernel_for(Floored(), (1,))
