"""The integrator object: a run step by step equals run(), results mid-run, options refused with a
message that names them, and what a run that is stopped by its step count says."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.solver import Integrator, solve
from bondflow.solver.output import EVERY_STEP_START
from bondflow_testset import Robertson

from .problems import Oscillator


def test_a_run_step_by_step_is_the_run():
    whole = solve(Oscillator(w=2.0), 5.0, rtol=1e-7, atol=1e-9)
    run = Integrator(Oscillator(w=2.0), 5.0, rtol=1e-7, atol=1e-9)
    count = 0
    while run.step():
        count += 1
        if count == 10:
            # mid-run, what has been computed so far: the start (the first call) and 9 steps
            part = run.results()
            assert part.status == "running" and part.stats["steps"] == 9 and len(part.t) == 10
            assert part.t[-1] == run.t
    res = run.results()
    assert res.success and whole.success
    assert res.stats["steps"] == whole.stats["steps"] and count == whole.stats["steps"] + 1
    # (the same code on the same numbers: one run in pieces, one in one call)
    np.testing.assert_allclose(res.y, whole.y, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(res.y[-1], Oscillator(w=2.0).exact(5.0), rtol=1e-5, atol=1e-6)
    assert not run.step()  # (ended)


def test_the_output_buffer_starts_small():
    run = Integrator(Oscillator(), 1.0, t_eval=[1.0])
    assert len(run.out.t) == 2
    assert len(Integrator(Oscillator(), 1.0).out.t) == EVERY_STEP_START
    assert run.run().success


@pytest.mark.parametrize("options, message", [
    ({"rtol": -1.0}, "rtol must be finite and >= 0"),
    ({"atol": float("nan")}, "atol must be finite"),
    ({"rtol": 0.0, "atol": 0.0}, "rtol and atol are both 0"),
    ({"rtol": [1e-6, 1e-6]}, "rtol must be a scalar or an array of shape"),
    ({"max_step": 0.0}, "max_step must be > 0"),
    ({"max_order": 6}, "max_order must be an integer in 1..5"),
    ({"max_steps": 0}, "max_steps must be an integer >= 1"),
    ({"t_eval": [0.5, 0.2]}, "t_eval must be ascending"),
    ({"t_eval": [0.5, 3.0]}, "t_eval must lie within"),
    ({"index2": "drop"}, "index2 must be"),
    ({"linear_solver": "lapack"}, "linear_solver must be"),
    ({"error_filter": "yes"}, "error_filter must be"),
    ({"h0": float("inf")}, "h0 must be"),
])
def test_options_it_cannot_use_are_refused_naming_them(options, message):
    with pytest.raises(ValueError, match=message):
        solve(Oscillator(), 1.0, **options)


@pytest.mark.parametrize("t_end, error, message", [
    ("1 s", TypeError, "t_end must be a number of seconds"),
    (float("inf"), ValueError, "t_end must be finite"),
    (float("nan"), ValueError, "t_end must be finite"),
    (0.0, ValueError, "must be greater than the DAE's t0"),
])
def test_an_end_time_it_cannot_reach_is_refused(t_end, error, message):
    with pytest.raises(error, match=message):
        solve(Oscillator(), t_end)


def test_too_many_steps_names_the_variables_that_hold_the_step():
    r = solve(Robertson(), 4e10, rtol=1e-8, atol=1e-10, max_steps=50)
    assert r.status == "failed" and r.message.startswith("too many steps: 50 steps reached")
    assert "the step is held by the local error of" in r.message
    held = r.message.split("local error of ")[1].split(";")[0]
    assert any(name in held for name in Robertson().names)
    assert len(r.t) == 51  # (every step kept)


def test_results_are_indexed_by_name_and_say_so_otherwise():
    r = solve(Oscillator(), 1.0)
    assert r["osc.x"].shape == r.t.shape
    with pytest.raises(TypeError, match="indexed by a variable's name"):
        r[3]
