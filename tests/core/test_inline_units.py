"""Quantities written inline in expressions (bondflow.units.inline_quantities) and their use in outputs."""

from __future__ import annotations

import numpy as np
import pytest

import bondflow.scenes
from bondflow.units import UnitError, inline_quantities


@pytest.mark.parametrize("text,out,values", [
    ("x - 0.4 rad/s**2 * t**2/2", "x - _q0 * t**2/2", [(0.4, "radian / second ** 2")]),
    ("2 kohm * i", "_q0 * i", [(2000.0, "kilogram * meter ** 2 / ampere ** 2 / second ** 3")]),
    ("1/(2 s)", "1/(_q0)", [(2.0, "second")]),
    ("5 kg m^2 * w", "_q0 * w", [(5.0, "kilogram * meter ** 2")]),  # a space multiplies, ^ is **
    ("0.5 s**-1*t", "_q0*t", [(0.5, "1 / second")]),
    ("3 m*min(t, 1)", "_q0*min(t, 1)", [(3.0, "meter")]),  # min( is a function called, not minutes
    ("1 ms + 3*t", "_q0 + 3*t", [(0.001, "second")]),  # converted to SI; plain numbers stay
    ("30 deg", "_q0", [(np.pi / 6, "radian")]),
    ("k*x + 2*t", "k*x + 2*t", []),  # no quantity: a number times a name is a product
])
def test_quantities_are_read_by_the_stated_rule(text, out, values):
    got, found = inline_quantities(text, reserved={"x", "i", "w", "k"})
    assert got == out
    assert [(pytest.approx(q.value, rel=1e-15), q.unit) for q in found] == values


def test_a_known_name_ends_the_unit_and_offset_units_are_refused():
    got, found = inline_quantities("9.81 m/s**2*m", reserved={"m"})
    assert got == "9.81 m/s**2*m" and not found  # m is the expression's own name here: no unit starts
    got, found = inline_quantities("9.81 N/kg*m", reserved={"m"})
    assert got == "_q0*m" and found[0].text == "9.81 N/kg"
    with pytest.raises(UnitError, match=r"'20 degC': an offset unit \(degC\) is ambiguous"):
        inline_quantities("T - 20 degC")


SCENE = """
[components]
src = {{ type = "SE", E = "5 V", domain = "electrical" }}
j = {{ type = "One" }}
r = {{ type = "R", R = "1 kohm" }}
c = {{ type = "C", C = "1 uF" }}

[connections]
bonds = ["src.port -> j", "j -> r.port", "j -> c.port"]

[simulation]
t_end = "5 ms"
points = 51
rtol = 1e-10
atol = 1e-13

[outputs]
record = ["c.port.e"]
expressions = {{ {exprs} }}
"""


def test_outputs_with_inline_units_compare_a_run_with_its_closed_form():
    """v_C - 5 V (1 - exp(-t / 1 ms)) stays below 1e-8 V at rtol 1e-10; units are derived: V and rad."""
    scene = bondflow.scenes.loads(SCENE.format(
        exprs='error = "c.port.e - 5 V * (1 - exp(-t / (1 ms)))", ramp = "0.4 rad/s**2 * t**2 / 2"'))
    result = scene.run()
    assert result.status == "success"
    units = dict(zip(result.names, result.units))
    assert units["error"] == "V" and units["ramp"] == "rad"
    assert np.abs(result["error"]).max() < 1e-8
    assert np.allclose(result["ramp"], 0.2 * result.t**2, rtol=1e-14, atol=0)


def test_a_plain_number_next_to_t_is_an_error_that_states_the_rule():
    scene = bondflow.scenes.loads(SCENE.format(exprs='bad = "c.port.e - 0.4*(t**2/2)"'), file="s.toml")
    with pytest.raises(bondflow.scenes.SceneError,
                       match=r"s\.toml:19: expression 'bad': .* mixes units: .*a plain number is dimensionless: "
                             r"give numbers their units inline"):
        scene.outputs()
    scene = bondflow.scenes.loads(SCENE.format(exprs='bad = "c.port.e - 20 degC"'), file="s.toml")
    with pytest.raises(bondflow.scenes.SceneError, match=r"s\.toml:19: expression 'bad': '20 degC': an offset unit"):
        scene.outputs()
