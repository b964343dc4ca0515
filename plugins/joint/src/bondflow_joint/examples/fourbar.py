"""The rigid four-bar of the source paper's example 2, built from bodies and revolute joints.

Link data (Damić, Cohodar & Kulenović 2011): crank 0.2 m / 0.6811 kg / 2.27e-3 kg m^2, connecting rod
0.9 m / 2.474 kg / 1.669e-1 kg m^2, follower 0.5196174 m / 1.47 kg / 3.308e-2 kg m^2. The ground-pivot
geometry of the original is not available; this one is chosen (and closes): crank pivot O2 = (0, 0),
follower pivot O4 = (1.0, 0) m, so the ground link is d = 1.0 m. Grashof: s + l = 0.2 + 1.0 <= p + q =
0.9 + 0.5196, a crank-rocker whose crank turns fully; the transmission angle stays in [62, 113] deg. At
t = 0 the crank lies along +x (theta2 = 0) and the mechanism is in its open (upper) assembly.

Driving torque (the original's is not available): T = T0 (1 - exp(-(t/tau)^2)), T0 = 0.01 N m,
tau = 1 s, on the crank; no gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bondflow import Model

from ..assembly import ground_pin, pin
from ..components import Body
from ..forces import Torque


@dataclass(frozen=True)
class LinkData:
    """One link: length [m], mass [kg], area [m^2], second moment [m^4], E [Pa], centroidal J [kg m^2]."""

    L: float
    m: float
    A: float
    I: float
    E: float
    J: float


CRANK = LinkData(0.2, 0.6811, 1.257e-3, 1.257e-7, 2.1e11, 2.27e-3)
ROD = LinkData(0.9, 2.474, 1.96e-3, 3.068e-7, 1e7, 1.669e-1)
FOLLOWER = LinkData(0.5196174, 1.47, 7.068e-4, 3.976e-8, 2.1e11, 3.308e-2)
GROUND = 1.0  # [m], O2 = (0, 0), O4 = (GROUND, 0)
T0, TAU = 0.01, 1.0
TORQUE_LAW = "T0*(1 - exp(-(t/tau)**2))"


def freudenstein(theta2: np.ndarray | float, a: float = CRANK.L, b: float = ROD.L, c: float = FOLLOWER.L,
                 d: float = GROUND) -> tuple[np.ndarray, np.ndarray]:
    """Follower and rod angles (theta4, theta3) [rad] of the open assembly for crank angles theta2.

    Freudenstein's equation K1 cos(t4) - K2 cos(t2) + K3 = cos(t2 - t4), K1 = d/a, K2 = d/c,
    K3 = (a^2 - b^2 + c^2 + d^2)/(2 a c), solved in closed form with the half-angle substitution
    (A tan^2(t4/2) + B tan(t4/2) + C = 0); the rod angle follows from the loop closure.
    """
    t2 = np.asarray(theta2, dtype=float)
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)
    A = math.cos(0) * np.cos(t2) - K1 - K2 * np.cos(t2) + K3
    B = -2 * np.sin(t2)
    C = K1 - (K2 + 1) * np.cos(t2) + K3
    t4 = 2 * np.arctan2(-B - np.sqrt(B * B - 4 * A * C), 2 * A)  # the minus root: upper (open) branch
    # rod angle from the loop a e^(i t2) + b e^(i t3) = d + c e^(i t4)
    t3 = np.arctan2(c * np.sin(t4) - a * np.sin(t2), d + c * np.cos(t4) - a * np.cos(t2))
    wrap = lambda a: np.angle(np.exp(1j * a))  # noqa: E731  (-pi, pi]
    return wrap(t4), wrap(t3)


def initial_points(theta2: float = 0.0) -> dict[str, tuple[float, float]]:
    """Joint positions [m]: O2, A (crank-rod), B (rod-follower), O4, for crank angle theta2."""
    t4, _ = freudenstein(theta2)
    A = (CRANK.L * math.cos(theta2), CRANK.L * math.sin(theta2))
    B = (GROUND + FOLLOWER.L * math.cos(float(t4)), FOLLOWER.L * math.sin(float(t4)))
    return {"O2": (0.0, 0.0), "A": A, "B": B, "O4": (GROUND, 0.0)}


def link_body(p: tuple[float, float], q: tuple[float, float], data: LinkData, effects=None) -> Body:
    """A slender rigid link from p to q: centre of mass at the middle, ports a (at p) and b (at q)."""
    L = math.dist(p, q)
    return Body(points={"a": (-L / 2, 0.0), "b": (L / 2, 0.0)}, m=data.m, J=data.J,
                x=(p[0] + q[0]) / 2, y=(p[1] + q[1]) / 2, theta=math.atan2(q[1] - p[1], q[0] - p[0]),
                effects=effects)


def rigid_fourbar(T0: float = T0, tau: float = TAU, friction: float = 0.0) -> Model:
    """The rigid four-bar: bodies crank, rod, follower; pins O2, A, B, O4; torque ``drive`` on the crank."""
    P = initial_points()
    m = Model("fourbar")
    crank = m.add("crank", link_body(P["O2"], P["A"], CRANK))
    rod = m.add("rod", link_body(P["A"], P["B"], ROD))
    follower = m.add("follower", link_body(P["O4"], P["B"], FOLLOWER))
    drive = m.add("drive", Torque(expr=TORQUE_LAW, T0=T0, tau=tau))
    kw = {"effects": ["friction"], "c": friction} if friction else {}
    ground_pin(m, crank.a, P["O2"], "O2", also=(drive.port,), **kw)
    pin(m, crank.b, rod.a, "A", **kw)
    pin(m, rod.b, follower.b, "B", **kw)
    ground_pin(m, follower.a, P["O4"], "O4", **kw)
    return m
