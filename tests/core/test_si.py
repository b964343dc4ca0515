"""bondflow.si reads SI units without pint, by pint's rules: every unit string the shipped code, scenes and
docs use, and generated expressions, read both ways must agree in factor, dimension and text; what it
does not know it leaves to pint (None)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bondflow import si, units

ROOT = Path(__file__).resolve().parents[2]
BASE = ("[length]", "[mass]", "[time]", "[current]", "[temperature]", "[substance]", "[luminosity]")


def ureg():
    return units._registry()


def pint_dims(u) -> tuple:
    d = u.dimensionality
    return tuple(float(d.get(k, 0)) for k in BASE)


def si_dims(u: si.SIUnit) -> tuple:
    return tuple(float(x) for x in u.dims)


def declared_units() -> set[str]:
    """Every unit string the registered components declare, filled for each scalar domain."""
    from bondflow import plugins
    from bondflow.components import Component
    from bondflow.ports import DOMAINS

    out = set(units.NAMED_UNITS)
    for d in DOMAINS.values():
        out |= {*d.effort_units, *d.flow_units}
    classes = []
    for info in plugins.list_plugins():
        if info.status in ("not loaded", "loaded"):
            try:
                classes += list(plugins.components_of(info.distribution).values())
            except plugins.PluginError:
                pass
    scalar = {n: (d.effort_units[0], d.flow_units[0]) for n, d in DOMAINS.items() if d.size == 1}
    for cls in classes:
        if not issubclass(cls, Component):
            continue
        decls = [*cls.parameters, *cls.states, *cls.variables, *(p for p in cls.ports if hasattr(p, "unit"))]
        for decl in decls:
            for pu in scalar.values():
                filled = units.fill_placeholders(decl.unit, {p.name: pu for p in cls.ports})
                if "{" not in filled:
                    out.add(filled)
    return {u for u in out if u}


def scene_values() -> set[str]:
    """Every string value of a quantity in the shipped scenes (examples, plugin examples)."""
    found: set[str] = set()

    def walk(x):
        if isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        elif isinstance(x, str) and re.match(r"^\s*[+-]?(\d|\.\d)", x):
            found.add(x)

    for f in [*ROOT.glob("examples/**/*.toml"), *ROOT.glob("plugins/*/examples/*.toml")]:
        walk(tomllib.loads(f.read_text()))
    return found


def agree(text: str) -> None:
    fast = si.parse(text)
    if fast is None:
        return
    slow = ureg().Unit(text) if text.strip() else ureg().dimensionless
    assert si_dims(fast) == pint_dims(slow), text
    factor = float(ureg().Quantity(1.0, slow).to_base_units().magnitude)  # (radians stay radians in both)
    assert fast.factor == pytest.approx(factor, rel=1e-14, abs=0), text
    assert si.format_compact(fast) == format(slow, "~C"), text


def test_every_declared_unit_reads_as_pint_reads_it():
    corpus = declared_units()
    assert len(corpus) > 60
    read = 0
    for u in sorted(corpus):
        agree(u)
        read += si.parse(u) is not None
    assert read >= 0.9 * len(corpus)  # (what the fast path leaves to pint is rare)


def test_every_scene_value_converts_as_pint_converts_it():
    values = scene_values()
    assert len(values) > 50
    for v in sorted(values):
        fast = si.quantity(v)
        if fast is None:
            continue
        q = ureg().Quantity(v)
        assert si_dims(fast[1]) == pint_dims(q), v
        assert fast[0] * fast[1].factor == pytest.approx(float(q.to_base_units().magnitude), rel=1e-14, abs=1e-300), v


def test_simplify_and_to_si_give_pints_answers():
    for u in sorted(declared_units()):
        assert units.simplify_unit(u) == _simplify_by_pint(u), u
    to_si = units.to_si
    assert to_si("1 kohm", "ohm", "r") == 1000.0 and to_si("0.30 kg m^2", "kg*m**2", "j") == pytest.approx(0.3)
    assert to_si("90 deg", "rad", "a") == pytest.approx(1.5707963267948966, rel=1e-15)
    assert to_si("1 J/kg K", "m**2*K/s**2", "x") == 1.0  # left to right, as pint: J K / kg
    for value, unit in [("1 uF", "(A)*s/(V)"), ("2.5 mH", "H"), ("3 bar", "Pa"), ("10 rpm", "rad/s"), ("2 ft", "m")]:
        assert to_si(value, unit, "v") == pytest.approx(float(ureg().Quantity(value).to(unit).magnitude), rel=1e-15)
    with pytest.raises(units.UnitError, match=r"v: expected units of ohm .*got '3 F'"):
        to_si("3 F", "ohm", "v")  # (a wrong dimension is reported by the pint path, as before)


def _simplify_by_pint(u: str) -> str:
    """units.simplify_unit's pint path alone (the fast path switched off)."""
    original = si.parse
    try:
        si.parse = lambda text: None  # type: ignore[assignment]
        return units.simplify_unit.__wrapped__(u)
    finally:
        si.parse = original  # type: ignore[assignment]


@pytest.mark.parametrize("text", ["degC", "Nm", "ft", "volts", "kiloohm", "kmeter", "m - s", "-V", "5 * V", "Ω",
                                  "m**(2)", "hh", "mdeg", "1,5 V", "{p.e}", "rpm", "inch"])
def test_what_it_does_not_know_is_left_to_pint(text):
    assert si.parse(text) is None or si.quantity(text) is None


PREFIXES = ["", "k", "m", "u", "µ", "M", "n", "G"]
SYMBOLS = ["m", "s", "g", "A", "K", "mol", "N", "J", "W", "Pa", "V", "ohm", "S", "F", "H", "C", "Wb", "T", "Hz",
           "rad", "l", "bar"]


@st.composite
def unit_expressions(draw):
    n = draw(st.integers(1, 4))
    parts = []
    for i in range(n):
        atom = draw(st.sampled_from(PREFIXES)) + draw(st.sampled_from(SYMBOLS))
        if draw(st.booleans()):
            atom += draw(st.sampled_from(["**2", "**-1", "^3", "**0.5", "**-2"]))
        if draw(st.integers(0, 5)) == 0:
            atom = f"({atom})"
        parts.append(atom)
        if i < n - 1:
            parts.append(draw(st.sampled_from(["*", "/", " ", " / ", " * "])))
    return "".join(parts)


@settings(max_examples=300, deadline=None)
@given(unit_expressions())
def test_generated_expressions_read_as_pint_reads_them(text):
    agree(text)
