"""Seed example 1: a torque-driven hub with a flexible beam and a tip mass (Damić, Cohodar & Kulenović 2011).

L = 1.8 m, A = 2.5e-4 m^2, rho = 2766 kg/m^3, I = 1.3021e-10 m^4, E = 6.9e10 Pa, hub radius 0.05 m,
hub inertia 0.30 kg m^2, tip mass 0.085 kg, ten co-rotational beam elements. The original torque law
is not available; the one used is the rest-to-rest single-period sine
T = T0 sin(2 pi t / Tp) for t < Tp, 0 after, Tp = 2 s, with T0 = 1 N m or 7 N m.

The hub is a rigid body pinned to the ground at its centre; the beam's root is welded to the hub at
radius 0.05 m; the tip mass is a point mass on the beam's last node. ``locked=True`` welds the hub
to the ground instead (a clamped cantilever with a tip mass).
"""

from __future__ import annotations

import math

import numpy as np

from bondflow import Model
from bondflow_joint import Body, Ground, PointMass, Torque, ground_pin, weld

from ..components import Beam

L, A, RHO, I, E = 1.8, 2.5e-4, 2766.0, 1.3021e-10, 6.9e10
R_HUB, J_HUB, M_TIP = 0.05, 0.30, 0.085
TP = 2.0
TORQUE_LAW = "T0*sin(2*pi*t/Tp)*Heaviside(Tp - t, 0)"
#: exact natural frequencies of the clamped cantilever with tip mass [Hz] (the frequency equation of an
#: Euler-Bernoulli cantilever with a point tip mass)
CANTILEVER_HZ = (0.5513, 3.5310, 10.0325)


def rotating_beam(T0: float = 1.0, n: int = 10, E: float = E, locked: bool = False,
                  effects: list[str] | None = None, eta: float | None = None) -> Model:
    """The model; parts: ``hub`` (Body), ``beam`` (Beam), ``tip`` (PointMass), ``drive`` (Torque)."""
    m = Model("rotating_beam")
    hub = m.add("hub", Body(points={"c": (0.0, 0.0), "root": (R_HUB, 0.0)}, m=1.0, J=J_HUB))
    extra = {} if eta is None else {"eta": eta}
    beam = m.add("beam", Beam(n=n, L=L, x=R_HUB, y=0.0, angle=0.0, E=E, A=A, I=I, rho=RHO, effects=effects,
                              **extra))
    tip = m.add("tip", PointMass(m=M_TIP, x=R_HUB + L, y=0.0))
    if locked:
        g = m.add("ground", Ground())
        weld(m, g.port, hub.c, "clamp")
    else:
        drive = m.add("drive", Torque(expr=TORQUE_LAW, T0=T0, Tp=TP))
        ground_pin(m, hub.c, (0.0, 0.0), "axle", also=(drive.port,))
    weld(m, hub.root, beam.a, "root")
    m.node(beam.b, tip.port, name="tip_node")
    return m


def rigid_inertia(n_rotary: bool = True) -> float:
    """Moment of inertia [kg m^2] of hub + undeformed beam + tip mass about the axle."""
    beam = RHO * A * ((R_HUB + L) ** 3 - R_HUB ** 3) / 3 + (RHO * I * L if n_rotary else 0.0)
    return J_HUB + beam + M_TIP * (R_HUB + L) ** 2


def rigid_hub_angle(t: np.ndarray, T0: float) -> np.ndarray:
    """Hub angle [rad] of the rigid system under the torque law: J theta'' = T(t), from rest."""
    t = np.asarray(t, dtype=float)
    w = 2 * math.pi / TP
    J = rigid_inertia()
    inside = T0 / J * (t / w - np.sin(w * t) / w ** 2)
    end = T0 / J * (TP / w)
    return np.where(t < TP, inside, end)  # rest-to-rest: the rigid body stops at t = Tp


def tip_deflection(res, hub_angle_name: str = "hub.theta", tip: str = "tip") -> np.ndarray:
    """Tip deflection [m] across the undeformed beam line that turns with the hub (hub frame y)."""
    th = res[hub_angle_name]
    x, y = res[f"{tip}.x"], res[f"{tip}.y"]
    return -np.sin(th) * x + np.cos(th) * y
