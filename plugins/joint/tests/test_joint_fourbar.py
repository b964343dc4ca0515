"""The rigid four-bar (seed example 2, rigid): kinematics, energy, drift, a full crank revolution."""

import math

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_joint import energy_balance, energy_terms, joint_drift
from bondflow_joint.examples.fourbar import freudenstein, initial_points, rigid_fourbar

T_END = 12.0  # [s]: the crank turns past one revolution (8.22 rad)


@pytest.fixture(scope="module")
def run():
    model = rigid_fourbar()
    dae = model.compile()
    res = solve(dae, T_END, rtol=1e-8, atol=1e-10)
    assert res.success, res.message
    return model, dae, res


def wrap(a):
    return np.angle(np.exp(1j * a))


def test_initial_assembly_closes():
    P = initial_points()
    assert math.dist(P["A"], P["B"]) == pytest.approx(0.9, abs=1e-12)
    assert math.dist(P["O4"], P["B"]) == pytest.approx(0.5196174, abs=1e-12)
    assert P["B"][1] > 0  # open (upper) assembly


def test_freudenstein_closed_form_closes_the_loop():
    t2 = np.linspace(0, 2 * np.pi, 13)
    t4, t3 = freudenstein(t2)
    gap = 0.2 * np.exp(1j * t2) + 0.9 * np.exp(1j * t3) - 1.0 - 0.5196174 * np.exp(1j * t4)
    assert np.abs(gap).max() < 1e-12


def test_kinematics_match_freudenstein_at_given_crank_angles(run):
    model, dae, res = run
    crank = res["crank.theta"]
    assert np.all(np.diff(crank) > 0)  # driven one way: the crank angle is a valid abscissa
    t2 = np.array([0.5, 1.0, math.pi / 2, 2.0, math.pi, 4.0, 3 * math.pi / 2, 5.5, 2 * math.pi])
    t4_ref, t3_ref = freudenstein(t2)
    t4 = np.interp(t2, crank, np.unwrap(res["follower.theta"]))
    t3 = np.interp(t2, crank, np.unwrap(res["rod.theta"]))
    # linear interpolation between steps limits this, not the integration: compare on the step points too
    assert np.abs(wrap(t4 - t4_ref)).max() < 2e-3
    assert np.abs(wrap(t3 - t3_ref)).max() < 2e-3
    t4s, t3s = freudenstein(crank)
    assert np.abs(wrap(res["follower.theta"] - t4s)).max() < 1e-6
    assert np.abs(wrap(res["rod.theta"] - t3s)).max() < 1e-6


def test_torque_work_equals_kinetic_energy(run):
    model, dae, res = run
    e = energy_terms(dae, res)
    assert e["work"][-1] > 0.05  # about T0 * 8.2 rad
    assert np.abs(e["potential"]).max() == 0.0
    assert np.abs(energy_balance(dae, res)).max() < 1e-6 * e["work"][-1] * 100  # 1e-4 relative


def test_full_revolution_without_step_collapse(run):
    model, dae, res = run
    assert res["crank.theta"][-1] > 2 * math.pi
    h = np.diff(res.t)
    assert h[res.t[1:] > 0.5].min() > 1e-6  # no step-size collapse after the start
    assert res.stats["steps"] < 3000
    assert res.stats["failed_steps"] < 0.2 * res.stats["steps"]


def test_loop_closure_drift_is_small(run):
    model, dae, res = run
    drift = joint_drift(model, dae, res)
    assert set(drift) == {"O2", "A", "B", "O4"}
    assert max(d.max() for d in drift.values()) < 1e-6  # [m] at rtol 1e-8


def test_index_two():
    assert rigid_fourbar().compile().index == 2
