"""The batched stepper: M members of a compiled model in one run with the rules of bdf.py (not a copy),
each member within the tolerance of its own run, the step fitting every member, failures taken out."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes
from bondflow.compile.batch import StackedMembers
from bondflow.solver import bdf, solve
from bondflow.solver.batch import BatchBDF, BatchVectors, batchable, consistent_batch, solve_batch
from bondflow.solver.initial import consistent_values
from bondflow.solver.vectors import ArrayVectors
from tests.core.compile.test_error_test import _circuit

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "examples" / "dc_motor.toml"


@pytest.fixture(scope="module")
def motor():
    scene = scenes.load(MOTOR)
    dae = scene.compile()
    settings = scene.settings()
    return dae, settings


def _stack(dae, values):
    P = []
    for r, L in values:
        dae.set_param("Ra.R", r)
        dae.set_param("La.I", L)
        P.append([g.P.copy() for g in dae.groups])
    dae.set_param("Ra.R", 1.0)
    dae.set_param("La.I", 0.01)
    return StackedMembers(dae, P)


def test_the_batch_runs_the_rules_of_bdf_py_on_its_own_vectors():
    # one text of the rules: every block is BDF's own function, every vector operation is the batch's
    for name in bdf.BLOCKS + ("_steps",):
        assert getattr(BatchBDF, name) is getattr(bdf.BDF, name)
    ops = [n for n in vars(ArrayVectors) if n.startswith("_v_")]
    assert ops and all(n in vars(BatchVectors) for n in ops)
    assert "_attempt" not in inspect.getsource(BatchVectors)


def test_stacked_residual_and_matrices_equal_each_members_own(motor):
    dae, _ = motor
    values = [(0.5, 0.01), (1.0, 0.02), (2.0, 0.005)]
    b = _stack(dae, values)
    rng = np.random.default_rng(1)
    Y, Yp = rng.normal(size=(3, dae.n)), rng.normal(size=(3, dae.n))
    F = b.residual(0.3, Y, Yp)
    A = b.iteration_matrices(0.3, Y, Yp, 123.0)
    for m, (r, L) in enumerate(values):
        dae.set_param("Ra.R", r)
        dae.set_param("La.I", L)
        np.testing.assert_allclose(F[m], dae.residual(0.3, Y[m], Yp[m]), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(A[m], dae.jacobian(0.3, Y[m], Yp[m], 123.0).toarray(), rtol=1e-14, atol=1e-14)
    dae.set_param("Ra.R", 1.0)
    dae.set_param("La.I", 0.01)


def test_batched_members_equal_separate_runs_within_tolerance(motor):
    dae, st = motor
    kw = dict(st)
    t_end = kw.pop("t_end")
    values = [(r, L) for r in (0.5, 1.0, 2.0, 4.0) for L in (0.005, 0.02)]
    b = _stack(dae, values)
    rtol, atol = np.full(dae.n, kw["rtol"]), np.full(dae.n, kw["atol"])
    Y0, Yp0, ok = consistent_batch(b, 0.0, np.tile(dae.y0, (len(values), 1)), np.tile(dae.yp0, (len(values), 1)),
                                   rtol, atol)
    assert ok.all()
    w = dae.lookup("J.port.f")[0]
    res = solve_batch(b, t_end, Y0, Yp0, t_eval=kw["t_eval"], rtol=kw["rtol"], atol=kw["atol"], keep=[w])
    assert res.status == ["success"] * len(values) and res.stats["stepper"] == "batch"
    steps = []
    for m, (r, L) in enumerate(values):
        dae.set_param("Ra.R", r)
        dae.set_param("La.I", L)
        y0, yp0, _ = consistent_values(dae, 0.0, dae.y0, dae.yp0, rtol, atol)
        np.testing.assert_allclose(Y0[m], y0, rtol=1e-12, atol=1e-12)
        own = solve(dae, t_end, **kw)
        steps.append(own.stats["steps"])
        # both within the tolerance of the true solution; 1e-6 relative here (rtol 1e-6 over ~300 steps)
        np.testing.assert_allclose(res.y[:, m, 0], own["J.port.f"], rtol=2e-5, atol=1e-3)
    # the shared steps fit every member: at least as many as the most demanding member needs, and fewer than
    # twice that (members with time constants 8x apart need their small steps at different times: 457 here)
    assert max(steps) * 0.8 <= res.stats["steps"] <= max(steps) * 2.0
    dae.set_param("Ra.R", 1.0)
    dae.set_param("La.I", 0.01)


def test_the_error_test_is_each_members_own_not_an_average():
    """Two decoupled members, one 1000 times faster: the batch's steps follow the fast one's, and the slow one's
    error stays within its tolerance (a norm over all members together would let the fast one's error be
    diluted by the slow one's zeros)."""
    scene = scenes.loads("""
[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
j = { type = "One" }
r = { type = "R", R = "1 kohm" }
c = { type = "C", C = "1 uF" }
[connections]
bonds = ["src.port -> j", "j -> r.port", "j -> c.port"]
[simulation]
t_end = "5 ms"
points = 11
""")
    dae = scene.compile()
    P = []
    for R in (1e3, 1.0):
        dae.set_param("r.R", R)
        P.append([g.P.copy() for g in dae.groups])
    b = StackedMembers(dae, P)
    rtol, atol = np.full(dae.n, 1e-6), np.full(dae.n, 1e-12)
    Y0, Yp0, ok = consistent_batch(b, 0.0, np.tile(dae.y0, (2, 1)), np.tile(dae.yp0, (2, 1)), rtol, atol)
    q = dae.lookup("c.q")[0]
    t = np.linspace(0, 5e-3, 11)
    res = solve_batch(b, 5e-3, Y0, Yp0, t_eval=t, rtol=1e-6, atol=1e-12, keep=[q])
    for m, R in enumerate((1e3, 1.0)):
        exact = 1e-6 * (1 - np.exp(-t / (R * 1e-6)))
        assert np.max(np.abs(res.y[:, m, 0] - exact)) < 2e-4 * 1e-6, m
    dae.set_param("r.R", 1.0)
    alone = solve(dae, 5e-3, rtol=1e-6, atol=1e-12, t_eval=t)
    assert res.stats["steps"] >= 0.8 * alone.stats["steps"]


def test_a_member_that_stops_the_shared_step_is_taken_out_and_the_others_go_on(motor):
    dae, st = motor
    kw = dict(st)
    t_end = kw.pop("t_end")
    b = _stack(dae, [(1.0, 0.01), (1.5, 0.01), (2.0, 0.01)])
    rtol, atol = np.full(dae.n, kw["rtol"]), np.full(dae.n, kw["atol"])
    Y0, Yp0, _ = consistent_batch(b, 0.0, np.tile(dae.y0, (3, 1)), np.tile(dae.yp0, (3, 1)), rtol, atol)
    # member 1's current starts as NaN: its residual is not finite at the first step
    i = dae.lookup("La.p")[0]
    Y0[1, i] = np.nan
    res = solve_batch(b, t_end, Y0, Yp0, t_eval=kw["t_eval"], rtol=kw["rtol"], atol=kw["atol"])
    assert res.ejected == [1]
    assert res.status[0] == res.status[2] == "success" and res.status[1] == "failed"
    assert "of the batch" in res.message[1] and "La.p" in res.message[1]


def test_batchable_says_why_not():
    from types import SimpleNamespace

    motor = scenes.load(MOTOR).compile()
    assert batchable(motor) == ""
    assert "event" in batchable(SimpleNamespace(n_events=2, n=3))
    assert "above the dense LU" in batchable(SimpleNamespace(n_events=0, n=151))
    assert "filtered error" in batchable(SimpleNamespace(n_events=0, n=3, error_filter=True))
    reduced = scenes.load(MOTOR).compile(eliminate=True)
    assert hasattr(reduced, "full") and "without elimination" in batchable(reduced)
    # (a compiled model with events: tests/integration/test_sweeps_plugins.py)


def test_an_index_2_model_batches_with_each_member_initialised_alone():
    """Two capacitors on one node (dependent storages: index 2): the batch starts from each member's own
    consistent values (the batched start is index 1 only) and agrees with runs one by one."""
    scene = scenes.loads("""
[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
loop = { type = "One" }
r = { type = "R", R = "1 kohm" }
node = { type = "Zero" }
c1 = { type = "C", C = "1 uF" }
c2 = { type = "C", C = "2 uF" }
[connections]
bonds = ["src.port -> loop", "loop -> r.port", "loop -> node", "node -> c1.port", "node -> c2.port"]
[simulation]
t_end = "10 ms"
points = 11
[outputs]
record = ["c1.q", "c2.q"]
""")
    assert scene.compile().index == 2
    kw = dict(executor="serial", summary=["final(c1.q)", "peak(r.port.f)"])
    batched = scene.sweep({"r.R": "1 kohm .. 2 kohm, 6"}, batch="on", **kw)
    alone = scene.sweep({"r.R": "1 kohm .. 2 kohm, 6"}, batch="off", **kw)
    assert set(batched.stepper) == {"batch"} and batched.counts == {"success": 6}
    np.testing.assert_allclose(batched.summary, alone.summary, rtol=1e-5)
    R = np.linspace(1e3, 2e3, 6)
    np.testing.assert_allclose(batched["final(c1.q)"], 1e-6 * (1 - np.exp(-10e-3 / (R * 3e-6))), rtol=1e-4)


def test_a_batch_leaves_the_unknowns_its_model_leaves_out_of_the_error_test():
    """A model whose mask (``error_test``) leaves out a derived quantity: the batch's error weights are 0
    there and its members match their separate runs, which leave it out too."""
    dae = _circuit(inductors=1).compile()  # (one inductor: index 1, as consistent_batch needs)
    assert dae.error_test is not None and not dae.error_test.all()
    values = [1.0, 2.0]
    P = []
    for L in values:
        dae.set_param("l0.L", L)
        P.append([g.P.copy() for g in dae.groups])
    dae.set_param("l0.L", 1.0)
    b = StackedMembers(dae, P)
    assert b.error_test is dae.error_test
    s = BatchBDF(b, 0.0, np.tile(dae.y0, (2, 1)), np.tile(dae.yp0, (2, 1)), 1.0, rtol=1e-6, atol=1e-8)
    assert s._masked and np.all(s._iw_err_cur[:, ~dae.error_test] == 0.0)
    rtol, atol = np.full(dae.n, 1e-6), np.full(dae.n, 1e-8)
    Y0, Yp0, ok = consistent_batch(b, 0.0, np.tile(dae.y0, (2, 1)), np.tile(dae.yp0, (2, 1)), rtol, atol)
    i = dae.lookup("l0.i")[0]
    res = solve_batch(b, 5.0, Y0, Yp0, t_eval=[5.0], rtol=1e-6, atol=1e-8, keep=[i])
    assert res.status == ["success", "success"]
    for m, L in enumerate(values):
        dae.set_param("l0.L", L)
        own = solve(dae, 5.0, rtol=1e-6, atol=1e-8, t_eval=[5.0])
        np.testing.assert_allclose(res.y[-1, m, 0], own["l0.i"][-1], rtol=1e-4)
    dae.set_param("l0.L", 1.0)
