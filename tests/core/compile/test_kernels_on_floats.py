"""A kernel's source evaluated one instance at a time on Python floats (Kernel.on_floats) gives
numpy's values to roundoff, and a group falls back to numpy where math raises.

Tolerances: math's functions and numpy's vectorised loops are each within a unit or two in the last
place of the exact value, and may round differently (numpy's SIMD loops); a result of a few
operations on terms of size up to ~30 then differs by a few units of 3.6e-15 (the spacing of floats
at 30): rtol = atol = 1e-13 allows that with room and catches any real difference."""

import ast
import math

import numpy as np
import pytest
import sympy

from bondflow import Component, Model, Param, Power, State, Zero
from bondflow.compile.kernels import _float_costs, _numpy_powers, kernel_for
from bondflow.compile.system import FLOAT_CALL_US
from bondflow.elements import R, SE, SF



class Everything(Component):
    """A one-port whose law calls every kind of function the kernels print.

    Ports: port (electrical). Parameters: a, b. States: x.
    Equations: x' = f; e = a sin(x) cos(f) + tan(f/9) + atan2(f, a) + exp(-f^2) + log(1 + f^2)
    + erf(f) + erfc(x) + sqrt(1 + x^2) + tanh(f) + asinh(f) + |x| + Min(x, b) + Max(f, 0) + H(f) + sign(x)
    + (1 + f^2)^1.5 + Piecewise(f^2 if x > 0 and f > 0, b otherwise) + pi E / b. One event: x - b.
    """

    ports = (Power("port"),)
    parameters = (Param("a", "", 2.0), Param("b", "", 0.5))
    states = (State("x"),)

    def equations(self, s):
        e, f, x = s.port.e, s.port.f, s.x
        law = (s.a * sympy.sin(x) * sympy.cos(f) + sympy.tan(f / 9) + sympy.atan2(f, s.a)
               + sympy.exp(-f ** 2) + sympy.log(1 + f ** 2) + sympy.erf(f) + sympy.erfc(x)
               + sympy.sqrt(1 + x ** 2) + sympy.tanh(f) + sympy.asinh(f) + sympy.Abs(x) + sympy.Min(x, s.b)
               + sympy.Max(f, 0) + sympy.Heaviside(f) + sympy.sign(x)
               + (1 + f ** 2) ** sympy.Rational(3, 2)
               + sympy.Piecewise((f ** 2, sympy.And(x > 0, f > 0)), (s.b, True)) + sympy.pi * sympy.E / s.b)
        return [s.der(x) - f, e - law]

    def events(self, s):
        return [(s.x - s.b, 0)]


def per_instance(k, name, V, D, P, M):
    fn = k.on_floats[name][0]
    return np.array([fn(0.3, v, d, p, m, 1) for v, d, p, m in
                     zip(V.T.tolist(), D.T.tolist(), P.T.tolist(), M.T.tolist())]).T


#: float code against numpy's vectorised call (module docstring)
ROUNDOFF = {"rtol": 1e-13, "atol": 1e-13}


def test_every_printed_function_on_floats_gives_numpys_values(rng):
    """(erf and erfc: scipy.special's, vectorised; sympy's NumPy printer writes them through math,
    which takes no arrays.)"""
    k = kernel_for(Everything(), (1,))
    assert set(k.on_floats) == {"residual", "jacobian", "events"}
    N = 40
    V = rng.normal(size=(len(k.local), N))
    V[:, :4] = 0.0  # H(0), sign(0), Piecewise's and Min's ties
    D = rng.normal(size=(1, N))
    P = k.prepare(np.tile([[2.0], [0.5]], (1, N)))
    M = np.zeros((0, N))
    for name in ("residual", "jacobian", "events"):
        vec = getattr(k, name)(0.3, V, D, P, M, N)
        np.testing.assert_allclose(per_instance(k, name, V, D, P, M), vec, **ROUNDOFF, err_msg=name)


class Root(Component):
    """A one-port e = sqrt(f) + exp(f) + 1/f + f^1.5: undefined or overflowing for some flows.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        f = s.port.f
        return [s.port.e - (sympy.sqrt(f) + sympy.exp(f) + 1 / f + f ** sympy.Rational(3, 2))]


@pytest.mark.parametrize("flow, expect", [(-1.0, "nan"), (0.0, "inf"), (800.0, "inf"), (4.0, "finite")])
def test_a_group_evaluates_with_numpy_where_math_raises(flow, expect):
    """math.sqrt(-1) and math.exp(800) raise, 1 / 0.0 raises and (-1.0) ** 1.5 is complex on
    floats; numpy gives nan or inf, which the solver handles (it retries the step)."""
    m = Model("m")
    m.add("src", SF(F=flow, domain="electrical"))
    m.add("root", Root())
    m.connect(m.src.port, m.root.port)
    dae = m.compile()
    y = np.zeros(dae.n)
    idx, sign = dae.lookup("root.port.f")
    y[idx] = sign * flow
    with np.errstate(all="ignore"):
        F = dae.residual(0.0, y, np.zeros(dae.n))
    root = dae.groups[[g.kernel.type_name for g in dae.groups].index("Root")]
    law = F[root.row0]  # e - (...) at e = 0
    assert {"nan": np.isnan(law), "inf": np.isinf(law), "finite": np.isfinite(law)}[expect]
    if expect == "finite":
        assert -law == pytest.approx(2 + math.exp(4) + 0.25 + 8, rel=1e-14)


class Sinc(Component):
    """e = sinc(f) = sin(f) / f: numpy's sinc has no float version here.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - sympy.sinc(s.port.f)]


def test_a_kernel_calling_a_function_without_a_float_version_stays_vectorised():
    k = kernel_for(Sinc(), (1,))
    assert k.on_floats == {}
    V = np.array([[0.0, 0.0], [1.5, -0.5]])
    r = k.residual(0.0, V, np.zeros((0, 2)), k.prepare(np.zeros((0, 2))), np.zeros((0, 2)), 2)
    assert r[0] == pytest.approx(-np.sin(V[1]) / V[1], rel=1e-15)


def test_the_cost_estimates_favour_floats_for_few_instances_of_costly_kernels():
    def fn(n_ops):
        body = " + ".join(f"v{i} * v{i}" for i in range(n_ops // 2 + 1))
        return ast.parse(f"def residual(t, V, D, P, M, N):\n    out = {body}\n").body[0]

    def most(n_ops):  # the most instances for which floats are estimated to be cheaper
        vectorised, per = _float_costs(fn(n_ops))
        return max(0, int((vectorised - FLOAT_CALL_US) // per))

    assert most(0) == 0  # one product: numpy's one call is as cheap as converting
    assert most(250) >= 20  # a beam element's size
    assert most(50) < most(250)


def test_models_evaluate_alike_with_and_without_the_float_path(rng):
    """Two flow sources driving one Everything each (N = 2 of both): the residual with every instance
    on floats (the model's plan), with each group's own call, and vectorised (every kernel's float
    code removed) agree to roundoff, as do the Jacobian and the event functions."""
    m = Model("m")
    for i in (1, 2):
        m.add(f"src{i}", SF(F=0.5 * i, domain="electrical"))
        m.add(f"load{i}", Everything())
        m.connect(m[f"src{i}"].port, m[f"load{i}"].port)
    dae = m.compile()
    assert dae._on_floats()
    g = dae.groups[[g.kernel.type_name for g in dae.groups].index("Everything")]
    assert g.N == 2 and FLOAT_CALL_US + g.N * g.kernel.on_floats["residual"][2] < g.kernel.on_floats["residual"][1]
    y, yp = rng.normal(size=dae.n), rng.normal(size=dae.n)
    planned = dae.residual(0.1, y, yp)
    got = dae._residual_grouped(0.1, y, yp), dae.jacobian(0.1, y, yp, 3.0).toarray(), dae.events(0.1, y, yp)
    saved = [g.kernel.on_floats for g in dae.groups]
    try:
        for g in dae.groups:
            g.kernel.on_floats = {}
        vec = dae._residual_grouped(0.1, y, yp), dae.jacobian(0.1, y, yp, 3.0).toarray(), dae.events(0.1, y, yp)
    finally:
        for g, s in zip(dae.groups, saved):
            g.kernel.on_floats = s
    # (the generated code and the group's float call run the same float code: only the sums' order
    # could differ, which the generated code keeps as numpy's)
    np.testing.assert_allclose(planned, got[0], **ROUNDOFF)
    for a, b in zip(got, vec):
        np.testing.assert_allclose(a, b, **ROUNDOFF)


def test_many_instances_of_a_cheap_kernel_stay_vectorised(rng):
    """300 resistors on one junction: numpy's one call per kernel beats 300 calls on floats."""
    m = Model("m")
    m.add("j", Zero())
    m.add("src", SE(E=1.0, domain="electrical"))
    m.connect(m.src.port, m.j)
    for i in range(300):
        m.add(f"r{i}", R(R=1.0 + i))
        m.connect(m.j, m[f"r{i}"].port)
    dae = m.compile(eliminate=False)  # (the full model's evaluation is what is tested)
    assert not dae._on_floats()
    y = rng.normal(size=dae.n)
    F = dae.residual(0.0, y, np.zeros(dae.n))
    for i in (0, 150, 299):
        (ie, se), (jf, sf) = dae.lookup(f"r{i}.port.e"), dae.lookup(f"r{i}.port.f")
        assert se * y[ie] - (1.0 + i) * sf * y[jf] in F  # (the resistor's row: e - R f)


class Powers(Component):
    """e = f^2 + (f + 1)^2 + 1/f + f^(1/2) + f^(3/2) + f^-2.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        f = s.port.f
        return [s.port.e - (f ** 2 + (f + 1) ** 2 + 1 / f + sympy.sqrt(f) + f ** sympy.Rational(3, 2) + f ** -2)]


def test_powers_on_floats_are_written_out_and_give_numpys_values(rng):
    """x**2 is x*x (or _square), x**-1 1/x, x**(1/2) sqrt(x) in the float code, other powers math.pow
    (_NumpyPowers: faster than C's pow on floats; numpy takes the same fast paths on arrays), and the
    values are numpy's to roundoff."""
    k = kernel_for(Powers(), (1,))
    text = ast.unparse(k.float_defs["residual"])
    assert "v1 * v1" in text and "_square(v1 + 1)" in text and "numpy.sqrt(v1)" in text and "_pow(v1, 3 / 2)" in text
    assert "**" not in text + ast.unparse(k.float_defs["jacobian"])
    tree = ast.parse("def f(t, V, D, P, M, N):\n    v0 = V[0]\n    return v0 ** -1 + v0 ** 0.5 + t ** -1\n")
    assert "1.0 / v0 + numpy.sqrt(v0) + t ** (-1)" in ast.unparse(_numpy_powers(tree))
    N = 3000
    V = np.vstack([np.zeros(N), rng.uniform(0.1, 10.0, N)])
    empty = np.zeros((0, N))
    for name in ("residual", "jacobian"):
        vec = getattr(k, name)(0.0, V, empty, k.prepare(empty), empty, N)
        np.testing.assert_allclose(per_instance(k, name, V, empty, k.prepare(empty), empty), vec, **ROUNDOFF,
                                   err_msg=name)


def test_a_fractional_power_of_a_negative_base_raises_on_floats():
    """Python's ** would give a complex number; math.pow raises, and the caller evaluates with numpy
    (nan)."""
    fn = kernel_for(Powers(), (1,)).on_floats["residual"][0]
    with pytest.raises(ValueError):
        fn(0.0, [0.0, -2.0], [], [], [], 1)


class TimeLaw(Component):
    """e = exp(-t^2) + f (t + f)^2: t is a float in the vectorised call too.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - (sympy.exp(-s.t ** 2) + s.port.f * (s.t + s.port.f) ** 2)]


def test_powers_of_time_alone_stay_powers(rng):
    """A power of t and numbers alone is not rewritten (t is no array in the vectorised call); the
    values are the vectorised call's to roundoff."""
    k = kernel_for(TimeLaw(), (1,))
    text = ast.unparse(k.float_defs["residual"])
    assert "t ** 2" in text and "_square(t + v1)" in text
    empty = np.zeros((0, 1))
    fn = k.on_floats["residual"][0]
    for t in rng.uniform(0.0, 3.0, 30).tolist():
        V = np.array([[0.0], [rng.uniform(-1.0, 1.0)]])
        vec = k.residual(t, V, empty, k.prepare(empty), empty, 1)
        np.testing.assert_allclose(fn(t, V[:, 0].tolist(), [], [], [], 1), vec[:, 0], **ROUNDOFF, err_msg=str(t))
