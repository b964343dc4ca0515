"""Parameter-only parts of a kernel's equations (kernels._hoist_parameters) are evaluated once per
parameter value, as rows appended to P, and follow set_param."""

import numpy as np
import pytest
import sympy

from bondflow import Component, Model, One, Param, Power, State
from bondflow.compile.kernels import Kernel, _hoist_parameters, kernel_for
from bondflow.elements import SE


class Damper(Component):
    """A spring-damper with derived coefficients and a law switched by a parameter.

    Ports: port (electrical). Parameters: a, b, c. States: q.
    Equations: q' = f; e = (a b / c) q + sqrt(a) f (Piecewise on b > 1: else e = q / c + f).
    """

    ports = (Power("port"),)
    parameters = (Param("a", "", 2.0), Param("b", "", 3.0), Param("c", "", 0.5))
    states = (State("q", "", 0.0),)

    def equations(self, s):
        law = sympy.Piecewise((s.a * s.b / s.c * s.q + sympy.sqrt(s.a) * s.port.f, s.b > 1),
                              (s.q / s.c + s.port.f, True))
        return [s.der(s.q) - s.port.f, s.port.e - law]


def _law(a, b, c, q, f):
    return (a * b / c * q + np.sqrt(a) * f) if b > 1 else (q / c + f)


def test_parameter_only_parts_are_taken_out():
    a, b, x, y = sympy.symbols("a b x y")
    out, syms, exprs = _hoist_parameters([3 * a * b * x + a + y, sympy.sin(a / b) * x, x * a], {a, b})
    assert len(syms) == 2  # 3 a b and sin(a / b); a alone and a times x stay
    assert {str(e) for e in exprs} == {"3*a*b", "sin(a/b)"}
    assert out[2] == x * a and out[0].has(syms[exprs.index(3 * a * b)])
    subs = dict(zip(syms, exprs))
    for before, after in zip([3 * a * b * x + a + y, sympy.sin(a / b) * x, x * a], out):
        assert sympy.simplify(after.xreplace(subs) - before) == 0


def test_kernel_with_derived_rows_equals_its_equations():
    k = kernel_for(Damper(), (1,))
    assert k.n_derived >= 2
    P = np.array([[2.0, 0.7], [3.0, 0.5], [0.5, 4.0]])  # two instances, the second with b <= 1
    PX = k.prepare(P)
    assert PX.shape == (3 + k.n_derived, 2) and np.array_equal(PX[:3], P)  # (a copy)
    # V: port.e, port.f, q; D: q'
    V = np.array([[0.3, -0.2], [1.5, 0.25], [0.8, -1.1]])
    D = np.array([[1.5, 0.25]])
    r = k.residual(0.0, V, D, PX, np.zeros((0, 2)), 2)
    for j in range(2):
        a, b, c = P[:, j]
        e, f, q = V[:, j]
        assert r[0, j] == pytest.approx(D[0, j] - f, abs=1e-15)
        assert r[1, j] == pytest.approx(e - _law(a, b, c, q, f), rel=1e-14)
    rebuilt = Kernel.from_json(k.to_json())
    # (the same source run again: identical)
    assert rebuilt.n_derived == k.n_derived and np.array_equal(rebuilt.prepare(P), PX)


def _circuit(**values):
    m = Model("d")
    j = m.add("j", One(domain="electrical"))
    m.add("src", SE(E=1.0))
    m.add("d", Damper(**values))
    m.connect(m.src.port, j)
    m.connect(j, m.d.port)
    return m.compile()


def test_set_param_remakes_the_derived_rows():
    dae = _circuit()
    y, yp = np.linspace(0.2, 0.9, dae.n), np.linspace(-0.3, 0.4, dae.n)
    dae.set_param("d.c", 0.25)
    dae.set_param("d.b", 0.5)  # the other branch of the law
    fresh = _circuit(c=0.25, b=0.5)
    # (the same kernels and code on the same parameter values, set or compiled in: identical)
    assert np.array_equal(dae.residual(0.0, y, yp), fresh.residual(0.0, y, yp))
    assert (dae.jacobian(0.0, y, yp, 2.0) != fresh.jacobian(0.0, y, yp, 2.0)).nnz == 0
    dae.set_param("d.b", 3.0)
    assert not np.array_equal(dae.residual(0.0, y, yp), fresh.residual(0.0, y, yp))


class Clash(Component):
    """Own names that look like generated ones, and a Max of parameters.

    Ports: port (electrical). Parameters: a, b, _q0. States: _q1.
    Equations: _q1' = f; e = 2 a b _q1 + Max(a, _q0) f.
    """

    ports = (Power("port"),)
    parameters = (Param("a", "", 2.0), Param("b", "", 3.0), Param("_q0", "", 5.0))
    states = (State("_q1", "", 0.0),)

    def equations(self, s):
        q = s._q1
        return [s.der(q) - s.port.f, s.port.e - 2 * s.a * s.b * q - sympy.Max(s.a, s._q0) * s.port.f]


def test_derived_symbols_do_not_take_a_components_own_names():
    k = kernel_for(Clash(), (1,))
    P = np.array([[2.0], [3.0], [5.0]])
    V = np.array([[0.3], [1.5], [0.8]])  # port.e, port.f, _q1
    r = k.residual(0.0, V, np.array([[1.5]]), k.prepare(P), np.zeros((0, 1)), 1)
    assert r[1, 0] == pytest.approx(0.3 - 12.0 * 0.8 - 5.0 * 1.5, rel=1e-14)
