"""Every shipped plugin declares the physical range of its parameters (issue 25: non-physical values ran
silently): a parameter whose unit is that of a mass, moment of inertia, inductance, capacitance or stiffness
is strictly positive; one of a resistance, conductance or damping coefficient is at least non-negative.
Integration tests: they need the shipped plugins installed."""

from __future__ import annotations

import pytest

from bondflow import plugins
from bondflow.components import Component
from bondflow.units import parse_unit

SHIPPED = ("electrical", "mechanical", "hydraulic", "joint", "beam")
#: units (compared as pint units, so N*m/rad is not N*m) and the lower bound they must have
STRICTLY_POSITIVE = ("kg", "kg*m**2", "H", "F", "N/m", "N*m/rad", "m**4", "kg/m**3")
NON_NEGATIVE = ("ohm", "S", "N*s/m", "N*m*s/rad", "m**3/(s*Pa)")
#: documented exceptions: zero is a meaningful value of these (and their default)
ZERO_ALLOWED = {("SpringDamper", "k"): "the joint plugin's spring-damper is a damper alone at k = 0"}


def components():
    out = []
    for info in plugins.list_plugins():
        if info.name in SHIPPED:
            for name in info.components:
                cls = plugins.get_component(name)
                if isinstance(cls, type) and issubclass(cls, Component):
                    out.append((info.name, name, cls))
    return out


def _unit(unit: str):
    return parse_unit(unit)


@pytest.mark.parametrize("plugin, name, cls", components(), ids=[f"{p}:{n}" for p, n, _ in components()])
def test_physical_parameters_declare_their_bounds(plugin, name, cls):
    positive = [_unit(u) for u in STRICTLY_POSITIVE]
    non_negative = [_unit(u) for u in NON_NEGATIVE]
    for p in cls.parameters:
        if "{" in p.unit or not p.unit:
            continue
        d = _unit(p.unit)
        if d in positive and (name, p.name) not in ZERO_ALLOWED:
            assert p.bounds is not None and p.bounds.lo == 0 and p.bounds.lo_open, (name, p)
        elif d in non_negative:
            assert p.bounds is not None and p.bounds.lo >= 0, (name, p)
        if p.bounds is not None and p.default is not None:
            assert p.bounds.contains(p.default), (name, p)


def test_the_shipped_plugins_are_all_checked():
    assert {p for p, _, _ in components()} == set(SHIPPED)
