"""An exception raised by a model inside a step shows, in every frame of its traceback, a file and a
source line: the stepper specialised to small systems is a real file, not text run by exec. And the
run that it ends keeps what was computed up to the last accepted step."""

from __future__ import annotations

import os
import traceback

import pytest

from bondflow.solver import solve

from .problems import Oscillator


class LawFails(RuntimeError):
    pass


class Fragile(Oscillator):
    """The oscillator whose residual raises once x has fallen below a threshold (after ~40 steps)."""

    def residual(self, t, y, yp):
        if y[0] < 0.9:
            raise LawFails(f"the law is not defined at x = {y[0]:.3f}")
        return super().residual(t, y, yp)


def _frames_of(exc_text_or_exc):
    return traceback.extract_tb(exc_text_or_exc.__traceback__)


@pytest.mark.parametrize("linear_solver", ["auto", "sparse"])  # (the specialised stepper, the numpy one)
def test_every_frame_of_a_failing_step_names_a_file_and_a_source_line(linear_solver):
    r = solve(Fragile(), 10.0, rtol=1e-8, atol=1e-10, linear_solver=linear_solver)
    assert r.status == "failed" and "LawFails raised: the law is not defined" in r.message
    assert r.stats["steps"] >= 40 and r.stats["stepper"] == ("specialised" if linear_solver == "auto" else "numpy")
    assert r.y[-1, 0] >= 0.9 and len(r.t) == r.stats["steps"] + 1  # (the accepted steps, kept)
    # run the same failing step again outside the driver, to hold the exception itself
    from bondflow.solver import Integrator

    run = Integrator(Fragile(), 10.0, rtol=1e-8, atol=1e-10, linear_solver=linear_solver)
    with pytest.raises(LawFails) as info:
        while run.step():
            pass
    frames = traceback.extract_tb(info.value.__traceback__)
    assert any("bdf_stepper_n3" in f.filename for f in frames) == (linear_solver == "auto")
    for f in frames:
        assert os.path.isfile(f.filename), f.filename
        assert f.line, (f.filename, f.lineno)
    # the stepper's state is that of the last accepted step (the finally of the specialised stepper)
    assert run.results().stats["steps"] == r.stats["steps"]
    assert run.stepper.t == pytest.approx(r.t[-1], rel=1e-12)  # (the same run again)
