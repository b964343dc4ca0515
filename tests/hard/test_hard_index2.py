"""Index-2 mechanics (Hairer & Wanner II, VII.1; the Test Set for IVP Solvers, release 2.4): the pendulum over long times
(energy, drift, phase) and Simeon's flexible slider crank."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bondflow.solver import solve
from bondflow_testset import Pendulum, SliderCrank, mescd

from .checks import assert_finished, assert_steps_sound


def _pendulum_reference(p: Pendulum, t_end: float) -> np.ndarray:
    """The full DAE state at t_end from the angle ODE, DOP853 at 1e-13."""
    ode = p.ode_form()
    sol = solve_ivp(ode.fun, (0.0, t_end), ode.z0, method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.success
    return ode.to_y(t_end, sol.y[:, -1])


@pytest.mark.parametrize("t_end, rtol", [(20.0, 1e-5), pytest.param(100.0, 1e-6, marks=pytest.mark.slow),
                                         pytest.param(100.0, 1e-8, marks=pytest.mark.slow)])
def test_pendulum_long_run_keeps_energy_constraint_and_phase(t_end, rtol):
    """m = L = 1, g = 9.81, from rest at the horizontal. Bounds, all
    proportional to rtol and to the time span T (errors of an undamped
    oscillation grow with the number of periods):

    - position drift |x^2 + y^2 - 1| <= 100 rtol T/10 (positions are integrals
      of velocities: the position constraint is not enforced, only its
      derivative x u + y v = 0);
    - velocity constraint |x u + y v| <= 100 rtol (an equation of the DAE);
    - energy |E(t) - E(0)| <= 100 rtol (T/10) m g L (BDF damps a little, it
      must not pump energy in or lose it fast);
    - state at T against the angle ODE: |y - yref| <= 3000 rtol T / (1 s)
      (positions, velocities and lambda).
    """
    p = Pendulum()
    res = solve(p, t_end, rtol=rtol, atol=rtol)
    assert_finished(res)
    x, y, u, v, lam = res.y.T
    scale = t_end / 10.0
    assert np.abs(x * x + y * y - 1.0).max() <= 100 * rtol * scale
    assert np.abs(x * u + y * v).max() <= 100 * rtol
    energy = 0.5 * p.m * (u * u + v * v) + p.m * p.g * y
    assert np.abs(energy - energy[0]).max() <= 100 * rtol * scale * p.m * p.g * 1.0
    err = np.abs(res.y[-1] - _pendulum_reference(p, t_end))
    assert err.max() <= 3000 * rtol * t_end, err
    assert_steps_sound(res, floor=1e-3 * rtol)


@pytest.mark.parametrize("rtol", [1e-3, pytest.param(1e-4, marks=pytest.mark.slow),
                                  pytest.param(1e-5, marks=pytest.mark.slow),
                                  pytest.param(1e-6, marks=pytest.mark.slow)])
def test_slider_crank_index2_reaches_the_reference(rtol):
    """Simeon's flexible slider crank (24 variables, index 2, t in [0, 0.1]),
    where IDA, DASSL and DASKR fail at the first step (published). Bounds:
    mixed error of the seven positions within 10 rtol (mescd >= digits - 1);
    position-constraint drift within 10 rtol over the run."""
    p = SliderCrank()
    res = solve(p, 0.1, rtol=rtol, atol=rtol)
    assert_finished(res)
    assert mescd(p.reference.select(res.y[-1]), p.reference.y, rtol, rtol) >= -np.log10(rtol) - 1.0
    drift = max(np.abs(p.position_constraints(t, yy)).max() for t, yy in zip(res.t, res.y))
    assert drift <= 10 * rtol, drift
    assert_steps_sound(res, floor=1e-4 * rtol)
