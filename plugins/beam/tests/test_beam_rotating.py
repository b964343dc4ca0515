"""Seed example 1: the torque-driven hub with a flexible beam and tip mass."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_joint import energy_balance, energy_terms
from bondflow_beam.examples.rotating_beam import TP, rigid_hub_angle, rigid_inertia, rotating_beam, tip_deflection

# the beam asks for orders <= 2 and the filtered error estimate itself (BeamElement.max_order,
# error_filter); max_steps turns a crawl into a failure with the solver's message
SOLVE = dict(max_steps=50_000)


def smallest_step(res, after: float) -> float:
    """The smallest step [s] taken after time ``after`` (the start-up excluded)."""
    h = np.diff(res.t)
    return float(h[res.t[1:] > after].min())


@pytest.mark.slow
def test_very_stiff_beam_follows_the_rigid_body_motion():
    # E x 1e4: the first bending mode at 55 Hz, the axial ones near 1e5 rad/s, all undamped
    model = rotating_beam(T0=1.0, E=6.9e10 * 1e4)
    dae = model.compile()
    res = solve(dae, TP, rtol=1e-6, atol=1e-8, **SOLVE)
    assert res.success, res.message
    ref = rigid_hub_angle(res.t, 1.0)
    assert np.abs(res["hub.theta"] - ref).max() < 2e-3 * ref[-1]
    assert smallest_step(res, 0.1) > 1e-5  # [s]: no collapse (it fell to 2e-8 s at t = 1.05 s unfiltered)


def test_first_steps_conserve_energy():
    # the first 50 ms of the 7 N m run (the fast check; the whole run is the slow one below)
    model = rotating_beam(T0=7.0)
    dae = model.compile()
    res = solve(dae, 0.05, rtol=1e-4, atol=1e-6, max_order=5, max_steps=2000)
    assert res.success, res.message
    e = energy_terms(dae, res)
    assert e["work"][-1] > 0
    assert np.abs(energy_balance(dae, res)).max() < 1e-3 * e["work"][-1]


def test_rigid_inertia_figure():
    # hub 0.30 + beam rho A ((r+L)^3 - r^3)/3 + tip m (r+L)^2
    assert rigid_inertia() == pytest.approx(0.30 + 2766 * 2.5e-4 * (1.85**3 - 0.05**3) / 3 + 0.085 * 1.85**2
                                            + 2766 * 1.3021e-10 * 1.8, rel=1e-12)


@pytest.fixture(scope="module")
def run7():  # noqa: D103 - used only by the slow, known-failing tests below
    model = rotating_beam(T0=7.0)
    dae = model.compile()
    res = solve(dae, 3.0, rtol=1e-5, atol=1e-7, **SOLVE)
    assert res.success, res.message
    return model, dae, res


@pytest.mark.slow
def test_energy_balance_torque_work_is_kinetic_plus_strain(run7):
    model, dae, res = run7
    e = energy_terms(dae, res)
    W = e["work"]
    assert W.max() > 5.0  # [J]
    assert e["potential"].max() > 0.05 * W.max()  # the beam does bend: strain energy matters
    assert np.abs(energy_balance(dae, res)).max() < 1e-4 * W.max()


@pytest.mark.slow
def test_large_tip_deflection_at_7_Nm(run7):
    model, dae, res = run7
    d = tip_deflection(res)
    assert np.abs(d).max() > 0.1  # [m]: a sizeable fraction of L = 1.8 m
    assert smallest_step(res, 0.1) > 1e-5  # [s]


@pytest.mark.slow
def test_free_vibration_after_the_pulse_keeps_its_energy(run7):
    # after t = Tp the torque is zero: kinetic + strain energy is constant (no damping); the A-stable
    # BDF2 may only lose a little of it, never gain
    model, dae, res = run7
    e = energy_terms(dae, res)
    after = res.t >= TP
    total = e["kinetic"][after] + e["potential"][after]
    assert np.ptp(total) < 1e-3 * e["work"].max()


@pytest.mark.slow
def test_energy_balance_with_structural_damping():
    model = rotating_beam(T0=7.0, effects=["geometric_stiffening", "rotary_inertia", "damping"], eta=2e-3)
    dae = model.compile()
    res = solve(dae, 3.0, rtol=1e-5, atol=1e-7, **SOLVE)
    assert res.success, res.message
    e = energy_terms(dae, res)
    assert e["dissipated"][-1] > 1e-3 * e["work"].max()
    assert np.abs(energy_balance(dae, res)).max() < 1e-4 * e["work"].max()
