"""Parameter declarations: bounds (the admissible range of a value), checked wherever a value enters a model."""

from __future__ import annotations

import math

import pytest

import bondflow
from bondflow import Model, ModelError, Param, Power, State
from bondflow.components import Bounds
from bondflow.elements import C, I, R, SE


@pytest.mark.parametrize("spec, inside, outside, text", [
    (">0", [1e-300, 1.0, 1e300], [0.0, -1.0, math.inf, math.nan], "> 0"),
    (">=0", [0.0, 2.5], [-1e-300, math.inf], ">= 0"),
    ("< 1", [0.5, -3.0], [1.0, 2.0], "< 1"),
    ("<=-2", [-2.0, -5.0], [-1.9], "<= -2"),
    ("[0, 1]", [0.0, 0.3, 1.0], [-0.01, 1.01, math.nan], "in [0, 1]"),
    ("(0, 1]", [1e-9, 1.0], [0.0, 1.5], "in (0, 1]"),
    ("[-1, inf]", [-1.0, 1e300], [-1.5, math.inf], "in [-1, inf)"),  # an infinite end is always open
])
def test_bounds_parse_and_contain(spec, inside, outside, text):
    b = Bounds.parse(spec)
    assert b.text == text
    assert all(b.contains(x) for x in inside)
    assert not any(b.contains(x) for x in outside)
    import numpy as np

    assert b.mask(np.array(inside)).all() and not b.mask(np.array(outside)).any()


@pytest.mark.parametrize("spec", ["=>0", "0..1", "[1, 0]", "[0, 1", ">x", "> inf", 3])
def test_a_bad_bounds_spec_fails_where_the_parameter_is_declared(spec):
    with pytest.raises(ValueError, match="bounds"):
        Param("k", "N/m", 1.0, "stiffness", bounds=spec)


def test_the_elements_declare_their_physical_ranges():
    assert C.parameters[0].bounds.text == "> 0" and I.parameters[0].bounds.text == "> 0"
    assert R.parameters[0].bounds.text == ">= 0"       # zero: an ideal short
    assert SE.parameters[0].bounds is None              # an effort of either sign


def rc(**values) -> Model:
    m = Model("rc")
    j = m.add("j", bondflow.One())
    m.add("src", SE(E="1 V", domain="electrical"))
    m.add("r", R(**values.get("r", {})))
    m.add("c", C(**values.get("c", {})))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    return m


@pytest.mark.parametrize("values, fragments", [
    ({"r": {"R": "-1 kohm"}}, ["r: parameter 'R' = '-1 kohm' (-1000 ohm) is out of range: expected R >= 0",
                               "(resistance, in ohm)"]),
    ({"c": {"C": -1e-6}}, ["c: parameter 'C' = -1e-06 F is out of range: expected C > 0"]),
    ({"c": {"C": 0.0}}, ["c: parameter 'C' = 0 F is out of range: expected C > 0"]),
    ({"r": {"R": math.inf}}, ["r: parameter 'R' = inf ohm is not a finite number; expected R >= 0, a finite value"]),
    ({"r": {"R": "nan ohm"}}, ["r: parameter 'R' = 'nan ohm' (nan ohm) is not a finite number"]),
])
def test_compile_rejects_a_value_outside_its_bounds(values, fragments):
    with pytest.raises(ModelError) as info:
        rc(**values).compile()
    for frag in fragments:
        assert frag in str(info.value), str(info.value)


def test_an_initial_value_must_be_finite():
    with pytest.raises(ModelError, match=r"c: initial value of 'q' = 'inf C' is not a finite number"):
        rc(c={"q": "inf C"}).compile()


def test_set_param_checks_the_bounds_and_keeps_the_old_value():
    dae = rc(r={"R": "1 kohm"}).compile()
    with pytest.raises(ValueError, match=r"r: parameter 'R' = -5 ohm is out of range: expected R >= 0"):
        dae.set_param("r.R", -5.0)
    assert dae.param("r.R") == 1000.0
    dae.set_param("r.R", 0.0)                           # an ideal short is allowed
    assert dae.param("r.R") == 0.0
    red = rc().compile(eliminate=True)
    with pytest.raises(ValueError, match="out of range"):
        red.set_param("c.C", "-2 uF")


def test_a_default_outside_the_bounds_is_named_as_the_default():
    class Spring(bondflow.Component):
        """A spring with a bad default.

        Ports: port. Parameters: k. States: x. Effects: none. Equations: x' = f, e = k x.
        """
        ports = (Power("port", "translational"),)
        parameters = (Param("k", "N/m", -1.0, "stiffness", bounds=">0"),)
        states = (State("x", "m", 0.0),)

        def equations(self, s):
            return [s.der(s.x) - s.port.f, s.port.e - s.k * s.x]

    m = Model("m")
    m.add("s", Spring())
    m.add("f", SE(E=1.0, domain="translational"))
    m.connect(m.f.port, m.s.port)
    with pytest.raises(ModelError, match=r"s: parameter 'k' = -1 N/m \(its default\) is out of range"):
        m.compile()
    from bondflow.testing import check_components

    report = check_components([Spring], raise_on_failure=False)
    assert report.status("Spring", "declarations") == {"fail"}
    assert "default -1.0 lies outside its bounds (k > 0)" in str(report)
