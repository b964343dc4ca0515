"""Units: the one pint registry of the ecosystem, and conversion to SI floats.

Parameters are declared with an SI unit string (``"ohm"``, ``"kg*m**2"``), or
with placeholders that name a port's effort or flow unit (``"{p.f}*s/{p.e}"``
for a generic capacitance), filled in once the port's domain is known. A value
is given as a plain float (taken as SI), a pint Quantity, or a string such as
``"12 V"`` or ``"0.30 kg m^2"``. Units are checked once, when a model is built;
the numeric kernels see SI floats only.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

import pint

ureg = pint.get_application_registry()
Quantity = ureg.Quantity


class UnitError(ValueError):
    """A value whose dimension does not match the declaration."""


@lru_cache(maxsize=None)
def parse_unit(unit: str) -> Any:
    """The pint Unit of an SI unit string ("" is dimensionless)."""
    return ureg.Unit(unit) if unit else ureg.dimensionless


@lru_cache(maxsize=4096)
def _text_to_si(value: str, unit: str) -> float:
    """``to_si`` of a string, cached: pint's parser costs about 0.5 ms a call, and scenes repeat their
    values ("1 kohm") over thousands of instances. Raises on any problem (the caller then reports it)."""
    q = Quantity(value)
    if isinstance(q, (int, float)):
        return float(q)
    if not isinstance(q, pint.Quantity):
        raise TypeError(value)
    return float(q.to(parse_unit(unit)).magnitude)


def to_si(value: Any, unit: str, where: str) -> float:
    """Convert ``value`` to a float in the SI unit ``unit``.

    ``where`` names what is being set (``"motor.armature: parameter R"``) for
    the error message. Plain numbers are taken as already SI.
    """
    if isinstance(value, bool):
        raise UnitError(f"{where}: expected a number in {unit or 'dimensionless'}, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return _text_to_si(value, unit)
        except Exception:  # noqa: BLE001 - the uncached path below reports it, naming ``where``
            pass
    try:
        q = Quantity(value) if isinstance(value, str) else value
    except Exception as exc:  # pint raises several kinds for unparsable text
        raise UnitError(
            f"{where}: cannot read {value!r} as a quantity (expected a number with units of "
            f"{unit or 'dimensionless'}, e.g. '1.5 {unit}'): {exc}"
        ) from None
    if isinstance(q, (int, float)):
        return float(q)
    if not isinstance(q, pint.Quantity):
        raise UnitError(f"{where}: expected a number or a quantity in {unit or 'dimensionless'}, got {value!r}")
    target = parse_unit(unit)
    try:
        return float(q.to(target).magnitude)
    except pint.DimensionalityError:
        raise UnitError(
            f"{where}: expected units of {unit or 'dimensionless'} "
            f"({target.dimensionality}), got {value!r} ({q.dimensionality})"
        ) from None


def fill_placeholders(unit: str, port_units: dict[str, tuple[str, str]]) -> str:
    """Replace ``{port.e}`` / ``{port.f}`` in ``unit`` by the port's effort / flow unit.

    ``port_units`` maps a port name to its (effort unit, flow unit).
    """
    if "{" not in unit:
        return unit
    def wrap(u: str) -> str:
        if not u:
            return "1"
        return f"({u})" if any(ch in u for ch in "*/ ") else u

    out = unit
    for port, (e, f) in port_units.items():
        out = out.replace("{" + port + ".e}", wrap(e)).replace("{" + port + ".f}", wrap(f))
    return out


#: Named SI units (and the usual compounds) that a unit is reported in when it has their dimension and
#: converts with factor 1: a capacitor's charge reads C, not A*s; a flux linkage Wb, not s*V; a mass
#: kg, not N*s**2/m. Not here: dimensions with several common names (1/s is Hz, rad/s or 1/s; J or
#: N*m, told apart in :func:`simplify_unit`), kept as given.
NAMED_UNITS = ("C", "Wb", "ohm", "S", "F", "H", "W", "Pa", "kg", "kg*m**2", "m**3/s", "V", "A", "N", "T",
               "J/K", "W/K", "m**3", "m", "m/s", "m/s**2", "N*s", "N*m*s", "Pa*s", "K", "s", "m**2", "m**4",
               "kg/m**3", "N/m", "m/N", "N*s/m", "m**3/Pa", "m**3/(s*Pa)")
_ENERGY = ("J", "N*m")


@lru_cache(maxsize=None)
def _named_by_dimension() -> dict[Any, str]:
    out: dict[Any, str] = {}
    for name in NAMED_UNITS:
        out.setdefault(ureg.Unit(name).dimensionality, name)
    return out


@lru_cache(maxsize=4096)
def simplify_unit(unit: str) -> str:
    """The SI spelling of ``unit`` for reports: its named unit where one has its dimension and the same size
    (``"A*s"`` -> ``"C"``, ``"s*V"`` -> ``"Wb"``, ``"V/A"`` -> ``"ohm"``, ``"N*s**2/m"`` -> ``"kg"``),
    ``"N*m"`` for a product of newtons and metres and ``"J"`` for other energies; else pint's compact
    form. A unit with an angle in it keeps it (``"N*m/rad"``, ``"rad/s"``), but for a moment of inertia
    (``kg*m**2``). Placeholders (``{p.e}``) and unparsable text come back unchanged."""
    if not unit or "{" in unit:
        return unit
    try:
        u = parse_unit(unit)
    except Exception:  # noqa: BLE001 - a report keeps what it cannot read
        return unit
    if u == ureg.dimensionless:
        return ""
    dims = u.dimensionality
    named = _named_by_dimension().get(dims)
    names = {str(k) for k in u._units}
    angle = bool(names & {"radian", "degree", "turn", "revolution"})
    if dims == ureg.Unit("J").dimensionality and not angle:
        named = "N*m" if names == {"newton", "meter"} else "J"
    if named is not None and (not angle or named == "kg*m**2"):
        try:
            factor = float(ureg.Quantity(1.0, u).to(named).magnitude)
        except Exception:  # noqa: BLE001
            factor = math.nan
        if abs(factor - 1.0) < 1e-12:
            return named
    try:
        text = format(u, "~C")
    except Exception:  # noqa: BLE001
        return unit
    return re.sub(r"(?<![\w*])m\*N(?![\w])", "N*m", text)  # (pint orders the factors by name: m*N)
