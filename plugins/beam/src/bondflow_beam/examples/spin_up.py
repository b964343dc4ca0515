"""A beam spun up about a fixed axis by a prescribed angle (Kane, Ryan & Banerjee, J. Guidance 10, 1987).

A uniform beam without tip mass, clamped at the axis (L = 10 m, EA = 2.8e7 N, rho A = 1.2 kg/m,
EI = 1.4e4 N m^2: E = 7e10 Pa, A = 4e-4 m^2, rho = 3000 kg/m^3, I = 2e-7 m^4), driven through a
bondflow-joint PrescribedAngle from rest to Omega = 6 rad/s by their spin-up law over Ts = 15 s, then at
constant speed; its tip is a FreeEnd. In steady rotation the tip stretches by the closed form of a bar,
rho A Omega^2 L^3 / (3 EA) = 0.514 mm (u'' EA = -rho A Omega^2 x, u(0) = 0, u'(L) = 0).
"""

from __future__ import annotations

import numpy as np

from bondflow import Model
from bondflow_joint import FreeEnd, Ground, PrescribedAngle

from ..components import Beam

L, E, A, RHO, I = 10.0, 7e10, 4e-4, 3000.0, 2e-7
OMEGA, TS = 6.0, 15.0
#: theta(t) [rad]: Omega / Ts (t^2 / 2 + (Ts / 2 pi)^2 (cos(2 pi t / Ts) - 1)) up to Ts, then Omega (t - Ts / 2)
SPIN_UP = ("Omega/Ts*(t**2/2 + (Ts/(2*pi))**2*(cos(2*pi*t/Ts) - 1))*Heaviside(Ts - t, 1)"
           " + Omega*(t - Ts/2)*Heaviside(t - Ts, 0)")
#: the steady tip stretch rho A Omega^2 L^3 / (3 EA) [m]
STRETCH = RHO * A * OMEGA**2 * L**3 / (3 * E * A)


def spun_beam(n: int = 10) -> Model:
    """The beam of ``n`` elements on its prescribed spin-up (``drive.theta`` the angle, ``beam.e{n}.x2``,
    ``beam.e{n}.y2`` the tip)."""
    model = Model("krb")
    ground = model.add("ground", Ground())
    beam = model.add("beam", Beam(n=n, L=L, E=E, A=A, I=I, rho=RHO))
    drive = model.add("drive", PrescribedAngle(theta=SPIN_UP, Omega=f"{OMEGA} rad/s", Ts=f"{TS} s"))
    end = model.add("end", FreeEnd())
    model.node(ground.port, drive.a, name="axis")
    model.node(drive.b, beam.a, name="root")  # clamped: the root turns with the drive
    model.node(beam.b, end.port, name="tip")
    return model


def atol(dae) -> np.ndarray:
    """Absolute tolerances for a compiled :func:`spun_beam`: 1e-6 on positions and angles (the stretch is
    5e-5 of the tip's 10 m radius), 1e-2 on velocities (m/s, rad/s), whose accuracy the stretch does not
    need."""
    return np.array([1e-2 if u in ("m/s", "rad/s") else 1e-6 for u in dae.units])
