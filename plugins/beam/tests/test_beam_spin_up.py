"""A beam spun up about a fixed axis by a prescribed angle (Kane, Ryan & Banerjee, J. Guidance 10, 1987;
the model: :mod:`bondflow_beam.examples.spin_up`).

Checks: the transverse tip deflection stays bounded (a model without the coupling of the axial force
with bending diverges at this speed; KRB's figure peaks near 0.57 m) and the tip stretch settles at the
closed form of a bar in steady rotation, rho A Omega^2 L^3 / (3 EA) = 0.514 mm, within 2 %.

The tolerance: the stretch is 5e-5 of the tip's 10 m radius, so positions need an absolute error well
below it: rtol 1e-5 (1e-4 m per step on 10 m, in the direction of travel; radially the axial stiffness
holds it) with atol 1e-6 m; velocities, whose accuracy the check does not need, atol 1e-2.
"""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_beam.examples.spin_up import L, STRETCH, TS, atol, spun_beam


def run(n: int, rtol: float, t_end: float):
    dae = spun_beam(n).compile()
    res = solve(dae, t_end, rtol=rtol, atol=atol(dae), t_eval=np.linspace(0.0, t_end, int(40 * t_end) + 1))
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
