"""Stop times: the solver hits each exactly, never steps across one, and starts again at order 1 there
(as IDA's stop time and DASSL's TSTOP), from the run's ``tstops`` and from the DAE's own
``stop_times``."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import DIFFERENTIAL, DAEBase
from bondflow.solver import Integrator, solve


class Corner(DAEBase):
    """x' = u(t) with u a triangle: u = t up to t = 1, then 2 - t. Exact: x = t^2/2, then
    1/2 + 2 (t - 1) - (t^2 - 1)/2; x(2) = 1."""

    n = 1
    names = ["x"]
    units = ["m"]
    kinds = np.array([DIFFERENTIAL], dtype=np.int8)
    eq_kinds = kinds
    t0 = 0.0
    y0 = np.array([0.0])
    yp0 = np.array([0.0])
    corners: list[float] = []

    def residual(self, t, y, yp):
        return np.array([yp[0] - (t if t < 1.0 else 2.0 - t)])

    def jacobians(self, t, y, yp):
        return sp.csc_matrix(np.zeros((1, 1))), sp.csc_matrix(np.ones((1, 1)))


class CornerWithStops(Corner):
    def stop_times(self, t0, t_end):
        return [1.0, 5.0]  # (5 s lies beyond t_end: ignored)


def test_a_stop_time_is_hit_exactly_and_the_corner_is_not_stepped_across():
    free = solve(Corner(), 2.0, rtol=1e-8, atol=1e-10)
    stopped = solve(Corner(), 2.0, rtol=1e-8, atol=1e-10, tstops=[1.0])
    assert free.success and stopped.success
    assert 1.0 in stopped.t.tolist() and 1.0 not in free.t.tolist()
    assert stopped.stats["stops"] == 1 and free.stats["stops"] == 0
    # piecewise quadratic, which BDF of order >= 2 integrates exactly: what errs is the order-1 start
    # of each piece, and, without the stop, the step across the corner (1.2e-8 against 1.6e-10)
    assert abs(stopped.y[-1, 0] - 1.0) < 1e-9
    assert abs(free.y[-1, 0] - 1.0) > 10 * abs(stopped.y[-1, 0] - 1.0)
    assert stopped.stats["steps"] < free.stats["steps"]
    # at the corner: x = 1/2
    i = stopped.t.tolist().index(1.0)
    assert stopped.y[i, 0] == pytest.approx(0.5, abs=1e-9)


def test_the_daes_own_stop_times_join_the_runs():
    r = solve(CornerWithStops(), 2.0, rtol=1e-8, atol=1e-10)
    assert r.success and r.stats["stops"] == 1 and abs(r.y[-1, 0] - 1.0) < 1e-9


def test_stop_times_with_output_times_and_with_a_step_by_step_run():
    te = np.linspace(0.0, 2.0, 9)
    r = solve(Corner(), 2.0, rtol=1e-8, atol=1e-10, tstops=[0.3, 1.0, 1.7], t_eval=te)
    assert r.success and r.stats["stops"] == 3
    np.testing.assert_allclose(r.t, te, rtol=0, atol=0)  # (the times asked for, as given)
    exact = np.where(te < 1.0, te ** 2 / 2, 0.5 + 2 * (te - 1) - (te ** 2 - 1) / 2)
    np.testing.assert_allclose(r.y[:, 0], exact, rtol=1e-8, atol=1e-10)
    run = Integrator(Corner(), 2.0, rtol=1e-8, atol=1e-10, tstops=[1.0])
    ts = []
    while run.step():
        ts.append(run.t)
    assert 1.0 in ts and run.results().success


@pytest.mark.parametrize("bad, error", [([3.0], ValueError), ([float("nan")], ValueError), ("1 s", TypeError)])
def test_stop_times_outside_the_run_or_not_numbers_are_refused(bad, error):
    with pytest.raises(error, match="tstops"):
        solve(Corner(), 2.0, tstops=bad)
