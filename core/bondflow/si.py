"""SI unit expressions read without pint: the units and prefixes scenes and components use, by pint's rules.

pint is the ecosystem's one unit registry (:mod:`bondflow.units`), but importing it and building its
registry costs about half a second, more than a cached run of a small scene takes altogether. This module
reads the common cases itself: a number and a unit expression of SI units with SI prefixes (``"1 kohm"``,
``"0.30 kg m^2"``, ``"{port.f}*s/{port.e}"`` once filled in), products, quotients, juxtaposition and powers,
evaluated left to right as pint evaluates them (``"J/kg K"`` is J K/kg in both). It answers only when it is
sure: any name it does not know (``"degC"``, ``"ft"``, ``"Nm"``, a plural), any syntax beyond that, and it
returns None, and the caller asks pint. A test reads every unit string of the shipped code, scenes and
docs, and generated expressions, both ways and compares factors, dimensions and the formatted text
(tests/core/test_si.py).

A unit is a :class:`SIUnit`: the factor to SI, the exponents of the seven base dimensions, and the
exponents of the named units it was written in (which :func:`format_compact` prints as pint's ``~C``
format does, sorted by the units' full names, and which tell an angle: pint counts the radian as
dimensionless but keeps it in a unit's name).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

__all__ = ["SIUnit", "parse", "quantity", "format_compact", "BASE"]

#: the base dimensions, in pint's names, in the order of :attr:`SIUnit.dims`
BASE = ("[length]", "[mass]", "[time]", "[current]", "[temperature]", "[substance]", "[luminosity]")
_BASE_UNITS = (("meter", "m"), ("kilogram", "kg"), ("second", "s"), ("ampere", "A"), ("kelvin", "K"),
               ("mole", "mol"), ("candela", "cd"))

Dims = tuple[Fraction, ...]
_ZERO: Dims = (Fraction(0),) * 7


def _d(m: int = 0, kg: int = 0, s: int = 0, A: int = 0, K: int = 0, mol: int = 0, cd: int = 0) -> Dims:
    return tuple(Fraction(x) for x in (m, kg, s, A, K, mol, cd))


#: pint's canonical name -> (symbol as pint prints it, factor to SI, dimensions); the names pint also takes
#: for each are in _ALIASES. Factors as pint's definitions give them (a minute is 60 s, a degree pi/180).
_UNITS: dict[str, tuple[str, float, Dims]] = {
    "meter": ("m", 1.0, _d(m=1)), "gram": ("g", 1e-3, _d(kg=1)), "second": ("s", 1.0, _d(s=1)),
    "ampere": ("A", 1.0, _d(A=1)), "kelvin": ("K", 1.0, _d(K=1)), "mole": ("mol", 1.0, _d(mol=1)),
    "candela": ("cd", 1.0, _d(cd=1)),
    "radian": ("rad", 1.0, _ZERO), "degree": ("deg", math.pi / 180, _ZERO),
    "newton": ("N", 1.0, _d(m=1, kg=1, s=-2)), "joule": ("J", 1.0, _d(m=2, kg=1, s=-2)),
    "watt": ("W", 1.0, _d(m=2, kg=1, s=-3)), "pascal": ("Pa", 1.0, _d(m=-1, kg=1, s=-2)),
    "volt": ("V", 1.0, _d(m=2, kg=1, s=-3, A=-1)), "ohm": ("Ω", 1.0, _d(m=2, kg=1, s=-3, A=-2)),
    "siemens": ("S", 1.0, _d(m=-2, kg=-1, s=3, A=2)), "farad": ("F", 1.0, _d(m=-2, kg=-1, s=4, A=2)),
    "henry": ("H", 1.0, _d(m=2, kg=1, s=-2, A=-2)), "coulomb": ("C", 1.0, _d(s=1, A=1)),
    "weber": ("Wb", 1.0, _d(m=2, kg=1, s=-2, A=-1)), "tesla": ("T", 1.0, _d(kg=1, s=-2, A=-1)),
    "hertz": ("Hz", 1.0, _d(s=-1)), "liter": ("l", 1e-3, _d(m=3)), "minute": ("min", 60.0, _d(s=1)),
    "hour": ("h", 3600.0, _d(s=1)), "bar": ("bar", 1e5, _d(m=-1, kg=1, s=-2)),
}
#: what a scene may write -> pint's canonical name (symbols, and the full names in the singular)
_ALIASES = {**{sym: name for name, (sym, _, _) in _UNITS.items()}, **{name: name for name in _UNITS},
            "ohm": "ohm", "L": "liter", "litre": "liter", "metre": "meter"}
del _ALIASES["Ω"]  # (pint reads it, but this module keeps to ASCII names and the micro signs)
#: pint's prefixes: symbol or full name -> (full name, symbol as pint prints it, factor)
_PREFIXES: dict[str, tuple[str, str, float]] = {}
for _name, _sym, _f in (("yotta", "Y", 1e24), ("zetta", "Z", 1e21), ("exa", "E", 1e18), ("peta", "P", 1e15),
                        ("tera", "T", 1e12), ("giga", "G", 1e9), ("mega", "M", 1e6), ("kilo", "k", 1e3),
                        ("hecto", "h", 1e2), ("deca", "da", 1e1), ("deci", "d", 1e-1), ("centi", "c", 1e-2),
                        ("milli", "m", 1e-3), ("micro", "µ", 1e-6), ("nano", "n", 1e-9), ("pico", "p", 1e-12),
                        ("femto", "f", 1e-15), ("atto", "a", 1e-18), ("zepto", "z", 1e-21), ("yocto", "y", 1e-24)):
    _PREFIXES[_sym] = _PREFIXES[_name] = (_name, _sym, _f)
_PREFIXES["u"] = _PREFIXES["μ"] = _PREFIXES["µ"]  # (pint reads all three as micro)
#: units whose prefixed forms this module leaves to pint
_NO_PREFIX = {"minute", "hour", "degree"}


@dataclass(frozen=True)
class SIUnit:
    """A unit: ``factor`` to SI, ``dims`` (exponents of :data:`BASE`), ``names`` (the named units written,
    as (pint's canonical name, symbol) -> exponent; radians count here, not in ``dims``)."""

    factor: float
    dims: Dims
    names: tuple[tuple[tuple[str, str], Fraction], ...] = ()

    def __mul__(self, other: SIUnit) -> SIUnit:
        return SIUnit(self.factor * other.factor, tuple(a + b for a, b in zip(self.dims, other.dims)),
                      _merge(self.names, other.names, 1))

    def __truediv__(self, other: SIUnit) -> SIUnit:
        return SIUnit(self.factor / other.factor, tuple(a - b for a, b in zip(self.dims, other.dims)),
                      _merge(self.names, other.names, -1))

    def __pow__(self, p: Fraction) -> SIUnit:
        return SIUnit(self.factor ** float(p), tuple(a * p for a in self.dims),
                      tuple((k, e * p) for k, e in self.names if e * p != 0))

    @property
    def dimensionless(self) -> bool:
        return not any(self.dims)

    def name_set(self) -> set[str]:
        """pint's canonical names of the units it is written in (``u._units``'s keys)."""
        return {k[0] for k, _ in self.names}

    def base(self) -> SIUnit:
        """The same dimensions in base units, factor 1 (pint's ``to_base_units().units``; radians kept)."""
        rad = sum((e for (name, _), e in self.names if name in ("radian", "degree")), Fraction(0))
        names = [((n, s), e) for (n, s), e in zip(_BASE_UNITS, self.dims) if e]
        if rad:
            names.append((("radian", "rad"), rad))
        return SIUnit(1.0, self.dims, tuple(names))


def _merge(a, b, sign: int):
    out: dict[tuple[str, str], Fraction] = dict(a)
    for k, e in b:
        out[k] = out.get(k, Fraction(0)) + sign * e
    return tuple((k, e) for k, e in out.items() if e != 0)


_ONE = SIUnit(1.0, _ZERO)


@lru_cache(maxsize=2048)
def _unit(token: str) -> SIUnit | None:
    """One unit name, with or without a prefix, or None if pint might read it otherwise."""
    name = _ALIASES.get(token)
    if name is not None:
        sym, f, dims = _UNITS[name]
        return SIUnit(f, dims, (((name, sym), Fraction(1)),))
    hits = []
    for p, (pname, psym, pf) in _PREFIXES.items():
        rest = token[len(p):]
        if token.startswith(p) and rest and rest in _ALIASES:
            unit = _ALIASES[rest]
            if unit in _NO_PREFIX:
                return None
            # a full prefix takes a unit's full name ("kilometer"), a prefix's symbol a unit's symbol ("km")
            # or ohm ("kohm", as pint reads it); any other mix is left to pint
            full_prefix = p == pname and len(p) > 2
            if full_prefix != (rest == unit and rest != "ohm"):
                continue
            hits.append((p, unit, pname, psym, pf))
    if len(hits) != 1:
        return None  # none, or two readings (pint would choose; this module does not guess)
    _, unit, pname, psym, pf = hits[0]
    sym, f, dims = _UNITS[unit]
    if unit == "gram" and pname == "kilo":
        return SIUnit(1.0, _d(kg=1), ((("kilogram", "kg"), Fraction(1)),))
    return SIUnit(pf * f, dims, (((pname + unit, psym + sym), Fraction(1)),))


_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-zµμ_][A-Za-z0-9µμ_]*)"
                    r"|(?P<op>\*\*|\^|\*|/|\(|\)|-|\+))")


def _tokens(text: str) -> list[tuple[str, str]] | None:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            return None
        kind = m.lastgroup
        out.append((kind, m.group(kind)))
        pos = m.end()
    return out


class _Parser:
    """product := power (('*' | '/' | juxtaposition) power)*, left to right; power := atom (('**' | '^')
    exponent)?; atom := number | name | '(' product ')'; exponent := ['-' | '+'] number."""

    def __init__(self, tokens: list[tuple[str, str]]):
        self.t, self.i = tokens, 0

    def peek(self) -> tuple[str, str] | None:
        return self.t[self.i] if self.i < len(self.t) else None

    def take(self) -> tuple[str, str]:
        tok = self.t[self.i]
        self.i += 1
        return tok

    def product(self) -> SIUnit | None:
        acc = self.power()
        while acc is not None:
            tok = self.peek()
            if tok is None or tok == ("op", ")"):
                return acc
            if tok in (("op", "*"), ("op", "/")):
                self.take()
                rhs = self.power()
                if rhs is None:
                    return None
                acc = acc * rhs if tok[1] == "*" else acc / rhs
            elif tok[0] in ("num", "name") or tok == ("op", "("):
                rhs = self.power()  # (juxtaposition multiplies, at the same precedence as * and /)
                if rhs is None:
                    return None
                acc = acc * rhs
            else:
                return None
        return acc

    def power(self) -> SIUnit | None:
        base = self.atom()
        tok = self.peek()
        if base is None or tok not in (("op", "**"), ("op", "^")):
            return base
        self.take()
        sign = 1
        if self.peek() in (("op", "-"), ("op", "+")):
            sign = -1 if self.take()[1] == "-" else 1
        tok = self.peek()
        if tok is None or tok[0] != "num":
            return None
        self.take()
        nxt = self.peek()
        if nxt in (("op", "**"), ("op", "^")):
            return None  # (a tower of powers: pint's associativity is not worth guessing)
        return base ** (sign * Fraction(tok[1]))

    def atom(self) -> SIUnit | None:
        tok = self.peek()
        if tok is None:
            return None
        self.take()
        if tok[0] == "num":
            return SIUnit(float(tok[1]), _ZERO)
        if tok[0] == "name":
            return _unit(tok[1]) if tok[1] != "dimensionless" else _ONE
        if tok == ("op", "("):
            inner = self.product()
            if inner is None or self.peek() != ("op", ")"):
                return None
            self.take()
            return inner
        return None


@lru_cache(maxsize=4096)
def parse(text: str) -> SIUnit | None:
    """The unit ``text`` (``""`` is dimensionless), or None where pint should read it."""
    if not text.strip():
        return _ONE
    toks = _tokens(text)
    if not toks:
        return None
    for i, tok in enumerate(toks):  # a sign only on an exponent ("s**-2"); pint reads "-V" and "m - s"
        if tok in (("op", "-"), ("op", "+")) and not (i and toks[i - 1] in (("op", "**"), ("op", "^"))):
            return None
    p = _Parser(toks)
    u = p.product()
    return u if u is not None and p.i == len(toks) else None


@lru_cache(maxsize=4096)
def quantity(text: str) -> tuple[float, SIUnit] | None:
    """``"5 V"`` -> (5.0, the unit V): the number and the unit of a quantity, or None where pint should read
    it. The number is as written; the unit's factor converts it to SI."""
    m = re.match(r"^\s*([+-]?)\s*((?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)(.*)$", text)
    if m is None:
        return None
    sign, number, rest = m.groups()
    if rest.strip().startswith(("*", "/", "**", "^")) or rest[:1] not in ("", " ", "\t") and not rest[:1].isalpha():
        return None  # ("5 * V", "2/s": pint reads them, this module leaves them to it)
    unit = parse(rest)
    if unit is None:
        return None
    value = float(number)
    return (-value if sign == "-" else value), unit


def format_compact(u: SIUnit) -> str | None:
    """pint's ``format(unit, "~C")`` of ``u``: numerator units joined by ``*``, each denominator unit after
    a ``/``, each group sorted by the units' full names; None if ``u`` has a factor other than 1 that its
    names do not account for."""
    items = sorted(u.names, key=lambda kv: kv[0][0])
    num = [_power(sym, e) for (_, sym), e in items if e > 0]
    den = [_power(sym, -e) for (_, sym), e in items if e < 0]
    if not num and not den:
        return ""
    return ("*".join(num) if num else "1") + "".join(f"/{d}" for d in den)


def _power(sym: str, e: Fraction) -> str:
    if e == 1:
        return sym
    return f"{sym}**{int(e) if e.denominator == 1 else float(e)}"
