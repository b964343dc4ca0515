"""Events at one instant, on hand-written DAEs: a directed function at zero at the start
(or after an action) that moves to its firing side fires at once; functions that reach
zero in the same step as a located root, within rtol of their size, fire with it; an
action that changes nothing for a function merely sitting at zero is not an event."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL, DAEBase, EventAction
from bondflow.solver import solve


class Switched(DAEBase):
    """x' = z, z = current(t, m) (algebraic); modes m (k,) changed by ``act(which, m)`` at events
    of the functions ``funcs(t, x, z, m)`` (n_events,) with ``dirs``."""

    def __init__(self, current: Callable, funcs: Callable, dirs: list[int], act: Callable, m0: list[float],
                 with_modes: bool = True) -> None:
        self.n = 2
        self.names = ["x", "z"]
        self.units = ["", ""]
        self.kinds = np.array([DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
        self.eq_kinds = self.kinds.copy()
        self.t0 = 0.0
        self.m = np.array(m0, dtype=float)
        self.current, self.funcs, self.act = current, funcs, act
        self.y0 = np.array([0.0, current(0.0, self.m)])
        self.yp0 = np.array([self.y0[1], 0.0])
        self.n_events = len(dirs)
        self.event_directions = np.array(dirs, dtype=np.int8)
        self.with_modes = with_modes
        self.calls = 0

    def residual(self, t, y, yp):
        return np.array([yp[0] - y[1], y[1] - self.current(t, self.m)])

    def jacobians(self, t, y, yp):
        return sp.csc_matrix(np.array([[0.0, -1.0], [0.0, 1.0]])), sp.csc_matrix(np.array([[1.0, 0.0], [0.0, 0.0]]))

    def events(self, t, y, yp):
        return np.asarray(self.funcs(t, y[0], y[1], self.m), dtype=float)

    def on_event(self, t, y, yp, fired):
        self.calls += 1
        for w in np.flatnonzero(fired):
            self.act(int(w), self.m)
        return EventAction()

    def mode_state(self):
        return self.m.copy() if self.with_modes else None

    def set_mode_state(self, state):
        if state is not None:
            self.m[:] = state


W = 2 * np.pi


def diode(sign: float) -> Switched:
    """An ideal diode fed by v = sign sin(2 pi t) into a short: i = m v; off -> on when v rises
    through 0, on -> off when i falls through 0; x = charge."""
    return Switched(current=lambda t, m: m[0] * sign * np.sin(W * t),
                    funcs=lambda t, x, z, m: [(1 - m[0]) * sign * np.sin(W * t) - m[0], m[0] * z + (1 - m[0])],
                    dirs=[1, -1], act=lambda w, m: m.__setitem__(0, 1.0 if w == 0 else 0.0), m0=[0.0])


def test_function_at_zero_at_the_start_moving_to_its_firing_side_fires_at_once():
    """v = sin(2 pi t) from v(0) = 0 exactly: on at t = 0, off at 0.5 (i falls through 0), on at 1;
    the charge over the first half wave is the integral of sin, 1 / pi (to 1e-8 relative)."""
    res = solve(diode(+1.0), 1.2, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, 1.2, 13))
    assert res.status == "success", res.message
    assert [e.t for e in res.events][0] == 0.0 and res.events[0].which == [0]
    np.testing.assert_allclose([e.t for e in res.events], [0.0, 0.5, 1.0], rtol=0, atol=1e-9)
    assert [e.which for e in res.events] == [[0], [1], [0]]
    assert res["x"][5] == pytest.approx(1 / np.pi, rel=1e-8)  # t = 0.5
    assert res["x"][10] == pytest.approx(1 / np.pi, rel=1e-8)  # t = 1.0: off in between


def test_function_at_zero_at_the_start_moving_away_from_its_firing_side_waits():
    """v = -sin(2 pi t): v starts at 0 but falls, so the diode stays off until v rises through 0
    at t = 0.5; then the charge gains 1 / pi by t = 1."""
    res = solve(diode(-1.0), 1.2, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, 1.2, 13))
    assert res.status == "success", res.message
    np.testing.assert_allclose([e.t for e in res.events], [0.5, 1.0], rtol=0, atol=1e-9)
    assert abs(res["x"][5]) < 1e-12
    assert res["x"][10] == pytest.approx(1 / np.pi, rel=1e-8)


def test_undirected_function_at_zero_at_the_start_does_not_fire():
    """Direction 0: the side it came from is unknown, so a zero at the start is no event."""
    dae = Switched(current=lambda t, m: 0.0, funcs=lambda t, x, z, m: [np.sin(W * t)], dirs=[0],
                   act=lambda w, m: m.__setitem__(0, m[0] + 1), m0=[0.0])
    res = solve(dae, 0.75, rtol=1e-8, atol=1e-10)
    assert [round(e.t, 9) for e in res.events] == [0.5]


def test_roots_apart_by_less_than_rtol_of_the_step_fire_together():
    """g0 = cos(t), g1 = cos(t) + 1e-10 (root 1e-10 s later) and g2 = cos(t) + 1e-3 (1e-3 s
    later), all falling: g0 and g1 are one event at pi/2 (to 1e-9 s), g2 its own."""
    dae = Switched(current=lambda t, m: 0.0,
                   funcs=lambda t, x, z, m: [np.cos(t), np.cos(t) + 1e-10, np.cos(t) + 1e-3],
                   dirs=[-1, -1, -1], act=lambda w, m: m.__setitem__(w, 1.0), m0=[0.0, 0.0, 0.0])
    res = solve(dae, 2.0, rtol=1e-6, atol=1e-8)
    assert res.status == "success", res.message
    assert [e.which for e in res.events] == [[0, 1], [2]]
    assert res.events[0].t == pytest.approx(np.pi / 2, abs=1e-9)
    assert res.events[1].t == pytest.approx(np.arcsin(1e-3) + np.pi / 2, abs=1e-9)


def test_function_brought_to_zero_by_an_action_and_departing_fires_in_the_cascade():
    """x' = m0, x = 0 until the time event at t = 0.5 switches m0 to 1: x then sits at 0 and
    rises, so the function x (rising) fires at the same instant (its mode m1 -> 1); before, x
    sat at zero without moving, which is no event. Then x = t - 0.5."""
    dae = Switched(current=lambda t, m: m[0], funcs=lambda t, x, z, m: [t - 0.5, (1 - m[1]) * x - m[1]],
                   dirs=[1, 1], act=lambda w, m: m.__setitem__(w, 1.0), m0=[0.0, 0.0])
    res = solve(dae, 1.0, rtol=1e-8, atol=1e-10, t_eval=[0.25, 1.0])
    assert res.status == "success", res.message
    assert [(round(e.t, 12), e.which) for e in res.events] == [(0.5, [0]), (0.5, [1])]
    assert res.modes.tolist() == [1.0, 1.0]
    assert res["x"][0] == 0.0 and res["x"][1] == pytest.approx(0.5, rel=1e-9)


@pytest.mark.parametrize("with_modes", [True, False])
def test_action_that_changes_nothing_at_a_start_zero_is_no_event(with_modes):
    """g = t at the start (a step at t0): its action sets m = 1, which it already is. With
    ``mode_state`` the solver sees that nothing changed and logs nothing (on_event is still
    called); without it (DAEBase's None) it cannot tell, and logs the event."""
    dae = Switched(current=lambda t, m: m[0], funcs=lambda t, x, z, m: [t], dirs=[1],
                   act=lambda w, m: m.__setitem__(0, 1.0), m0=[1.0], with_modes=with_modes)
    res = solve(dae, 1.0, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    assert dae.calls == 1
    assert [e.t for e in res.events] == ([] if with_modes else [0.0])
    assert res["x"][-1] == pytest.approx(1.0, rel=1e-9)
