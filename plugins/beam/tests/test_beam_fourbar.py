"""Seed example 2 through Link: rigid four-bar checks, the one-word switch to flexible links."""

import math

import numpy as np
import pytest

from bondflow import ModelError
from bondflow.solver import solve
from bondflow_beam import BeamElement, Link
from bondflow_beam.examples.fourbar import ELEMENTS, fourbar
from bondflow_joint import energy_balance, energy_terms, joint_drift, port_position
from bondflow_joint.examples.fourbar import freudenstein


def test_rigid_links_match_freudenstein_and_conserve_energy():
    model = fourbar(flexible=False)
    dae = model.compile()
    res = solve(dae, 8.0, rtol=1e-7, atol=1e-9)
    assert res.success, res.message
    t4, t3 = freudenstein(res["crank.body.theta"])
    assert np.abs(np.angle(np.exp(1j * (res["follower.body.theta"] - t4)))).max() < 1e-5
    W = energy_terms(dae, res)["work"]
    assert np.abs(energy_balance(dae, res)).max() < 1e-4 * W[-1]
    assert max(d.max() for d in joint_drift(model, dae, res).values()) < 1e-5


def test_one_word_switch_makes_the_paper_mesh():
    rigid, flexible = fourbar(flexible=False), fourbar(flexible=True)
    count = lambda m: sum(isinstance(c, BeamElement) for _, c in m.walk())  # noqa: E731
    assert count(rigid) == 0
    assert count(flexible) == sum(ELEMENTS.values()) == 11
    dae = flexible.compile()
    assert dae.index == 2
    # the flexible links start where the rigid ones are: joint B at the same place
    res = solve(dae, 1e-3, rtol=1e-6, atol=1e-8, t_eval=[0.0, 1e-3])
    xb, yb = port_position(dae, res, flexible["rod"].b)
    assert math.hypot(xb[0] - 0.9374985985107749, yb[0] - 0.5158447607513744) < 1e-9


def test_link_errors_are_named():
    with pytest.raises(ModelError, match="needs A, I"):
        Link(p=(0, 0), q=(1, 0), m=1.0, effects=["flexible"])
    with pytest.raises(ModelError, match="coincide"):
        Link(p=(0, 0), q=(0, 0), m=1.0)
    with pytest.raises(ModelError, match="only the effects"):
        Link(p=(0, 0), q=(1, 0), m=1.0, effects=["damping"])


@pytest.mark.slow
def test_flexible_tends_to_rigid_as_E_grows():
    # without the cross-section rotary inertia (rho I L, 3 % of the crank's J) the rigid mechanism is
    # the flexible one's limit: joint B's distance from its rigid place at t = 3 s falls like 1/E
    # (measured: 1.29e-5 m at the paper's E, 5.0e-7 m at 10 E)
    rigid = fourbar(flexible=False)
    rdae = rigid.compile()
    rres = solve(rdae, 3.0, rtol=1e-9, atol=1e-11, t_eval=[3.0])
    xr, yr = (v[-1] for v in port_position(rdae, rres, rigid["rod"].b))
    gaps = []
    for scale in (1.0, 10.0):
        m = fourbar(flexible=True, E_scale=scale, beam_effects=("geometric_stiffening",))
        dae = m.compile()
        res = solve(dae, 3.0, rtol=1e-7, atol=1e-9, max_steps=30_000, t_eval=[3.0])
        assert res.success, res.message
        xb, yb = (v[-1] for v in port_position(dae, res, m["rod"].b))
        gaps.append(math.hypot(xb - xr, yb - yr))
    assert 1e-6 < gaps[0] < 1e-4  # [m]: the paper's links do bend, a little
    assert gaps[1] < 0.1 * gaps[0]


@pytest.mark.slow
def test_flexible_fourbar_runs_a_full_crank_revolution():
    # the paper mesh (crank 1, rod 6, follower 4 elements; the rod's E is 1e7 Pa), from rest under the
    # torque law until the crank has turned once: no collapse of the step, work = energy, loops closed
    m = fourbar(flexible=True)
    dae = m.compile()
    res = solve(dae, 11.0, rtol=1e-6, atol=1e-8, max_steps=60_000)
    assert res.success, res.message
    turned = res["crank.beam.e1.a1"] - res["crank.beam.e1.a1"][0]
    assert turned[-1] > 2 * math.pi
    h = np.diff(res.t)
    assert h[res.t[1:] > 0.1].min() > 1e-5  # [s]
    W = energy_terms(dae, res)["work"]
    assert np.abs(energy_balance(dae, res)).max() < 1e-4 * W[-1]
    assert max(d.max() for d in joint_drift(m, dae, res).values()) < 1e-5  # [m]
