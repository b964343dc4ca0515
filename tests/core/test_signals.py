"""Signal blocks drive models; their corners and jumps are located as events."""

import numpy as np
import pytest

from bondflow import Model
from bondflow.elements import C, MSE, R
from bondflow.signals import Ramp, Step
from bondflow.solver import solve


def stepped_rc() -> Model:
    from bondflow import One

    m = Model("rc")
    j = m.add("j", One(domain="electrical"))
    m.add("src", MSE())
    m.add("drive", Step(height=2.0, t0=0.3))
    m.add("r", R(R=1.0))
    m.add("c", C(C=0.5))
    m.connect(m.drive.y, m.src.u)
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    return m


def test_step_is_located_and_the_rc_charges_after_it():
    res = solve(stepped_rc().compile(), 2.0, rtol=1e-9, atol=1e-12)
    assert res.status == "success", res.message
    assert len(res.events) == 1 and res.events[0].t == pytest.approx(0.3, abs=1e-10)
    tau = 0.5
    v = np.where(res.t < 0.3, 0.0, 2.0 * (1 - np.exp(-(res.t - 0.3) / tau)))
    assert np.abs(res["c.port.e"] - v).max() < 1e-6


def test_solving_the_same_model_again_gives_the_same_run():
    """The step's mode is on when the first run ends; the second run starts off again, as the
    model does (the solver puts the modes back as they were before a run)."""
    dae = stepped_rc().compile()
    first, second = (solve(dae, 2.0, rtol=1e-9, atol=1e-12) for _ in range(2))
    assert len(second.events) == 1 and second.events[0].t == pytest.approx(0.3, abs=1e-10)
    # (the same model and code run again: identical, unless the first run had left a mode set)
    assert second.stats["steps"] == first.stats["steps"]
    np.testing.assert_array_equal(second.y, first.y)


def test_ramp_corner_is_an_event():
    from bondflow import One

    m = Model("rl")
    j = m.add("j", One(domain="electrical"))
    m.add("src", MSE())
    m.add("drive", Ramp(slope=3.0, t0=0.5))
    m.add("r", R(R=2.0))
    m.connect(m.drive.y, m.src.u)
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.add("c", C(C=1.0))
    m.connect(j, m.c.port)
    res = solve(m.compile(), 1.5, rtol=1e-9, atol=1e-12)
    assert [round(e.t, 9) for e in res.events] == [0.5]
    # after the corner: v' = (3 (t - t0) - v) / (R C), v(t0) = 0  ->  v = 3 (s - RC (1 - e^{-s/RC})), s = t - t0
    s = np.clip(res.t - 0.5, 0, None)
    v = 3.0 * (s - 2.0 * (1 - np.exp(-s / 2.0)))
    assert np.abs(res["c.port.e"] - v).max() < 1e-6


def test_step_at_or_before_the_start_is_on_from_the_start():
    from bondflow import One

    m = Model("r")
    j = m.add("j", One(domain="electrical"))
    m.add("src", MSE())
    m.add("drive", Step(height=1.5, t0="0 s"))
    m.add("r", R(R=3.0))
    m.connect(m.drive.y, m.src.u)
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    res = solve(m.compile(), 1.0)
    assert res.events == [] and np.allclose(res["r.port.f"], 0.5, rtol=1e-12)
