"""``Var(error_test=False)``: the compiled DAE's ``error_test`` mask leaves those variables out, through
elimination too."""

import numpy as np

from bondflow import Component, Model, One, Param, Power, State, Var
from bondflow.elements import SE, R


class Inductor(Component):
    """An inductor with its stored energy as a derived variable: L i' = e, i = f, w = L i^2 / 2."""

    ports = (Power("port"),)
    parameters = (Param("L", "H", 1.0),)
    states = (State("i", "A", 0.0),)
    variables = (Var("w", "J", 0.0, "stored energy", error_test=False), Var("p", "W", 0.0, "power"))

    def equations(self, s):
        return [s.L * s.der(s.i) - s.port.e, s.port.f - s.i, s.w - s.L * s.i**2 / 2, s.p - s.port.e * s.port.f]


def _circuit(inductors: int = 2) -> Model:
    m = Model("c")
    j = m.add("j", One(domain="electrical"))
    m.connect(m.add("src", SE(E=1.0)).port, j)
    m.connect(j, m.add("r", R(R=2.0)).port)
    for k in range(inductors):
        m.connect(j, m.add(f"l{k}", Inductor()).port)
    return m


def test_the_mask_leaves_out_exactly_the_declared_variables():
    dae = _circuit().compile()
    out = {dae.names[i] for i in np.flatnonzero(~dae.error_test)}
    assert out == {"l0.w", "l1.w"}


def test_a_model_without_such_variables_has_no_mask():
    m = Model("c")
    j = m.add("j", One(domain="electrical"))
    m.connect(m.add("src", SE(E=1.0)).port, j)
    m.connect(j, m.add("r", R(R=2.0)).port)
    assert m.compile().error_test is None


def test_elimination_keeps_the_mask_of_the_unknowns_it_keeps():
    full = _circuit().compile()
    reduced = _circuit().compile(eliminate=True)
    assert reduced.n < full.n
    out = {reduced.names[i] for i in np.flatnonzero(~reduced.error_test)}
    assert out == {"l0.w", "l1.w"}
