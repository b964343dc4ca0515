"""bondflow.interfaces: the shared two-port and sensor bases write the balance for the domain's node kind,
and a component built on them passes the contract kit."""

from __future__ import annotations

import pytest
import sympy

import bondflow
from bondflow import Param, Signal
from bondflow.compile.kernels import Kernel
from bondflow.interfaces import AcrossSensor, RelativeSensor, ThroughSensor, TwoPort, pin
from bondflow.testing import check_components

DOC = """A test part.

Ports: a, b.
Parameters: R.
States: none.
Effects: none.
Equations: across = R through.
"""


def equations(cls) -> list[str]:
    k = Kernel(cls(), (1,) * len(cls.ports))
    return [str(e) for e in k.symbolic]


def resistance(domain: str, unit: str) -> type:
    class Part(TwoPort):
        __doc__ = DOC
        ports = (pin("a", domain), pin("b", domain))
        parameters = (Param("R", unit, 2.0, "resistance", bounds=">=0"),)

        def law(self, s, across, through):
            return [across - s.R * through]

        def dissipation(self, s):
            return s.R * (s.a.f ** 2 if domain != "translational" else s.b.e ** 2)

    return Part


def test_a_two_port_balances_what_passes_through_by_the_domains_node():
    electrical = resistance("electrical", "ohm")
    assert equations(electrical) == ["a_f0 + b_f0", "-R*a_f0 + a_e0 - b_e0"]  # a.f + b.f = 0; a.e - b.e = R a.f
    damper = resistance("translational", "m/(N*s)")  # (mechanics: across b.f - a.f, through b.e)
    assert equations(damper) == ["a_e0 + b_e0", "-R*b_e0 - a_f0 + b_f0"]
    for cls, dom in ((electrical, "electrical"), (damper, "translational")):
        report = check_components([cls], domain=dom)
        assert report.status("Part", "energy") == {"ok"} and report.status("Part", "dimensions") == {"ok"}


def test_the_sensors_draw_nothing_and_read_the_right_variable():
    class Thermometer(AcrossSensor):
        __doc__ = DOC
        ports = (pin("port", "thermal"), Signal("T", "out", "K", "temperature"))

    class Speedometer(AcrossSensor):
        __doc__ = DOC
        ports = (pin("flange", "translational"), Signal("v", "out", "m/s", "velocity"))

    class Ammeter(ThroughSensor):
        __doc__ = DOC
        ports = (pin("p", "electrical"), pin("n", "electrical"), Signal("i", "out", "A", "current"))

    class LoadCell(ThroughSensor):
        __doc__ = DOC
        ports = (pin("a", "translational"), pin("b", "translational"), Signal("F", "out", "N", "tension"))

    class Voltmeter(RelativeSensor):
        __doc__ = DOC
        ports = (pin("p", "electrical"), pin("n", "electrical"), Signal("v", "out", "V", "voltage"))

    assert equations(Thermometer) == ["port_f0", "T - port_e0"]
    assert equations(Speedometer) == ["flange_e0", "-flange_f0 + v"]
    assert equations(Ammeter) == ["-n_e0 + p_e0", "n_f0 + p_f0", "i - p_f0"]
    assert equations(LoadCell) == ["a_f0 - b_f0", "a_e0 + b_e0", "F - b_e0"]
    assert equations(Voltmeter) == ["n_f0 + p_f0", "p_f0", "n_e0 - p_e0 + v"]
    report = check_components([Thermometer, Speedometer, Ammeter, LoadCell, Voltmeter])
    for name in ("Thermometer", "Ammeter", "Voltmeter"):
        assert report.status(name, "energy") == {"ok"} and report.status(name, "dimensions") == {"ok"}


def test_pin_documents_the_domains_variables():
    p = pin("heat", "thermal")
    assert p.pin and p.domain == "thermal"
    assert p.doc == "thermal port heat: temperature [K], entropy flow [W/K] into the component"
    with pytest.raises(KeyError, match="unknown domain 'nope'"):
        pin("x", "nope")


def test_a_two_port_without_a_law_says_so():
    class Empty(TwoPort):
        ports = (pin("a", "electrical"), pin("b", "electrical"))

    with pytest.raises(bondflow.ModelError, match="Empty defines no law"):
        Kernel(Empty(), (1, 1))
    assert sympy  # (the kernel derived with sympy)
