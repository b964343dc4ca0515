"""Units: the one pint registry of the ecosystem, and conversion to SI floats.

Parameters are declared with an SI unit string (``"ohm"``, ``"kg*m**2"``), or
with placeholders that name a port's effort or flow unit (``"{p.f}*s/{p.e}"``
for a generic capacitance), filled in once the port's domain is known. A value
is given as a plain float (taken as SI), a pint Quantity, or a string such as
``"12 V"`` or ``"0.30 kg m^2"``. Units are checked once, when a model is built;
the numeric kernels see SI floats only.

The registry is pint's application registry (``pint.get_application_registry()``), built once, when
something first needs pint: ``ureg`` and ``Quantity`` are read lazily (a module ``__getattr__``, PEP 562).
The common cases, a number with SI units and prefixes (``"1 kohm"``), are read by :mod:`bondflow.si`
without pint, by pint's rules; anything else goes to pint.
"""

from __future__ import annotations

import io
import math
import re
import tokenize
from dataclasses import dataclass
from functools import lru_cache, cache
from typing import Any
from collections.abc import Collection, Mapping

from . import si


class UnitError(ValueError):
    """A value whose dimension does not match the declaration."""


def __getattr__(name: str) -> Any:
    # PEP 562: the registry is built when first asked for (importing pint and building it costs ~0.5 s)
    if name == "ureg":
        return _registry()
    if name == "Quantity":
        return _registry().Quantity
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@cache
def _registry() -> Any:
    import pint

    return pint.get_application_registry()


@cache
def parse_unit(unit: str) -> Any:
    """The pint Unit of an SI unit string ("" is dimensionless)."""
    ureg = _registry()
    return ureg.Unit(unit) if unit else ureg.dimensionless


@lru_cache(maxsize=4096)
def _text_to_si(value: str, unit: str) -> float:
    """``to_si`` of a string, cached: pint's parser costs about 0.5 ms a call, and scenes repeat their
    values ("1 kohm") over thousands of instances. Raises on any problem (the caller then reports it)."""
    q, u = si.quantity(value), si.parse(unit)
    if q is not None and u is not None and q[1].dims == u.dims:
        return q[0] * (q[1].factor / u.factor)
    import pint

    q = _registry().Quantity(value)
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
    import pint

    try:
        q = _registry().Quantity(value) if isinstance(value, str) else value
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


@cache
def _named_by_dimension() -> dict[Any, str]:
    out: dict[Any, str] = {}
    for name in NAMED_UNITS:
        out.setdefault(_registry().Unit(name).dimensionality, name)
    return out


@cache
def _named_by_dims() -> dict[tuple, str]:
    """:data:`NAMED_UNITS` by their dimensions in :mod:`bondflow.si`'s terms (no pint)."""
    out: dict[tuple, str] = {}
    for name in NAMED_UNITS:
        out.setdefault(si.parse(name).dims, name)
    return out


_ANGLES = {"radian", "degree", "turn", "revolution"}


def _simplify_si(u: si.SIUnit) -> str | None:
    """:func:`simplify_unit` of a unit read by :mod:`bondflow.si`, the same steps on its terms; None
    where only pint can say (pint's text of a unit with a factor, say)."""
    if not u.names:
        return "" if u.factor == 1.0 else None
    names = u.name_set()
    angle = bool(names & _ANGLES)
    named = _named_by_dims().get(u.dims)
    if u.dims == si.parse("J").dims and not angle:
        named = "N*m" if names == {"newton", "meter"} else "J"
    if named is not None and (not angle or named == "kg*m**2"):
        if abs(u.factor / si.parse(named).factor - 1.0) < 1e-12:
            return named
    text = si.format_compact(u)
    if text is None:
        return None
    return re.sub(r"(?<![\w*])m\*N(?![\w])", "N*m", text)


@lru_cache(maxsize=4096)
def simplify_unit(unit: str) -> str:
    """The SI spelling of ``unit`` for reports: its named unit where one has its dimension and the same size
    (``"A*s"`` -> ``"C"``, ``"s*V"`` -> ``"Wb"``, ``"V/A"`` -> ``"ohm"``, ``"N*s**2/m"`` -> ``"kg"``),
    ``"N*m"`` for a product of newtons and metres and ``"J"`` for other energies; else pint's compact
    form. A unit with an angle in it keeps it (``"N*m/rad"``, ``"rad/s"``), but for a moment of inertia
    (``kg*m**2``). Placeholders (``{p.e}``) and unparsable text come back unchanged."""
    if not unit or "{" in unit:
        return unit
    fast = si.parse(unit)
    if fast is not None:
        text = _simplify_si(fast)
        if text is not None:
            return text
    ureg = _registry()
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


# ----- quantities written inline in expressions -----------------------------------------------------
#: The rule, stated once (docs/scene-format.md, "Units in expressions"): a number directly followed by a
#: unit name is a quantity. The unit runs on through further unit names joined by a space, ``*`` or
#: ``/``, each with an optional integer power (``**2``, ``**-1``, ``^2``), and ends at anything else: an
#: operator followed by a number or a parenthesis, ``t``, a function called (``min(``), or a name the
#: expression knows (a variable, a parameter). ``0.4 rad/s**2 * t**2`` is (0.4 rad/s**2) * t**2.
INLINE_RULE = ("a plain number is dimensionless: give numbers their units inline, a number followed directly "
               "by a unit being a quantity (0.4 rad/s**2 * t**2, 9.81 m/s**2, 2 kohm)")


@dataclass(frozen=True)
class InlineQuantity:
    """A quantity written in an expression: ``name`` (the placeholder that replaced it), ``value``
    (its SI magnitude), ``unit`` (its SI unit, a pint string) and ``text`` (as written)."""

    name: str
    value: float
    unit: str
    text: str


def _is_unit_name(name: str, reserved: Collection[str]) -> bool:
    if name in reserved or name.startswith("_") or name == "t":
        return False
    try:
        _registry().parse_units(name)
    except Exception:  # noqa: BLE001 - pint raises several kinds for a name it does not know
        return False
    return True


def inline_quantities(text: str, reserved: Collection[str] = (),
                      prefix: str = "_q") -> tuple[str, list[InlineQuantity]]:
    """Replace every quantity written inline in the expression ``text`` (:data:`INLINE_RULE`) by a
    placeholder name ``<prefix><k>``; returns the new text and the quantities, in SI.

    ``reserved``: names that are never units (the expression's variables, parameters and functions;
    ``t`` and names starting with ``_`` never are). Raises :class:`UnitError` for an offset unit
    (degC: ambiguous in arithmetic) naming the quantity. Text that does not tokenize is returned as
    it is (the caller's parser reports it).
    """
    try:
        toks = [tk for tk in tokenize.generate_tokens(io.StringIO(text).readline)
                if tk.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.ENDMARKER, tokenize.INDENT,
                                   tokenize.DEDENT, tokenize.COMMENT)]
    except (tokenize.TokenError, IndentationError, SyntaxError):
        return text, []
    lines = text.splitlines(keepends=True) or [""]
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln))

    def offset(pos: tuple[int, int]) -> int:
        return starts[pos[0] - 1] + pos[1]

    def is_name(k: int) -> bool:
        # (a name followed by a parenthesis is a function called: min( is not minutes)
        called = k + 1 < len(toks) and toks[k + 1].string == "("
        return k < len(toks) and toks[k].type == tokenize.NAME and not called \
            and _is_unit_name(toks[k].string, reserved)

    def power_end(k: int) -> int:
        """The token index after an optional integer power at k (``**2``, ``**-1``, ``^2``)."""
        if k < len(toks) and toks[k].type == tokenize.OP and toks[k].string in ("**", "^"):
            j = k + 1
            if j < len(toks) and toks[j].type == tokenize.OP and toks[j].string in ("-", "+"):
                j += 1
            if j < len(toks) and toks[j].type == tokenize.NUMBER and re.fullmatch(r"\d+", toks[j].string):
                return j + 1
        return k

    spans: list[tuple[int, int]] = []  # (number token, token after the unit)
    k = 0
    while k < len(toks):
        if toks[k].type == tokenize.NUMBER and is_name(k + 1):
            end = power_end(k + 2)
            while True:
                if is_name(end):  # a space: units multiplied
                    end = power_end(end + 1)
                elif end < len(toks) and toks[end].type == tokenize.OP and toks[end].string in ("*", "/") \
                        and is_name(end + 1):
                    end = power_end(end + 2)
                else:
                    break
            spans.append((k, end))
            k = end
        else:
            k += 1
    if not spans:
        return text, []
    out, found, last = [], [], 0
    for n, (a, b) in enumerate(spans):
        lo, hi = offset(toks[a].start), offset(toks[b - 1].end)
        written = text[lo:hi]
        unit_text = text[offset(toks[a + 1].start):hi].replace("^", "**")
        try:
            q = _registry().Quantity(float(toks[a].string.replace("_", "")), unit_text)
            if not q._is_multiplicative:
                raise UnitError(f"{written!r}: an offset unit ({unit_text}) is ambiguous in an expression; "
                                f"use an absolute one (K for temperatures)")
            si = q.to_base_units()
        except UnitError:
            raise
        except Exception as exc:  # noqa: BLE001
            raise UnitError(f"{written!r}: cannot read {unit_text!r} as a unit: {exc}") from None
        name = f"{prefix}{n}"
        found.append(InlineQuantity(name, float(si.magnitude), str(si.units), written))
        out += [text[last:lo], name]
        last = hi
    out.append(text[last:])
    return "".join(out), found


def expression_unit(expr: Any, units: Mapping[Any, str]) -> Any:
    """The unit of the sympy expression ``expr``, evaluated with pint on quantities of magnitude one in
    ``units`` (symbol -> SI unit string, "" dimensionless; every free symbol of ``expr`` must be
    there). Returns a pint Quantity whose ``units`` are the result's; raises ``pint.DimensionalityError``
    where units are mixed (``rad - s**2``), and ``TypeError``/``ValueError`` where a function cannot
    carry units through (the caller then does without the check)."""
    import pint
    import sympy

    syms = sorted(expr.free_symbols, key=str)
    f = sympy.lambdify(syms, expr, modules="numpy")
    quantity = _registry().Quantity
    q = f(*[quantity(1.0, units[s] or "") for s in syms])
    return q if isinstance(q, pint.Quantity) else quantity(q, "")
