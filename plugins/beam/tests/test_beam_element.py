"""The element's hand-derived forces against Lagrange's equations by finite differences of T, U, D."""

import numpy as np
import pytest
import sympy

from bondflow_beam.element import closed, derive

ALL = ("geometric_stiffening", "rotary_inertia", "damping")


def numeric(effects):
    d = derive(frozenset(effects))
    args = [*d["q"], *d["v"], *d["vdot"], *d["params"]]
    f = sympy.lambdify(args, [closed(x, d) for x in d["forces"]], "numpy")
    T, U, D = (sympy.lambdify(args, closed(d[k], d), "numpy") for k in ("T", "U", "D"))
    return f, T, U, D


@pytest.mark.parametrize("effects", [pytest.param((), marks=pytest.mark.slow), ALL])
def test_forces_are_lagranges_equations(effects):
    rng = np.random.default_rng(7)
    f, T, U, D = numeric(effects)
    params = [7e10, 2.5e-4, 1.3e-10, 2766.0, 0.18, 0.01, 0.0, 0.0]
    for _ in range(3):
        beta = rng.uniform(-3, 3)
        q = np.array([0.3, -0.2, beta + 0.05, 0.3 + 0.18 * np.cos(beta) + 1e-4, -0.2 + 0.18 * np.sin(beta),
                      beta - 0.08])
        v, vd = rng.normal(size=6), rng.normal(size=6)
        call = lambda fun, q=q, v=v, vd=vd: fun(*q, *v, *vd, *params)  # noqa: E731
        h = 1e-6
        grad = lambda fun, x, which: np.array([  # noqa: E731
            (fun(*(x + h * np.eye(6)[k] if which == 0 else q), *(x + h * np.eye(6)[k] if which == 1 else v), *vd,
                 *params)
             - fun(*(x - h * np.eye(6)[k] if which == 0 else q), *(x - h * np.eye(6)[k] if which == 1 else v), *vd,
                   *params)) / (2 * h) for k in range(6)])
        dTdq = grad(T, q, 0)
        dUdq = grad(U, q, 0)
        dDdv = grad(D, v, 1)

        def p_of(qq, vv):
            return np.array([(T(*qq, *(vv + h * np.eye(6)[k]), *vd, *params)
                              - T(*qq, *(vv - h * np.eye(6)[k]), *vd, *params)) / (2 * h) for k in range(6)])

        eps = 1e-5  # d/dt p along q' = v, v' = vd
        dpdt = (p_of(q + eps * v, v + eps * vd) - p_of(q - eps * v, v - eps * vd)) / (2 * eps)
        expected = dpdt - dTdq + dUdq + dDdv
        got = np.array(call(f))
        assert np.allclose(got, expected, rtol=1e-5, atol=1e-6 * np.abs(expected).max())
