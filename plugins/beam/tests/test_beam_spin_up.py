"""A beam spun up about a fixed axis by a prescribed angle (Kane, Ryan & Banerjee, J. Guidance 10, 1987).

A uniform beam without tip mass, clamped at the axis (L = 10 m, EA = 2.8e7 N, rho A = 1.2 kg/m,
EI = 1.4e4 N m^2: E = 7e10 Pa, A = 4e-4 m^2, rho = 3000 kg/m^3, I = 2e-7 m^4), is driven through a
bondflow-joint PrescribedAngle from rest to Omega = 6 rad/s by their spin-up law over Ts = 15 s, then at
constant speed; its tip is a FreeEnd. Checks: the transverse tip deflection stays bounded (a model
without the coupling of the axial force with bending diverges at this speed; KRB's figure peaks near
0.57 m) and the tip stretch settles at the closed form of a bar in steady rotation,
rho A Omega^2 L^3 / (3 EA) = 0.514 mm (u'' EA = -rho A Omega^2 x, u(0) = 0, u'(L) = 0), within 2 %.

The tolerance: the stretch is 5e-5 of the tip's 10 m radius, so positions need an absolute error well
below it: rtol 1e-5 (1e-4 m per step on 10 m, in the direction of travel; radially the axial stiffness
holds it) with atol 1e-6 m; velocities, whose accuracy the check does not need, atol 1e-2.
"""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_beam import Beam
from bondflow_joint import FreeEnd, Ground, PrescribedAngle

L, E, A, RHO, I = 10.0, 7e10, 4e-4, 3000.0, 2e-7
OMEGA, TS = 6.0, 15.0
SPIN_UP = ("Omega/Ts*(t**2/2 + (Ts/(2*pi))**2*(cos(2*pi*t/Ts) - 1))*Heaviside(Ts - t, 1)"
           " + Omega*(t - Ts/2)*Heaviside(t - Ts, 0)")
#: rho A Omega^2 L^3 / (3 EA) [m]
STRETCH = 1.2 * OMEGA**2 * L**3 / (3 * 2.8e7)


def spun_beam(n: int) -> Model:
    model = Model("krb")
    ground = model.add("ground", Ground())
    beam = model.add("beam", Beam(n=n, L=L, E=E, A=A, I=I, rho=RHO))
    drive = model.add("drive", PrescribedAngle(theta=SPIN_UP, Omega=f"{OMEGA} rad/s", Ts=f"{TS} s"))
    end = model.add("end", FreeEnd())
    model.node(ground.port, drive.a, name="axis")
    model.node(drive.b, beam.a, name="root")  # clamped: the root turns with the drive
    model.node(beam.b, end.port, name="tip")
    return model


def run(n: int, rtol: float, t_end: float):
    dae = spun_beam(n).compile()
    atol = np.array([1e-2 if u in ("m/s", "rad/s") else 1e-6 for u in dae.units])
    res = solve(dae, t_end, rtol=rtol, atol=atol, t_eval=np.linspace(0.0, t_end, int(40 * t_end) + 1))
    assert res.status == "success", res.message
    th = res["drive.theta"]
    x, y = res[f"beam.e{n}.x2"], res[f"beam.e{n}.y2"]
    stretch = np.cos(th) * x + np.sin(th) * y - L  # along the line that turns with the root
    deflection = -np.sin(th) * x + np.cos(th) * y
    return res, stretch, deflection


def check(res, stretch, deflection, rel: float) -> None:
    after = res.t > TS
    assert np.abs(deflection).max() < 0.6  # bounded through the spin-up (KRB: about 0.57 m)
    late = res.t > res.t[-1] - 1.0
    assert np.abs(deflection[late]).max() < 0.01  # and small once the speed is constant
    assert abs(np.mean(stretch[after]) / STRETCH - 1) < rel
    assert np.ptp(stretch[after]) < 0.02 * STRETCH  # settled: no axial ringing beyond 2 %


def test_tip_stretch_of_a_beam_spun_up_to_6_rad_per_s_reaches_the_closed_form():
    """Four elements, to 18 s: the stretch within 2 % of 0.514 mm (measured 0.23 %)."""
    res, stretch, deflection = run(4, 1e-5, 18.0)
    assert res.stats["stops"] == 1  # the spin-up's end, a corner of the law, is a stop time
    check(res, stretch, deflection, 0.02)


@pytest.mark.slow
def test_tip_stretch_converges_with_ten_elements():
    """Ten elements at rtol 1e-6, to 20 s: within 0.1 % (measured 0.004 %)."""
    res, stretch, deflection = run(10, 1e-6, 20.0)
    check(res, stretch, deflection, 0.001)
