"""Event functions are named "component path: what it detects" in the compiled model and the
results' event log; a component's events() of the wrong form is named with the component."""

import math

import pytest

from bondflow import Component, Model, ModelError, One, Power
from bondflow.elements import C, MSE, R
from bondflow.signals import Step
from bondflow.solver import solve


class Threshold(Component):
    """A resistor that reports its current crossing 0.5 A both ways (unnamed events).

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - 2.0 * s.port.f]

    def events(self, s):
        return [(s.port.f - 0.5, 1), (s.port.f - 0.5, -1)]


def circuit() -> Model:
    m = Model("m")
    j = m.add("j", One(domain="electrical"))
    m.add("src", MSE())
    m.add("drive", Step(height=2.0, t0=0.3))
    m.add("sense", Threshold())
    m.add("c", C(C=0.5))
    m.connect(m.drive.y, m.src.u)
    m.connect(m.src.port, j)
    m.connect(j, m.sense.port)
    m.connect(j, m.c.port)
    return m


def test_the_compiled_model_names_each_event_function_by_component():
    dae = circuit().compile()
    assert sorted(dae.event_names) == ["drive: switches on at t0", "sense: event 0", "sense: event 1"]
    assert len(dae.event_names) == dae.n_events
    for name, owner in zip(dae.event_names, dae.event_owners):
        assert name.startswith(dae.paths[owner] + ": ")


def test_the_event_log_uses_the_names():
    """The step at 0.3 s makes the current jump from 0 to 1 A (rising through 0.5 A at that instant);
    it decays as exp(-(t - 0.3) / RC), RC = 1 s, through 0.5 A at 0.3 + ln 2 s, once (the threshold
    has no action: the re-initialisation after it must not leave it to fire again)."""
    res = solve(circuit().compile(), 2.0, rtol=1e-8, atol=1e-10)
    assert res.status == "success", res.message
    assert [e.names for e in res.events] == [["drive: switches on at t0"], ["sense: event 0"], ["sense: event 1"]]
    assert res.events[0].t == pytest.approx(0.3, abs=1e-9) and res.events[1].t == pytest.approx(0.3, abs=1e-9)
    assert res.events[2].t == pytest.approx(0.3 + math.log(2.0), abs=1e-6)


def test_an_eliminated_model_keeps_them():
    full, reduced = circuit().compile(), circuit().compile(eliminate=True)
    assert reduced.event_names == full.event_names


class BadEvents(Component):
    """events() returns a bare expression.

    Ports: port (electrical).
    """

    ports = (Power("port"),)

    def equations(self, s):
        return [s.port.e - s.port.f]

    def events(self, s):
        return [s.port.f - 1]


def test_a_malformed_events_list_is_named():
    m = Model("m")
    m.add("r", R(R=1.0, domain="electrical"))
    m.add("bad", BadEvents())
    m.connect(m.r.port, m.bad.port)
    with pytest.raises(ModelError, match=r"BadEvents: events\(\) must return \(expression, direction\) or "
                                         r"\(expression, direction, name\).*item 0 is"):
        m.compile()
