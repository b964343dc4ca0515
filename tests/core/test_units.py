"""Units in reports: composed SI units read as their named unit where there is one."""

from __future__ import annotations

import pytest

from bondflow.units import simplify_unit


@pytest.mark.parametrize("unit, named", [
    ("A*s", "C"), ("s*V", "Wb"), ("V*s", "Wb"), ("V/A", "ohm"), ("A/V", "S"), ("A*s/V", "F"), ("V*s/A", "H"),
    ("V*A", "W"), ("Pa*m**3/s", "W"), ("N*m*rad/s", "N*m*rad/s"),   # (an angle is kept: as written)
    ("W/K*s", "J/K"), ("N*s**2/m", "kg"), ("N*m*s/(rad/s)", "kg*m**2"), ("m/s*s", "m"), ("N/m**2", "Pa"),
    ("m**3/s", "m**3/s"), ("kg*m**2/s**2", "J"), ("N*m", "N*m"), ("m*N", "N*m"), ("N*m/rad", "N*m/rad"),
    ("rad/s", "rad/s"), ("Hz", "Hz"), ("1/s", "1/s"), ("", ""), ("1", ""), ("{port.e}", "{port.e}"),
])
def test_a_composed_unit_reads_as_its_named_si_unit(unit, named):
    assert simplify_unit(unit) == named


def test_only_a_unit_of_the_same_size_is_renamed():
    assert simplify_unit("kV*mA") == "W"          # 1 kV mA is exactly 1 W
    assert simplify_unit("mA*s") not in ("C", "")  # 1 mA s is 1e-3 C: renaming it would rescale the numbers
