"""Small builders shared by the core tests."""

from __future__ import annotations

import numpy as np

from bondflow import Model, One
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
