"""Output: t_eval, dense output, callbacks, lookup by name and units, stats,
and dense against sparse LU."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset import Robertson
from bondflow_testset.rc_ladder import RCLadder

from .problems import Oscillator


def test_t_eval_and_names_and_units():
    d = Oscillator(w=1.0)
    te = np.linspace(0, 5, 11)
    r = solve(d, 5.0, rtol=1e-9, atol=1e-9, t_eval=te)
    assert np.array_equal(r.t, te)
    assert np.max(np.abs(r.y - d.exact(te))) < 1e-6
    assert np.array_equal(r["osc.x"], r.y[:, 0])
    assert r.unit("osc.v") == "m/s"
    assert r.derivative("osc.x") == pytest.approx(r["osc.v"], abs=1e-6)
    with pytest.raises(KeyError, match="no variable named 'osc.q'"):
        r["osc.q"]


def test_every_step_output_progress_and_on_step():
    seen, prog = [], []
    r = solve(Oscillator(), 3.0, on_step=lambda t, y: seen.append((t, y[0])),
              progress=lambda t, f: prog.append(f))
    assert len(seen) == len(r.t) == r.stats["steps"] + 1
    assert [s[0] for s in seen] == r.t.tolist()
    assert np.all(np.diff(prog) >= 0) and prog[-1] == pytest.approx(1.0)
    for key in ("steps", "failed_steps", "error_test_failures", "convergence_failures", "nre", "nje", "nlu",
                "newton_iters", "events"):
        assert key in r.stats
    assert r.stats["nre"] >= r.stats["steps"] and r.stats["nlu"] >= 1


def test_dense_output_sol():
    d = Oscillator(w=1.0)
    r = solve(d, 4.0, rtol=1e-9, atol=1e-9, dense_output=True)
    ts = np.linspace(0, 4, 57)
    assert np.max(np.abs(r.sol(ts) - d.exact(ts))) < 1e-6
    assert r.sol(2.0) == pytest.approx(d.exact(2.0), abs=1e-6)


def test_max_step_is_honoured():
    r = solve(Oscillator(), 2.0, max_step=0.01)
    assert np.max(np.diff(r.t)) <= 0.01 * (1 + 1e-12)


def test_dense_and_sparse_lu_agree():
    a = solve(Robertson(), 4e10, rtol=1e-6, atol=1e-6 * np.array([1e-4, 1e-10, 1e-4]), linear_solver="dense")
    b = solve(Robertson(), 4e10, rtol=1e-6, atol=1e-6 * np.array([1e-4, 1e-10, 1e-4]), linear_solver="sparse")
    assert a.stats["linear_solver"] == "dense" and b.stats["linear_solver"] == "sparse"
    assert a.stats["steps"] == pytest.approx(b.stats["steps"], rel=0.02)
    # Robertson amplifies roundoff: the two runs agree to the accuracy they have
    assert np.max(np.abs(a.y[-1] - b.y[-1]) / np.abs(a.y[-1])) < 1e-2
    # a well-conditioned problem agrees to roundoff
    c = solve(RCLadder(N=30), 10.0, rtol=1e-8, atol=1e-10, linear_solver="dense")
    e = solve(RCLadder(N=30), 10.0, rtol=1e-8, atol=1e-10, linear_solver="sparse")
    assert c.stats["steps"] == e.stats["steps"]
    assert np.max(np.abs(c.y - e.y)) < 1e-10


def test_auto_picks_sparse_for_large_systems():
    d = RCLadder(N=200)
    r = solve(d, 10.0, rtol=1e-6, atol=1e-8)
    assert r.success, r.message
    assert r.stats["linear_solver"] == "sparse"
    small = solve(RCLadder(N=10), 10.0, rtol=1e-6, atol=1e-8)
    assert small.stats["linear_solver"] == "dense"
    ref = RCLadder(N=10).reference
    assert np.max(np.abs(small.y[-1, ref.indices] - ref.y)) < 1e-4


@pytest.mark.parametrize("stepper", ["numpy", "specialised"])
def test_dense_output_at_few_times_equals_that_at_many(stepper):
    """A few output times take the interpolant's coefficients on floats, many on arrays: the same
    operations, so the same bits; and the interpolant passes through the step's end point."""
    from bondflow.solver import bdf
    from bondflow.solver.specialise import specialised_stepper
    from bondflow.solver.vectors import INTERPOLATE_FLOATS_MAX

    dae = Oscillator()
    cls = bdf.BDF if stepper == "numpy" else specialised_stepper(dae.n)
    s = cls(dae, 0.0, dae.y0, dae.yp0, 10.0, rtol=1e-8, atol=1e-10)
    while s.kold < 3:
        assert s.step() == bdf.OK and s.nst < 200
    many = np.linspace(s.t - s.h_used, s.t, 4 * INTERPOLATE_FLOATS_MAX)
    few = many[[0, 5, 17, -1]]
    y_many, yp_many = s.interpolate(many)
    y_few, yp_few = s.interpolate(few)
    np.testing.assert_array_equal(y_few, y_many[[0, 5, 17, -1]])
    np.testing.assert_array_equal(yp_few, yp_many[[0, 5, 17, -1]])
    assert y_few[-1] == pytest.approx(s.y, rel=1e-13, abs=1e-15)
