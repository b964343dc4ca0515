"""Failures keep their results: blow-up, NaN, too many steps, Ctrl-C,
exceptions from the model."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset import Robertson

from .problems import Blowup, Interrupting, Oscillator


def test_blowup_keeps_results_and_names_the_variable():
    streamed = []
    r = solve(Blowup(), 2.0, rtol=1e-6, atol=1e-8, on_step=lambda t, y: streamed.append(t))
    assert r.status == "failed"
    # everything up to the failure, and the failure is where b = 1/(1 - t) blows up
    assert len(r.t) > 10 and len(streamed) == len(r.t)
    assert 0.99 < r.t[-1] < 1.0
    early = r.t < 0.9
    assert np.allclose(r["blowup.b"][early], 1 / (1 - r.t[early]), rtol=1e-3)
    # the message names the variable that dominates the error estimate first
    assert r.message.split("dominant variables (weighted): ")[1].startswith("blowup.b")
    assert "t = 0.99" in r.message
    assert "h =" in r.message


def test_nan_residual_fails_with_message():
    class NaNAfter(Oscillator):
        def residual(self, t, y, yp):
            f = super().residual(t, y, yp)
            if t > 0.5:
                f[1] = np.nan
            return f

    r = solve(NaNAfter(), 2.0)
    assert r.status == "failed"
    assert r.t[-1] == pytest.approx(0.5, abs=1e-3)
    assert "osc.v" in r.message and "finite" in r.message


def test_a_jacobian_that_turns_nan_is_a_singular_matrix_and_keeps_the_results():
    """A non-finite Jacobian entry makes the iteration matrix singular (the small-system stepper
    judges the pivots on its floats): the step is cut and retried with new matrices, then the run
    fails saying so, with the solution up to there."""
    class NaNJacobianAfter(Oscillator):
        def jacobians(self, t, y, yp):
            jy, jyp = super().jacobians(t, y, yp)
            if t > 0.5:
                jy.data[:] = np.nan
            return jy, jyp

    r = solve(NaNJacobianAfter(), 2.0)
    assert r.stats["stepper"] == "specialised"
    assert r.status == "failed" and "singular" in r.message
    # (a matrix made before t = 0.5 serves a few steps past it)
    assert 0.5 < r.t[-1] < 0.6
    assert np.allclose(r["osc.x"], np.cos(r.t), atol=1e-4)


def test_too_many_steps():
    r = solve(Robertson(), 4e10, rtol=1e-6, atol=1e-10, max_steps=50)
    assert r.status == "failed"
    assert "too many steps" in r.message and "max_steps" in r.message
    assert r.stats["steps"] == 50 and len(r.t) == 51


def test_keyboard_interrupt_returns_what_was_computed():
    d = Interrupting(Oscillator(), after=200)
    r = solve(d, 100.0)
    assert r.status == "interrupted"
    assert "interrupted" in r.message
    assert len(r.t) > 20 and r.t[-1] > 0
    assert np.all(np.isfinite(r.y))
    assert np.allclose(r["osc.x"], np.cos(r.t), atol=1e-4)



def test_keyboard_interrupt_between_output_times_keeps_the_last_step():
    """With output at given times only, solve() runs many steps in one call of the stepper
    (BDF.advance); an interrupt in the middle of them still leaves the last accepted step's time and
    the counters for the results: the output points before it, and the message's time."""
    r = solve(Interrupting(Oscillator(), after=300), 100.0, t_eval=[0.0, 1.0, 2.0, 100.0])
    assert r.status == "interrupted"
    assert list(r.t) == [0.0, 1.0, 2.0]
    assert np.allclose(r["osc.x"], np.cos(r.t), atol=1e-4)
    # the same run with output at every step, one step a call, interrupted at the same residual call
    every = solve(Interrupting(Oscillator(), after=300), 100.0)
    assert every.status == "interrupted" and every.t[-1] > 5.0
    assert r.message == every.message and r.stats["steps"] == every.stats["steps"]

def test_model_exception_keeps_results():
    class Raising(Oscillator):
        def residual(self, t, y, yp):
            if t > 1.0:
                raise ZeroDivisionError("model divided by zero")
            return super().residual(t, y, yp)

    r = solve(Raising(), 3.0)
    assert r.status == "failed"
    assert "ZeroDivisionError" in r.message and "model divided by zero" in r.message
    assert r.t[-1] == pytest.approx(1.0, abs=0.1)
    assert "Traceback" in r.exception


def test_inconsistent_start_that_cannot_be_fixed():
    class Impossible(Oscillator):
        def residual(self, t, y, yp):
            f = super().residual(t, y, yp)
            f[2] = y[2] ** 2 + 1.0  # no real solution for e
            return f

        def jacobians(self, t, y, yp):
            jy, jyp = super().jacobians(t, y, yp)
            jy = jy.tolil()
            jy[2, 0] = jy[2, 1] = 0.0
            jy[2, 2] = 2 * y[2]
            return jy.tocsc(), jyp

    r = solve(Impossible(), 1.0)
    assert r.status == "failed"
    assert "initialisation" in r.message
    assert len(r.t) == 1
