"""Small builders shared by the core tests."""

from __future__ import annotations

import numpy as np

from bondflow import Component, Model, One, Power, State
from bondflow.elements import C, GY, I, R, SE


def values(dae, y: np.ndarray, name: str) -> float:
    idx, sign = dae.lookup(name)
    return sign * y[idx]


def set_value(dae, y: np.ndarray, name: str, v: float) -> None:
    idx, sign = dae.lookup(name)
    y[idx] = sign * v


def series_rlc(E=1.0, Rv=2.0, L=0.5, Cv=0.1) -> Model:
    m = Model("rlc")
    j = m.add("j", One())
    m.add("src", SE(E=E, domain="electrical"))
    m.add("r", R(R=Rv))
    m.add("l", I(I=L))
    m.add("c", C(C=Cv))
    m.connect(m.src.port, j)
    for x in ("r", "l", "c"):
        m.connect(j, m[x].port)
    return m


def dc_motor(V=12.0, Ra=1.0, La=0.01, K=0.05, J=0.002, b=1e-4) -> Model:
    """SE -> 1(R, L) -> GY -> 1(J, b): armature circuit, back-emf gyrator, rotor."""
    m = Model("motor")
    el, mech = m.add("el", One(domain="electrical")), m.add("mech", One(domain="rotational"))
    m.add("src", SE(E=V))
    m.add("Ra", R(R=Ra))
    m.add("La", I(I=La))
    m.add("gy", GY(r=K))
    m.add("J", I(I=J))
    m.add("b", R(R=b))
    m.connect(m.src.port, el)
    m.connect(el, m.Ra.port)
    m.connect(el, m.La.port)
    m.connect(el, m.gy.p1)
    m.connect(m.gy.p2, mech)
    m.connect(mech, m.J.port)
    m.connect(mech, m.b.port)
    return m


class Mass2D(Component):
    """A planar point with momentum (px, py) of mass 2 and angular momentum h of inertia 0.5."""

    ports = (Power("port", "planar"),)
    states = (State("px"), State("py"), State("h"))

    def equations(self, s):
        e, f = s.port.e, s.port.f
        return [s.der(s.px) - e[0], s.der(s.py) - e[1], s.der(s.h) - e[2],
                f[0] - s.px / 2.0, f[1] - s.py / 2.0, f[2] - s.h / 0.5]


class Push(Component):
    """A constant planar effort (1 N, -2 N, 0.5 N m)."""

    ports = (Power("port", "planar"),)

    def equations(self, s):
        return [s.port.e[0] - 1.0, s.port.e[1] + 2.0, s.port.e[2] - 0.5]


def planar_push() -> Model:
    """A Push driving a Mass2D through a 1-junction: vector bonds of the planar domain."""
    m = Model("planar")
    j = m.add("j", One())
    m.add("push", Push())
    m.add("body", Mass2D())
    m.connect(m.push.port, j)
    m.connect(j, m.body.port)
    return m
