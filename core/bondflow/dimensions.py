"""Dimensional analysis of a component's equations, with pint (what the contract kit checks).

Every symbol of a component's equations has a declared unit: a port's effort and flow from its domain
(pair by pair for a vector port), a signal's, a parameter's, a state's and a variable's from their
declarations (placeholders ``{p.e}`` filled from the port's domain), a state's derivative the state's unit
per second, time seconds, a mode none. :func:`equation_dimensions` walks each residual from the leaves up
and gives every subexpression its dimension, pint's (``UnitsContainer``, e.g. ``[mass] * [length] ** 2 /
[time] ** 3`` for a power). A sum must have one dimension in all its terms (the residual is a sum too: a
residual ``e - R f`` compares the dimensions of ``e`` and ``R f``); the argument of ``exp``, ``log``,
``sin`` and the other transcendental functions must be dimensionless, as must an exponent that is not a
number; ``atan2``, ``Min``, ``Max`` and the branches of a ``Piecewise`` take one dimension, the two sides of
a comparison too; ``Abs`` keeps its argument's, ``sign`` and ``Heaviside`` give none. A function bondflow
does not know (a law of the author's own) is not looked into: its value fits any dimension (the check
says it skipped it). An exponent that is a parameter (a polytropic ``V**n``) multiplies the exponents of the
base's dimensions symbolically, so ``V0**n * V**(1 - n)`` is a volume.

A residual that a mode switches between two laws (``on*(v - Ron*i) + (1 - on)*(i - Goff*v)``, a diode) is
not homogeneous as written, but each law is: an equation with dimensionless modes is checked with each
mode set to 0 and to 1 (every combination, up to four modes), so each law is checked on its own.

A failure names the equation, the two terms (or the function and its argument) and their dimensions,
each also as a unit (``W``, ``W/m``), so that the declaration to fix can be found. :func:`port_power`
checks that a port's effort times flow is a power. Angles count as dimensionless (pint's radian).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["DimensionError", "Dim", "symbol_dimensions", "equation_dimensions", "dimension_of", "port_power",
           "describe_dimension"]


class DimensionError(Exception):
    """An expression whose parts disagree in dimension; ``str()`` says where and how."""


@dataclass(frozen=True)
class _Any:
    """The dimension of what the analysis cannot see into (a function of the author's): fits any."""

    what: str


@dataclass(frozen=True)
class Dim:
    """A dimension: base dimension (pint's names, ``[length]``) -> exponent, a sympy number or, for a
    power whose exponent is a parameter, an expression of it."""

    exps: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def of_pint(cls, dims: Any) -> Dim:
        import sympy

        return cls(tuple(sorted((k, sympy.nsimplify(v)) for k, v in dims.items() if v)))

    def __mul__(self, other: Dim) -> Dim:
        return self._combine(other, 1)

    def __truediv__(self, other: Dim) -> Dim:
        return self._combine(other, -1)

    def _combine(self, other: Dim, sign: int) -> Dim:
        import sympy

        out = dict(self.exps)
        for k, v in other.exps:
            out[k] = sympy.simplify(out.get(k, 0) + sign * v)
        return Dim(tuple(sorted((k, v) for k, v in out.items() if v != 0)))

    def __pow__(self, p: Any) -> Dim:
        import sympy

        return Dim(tuple((k, e) for k, e in ((k, sympy.simplify(v * p)) for k, v in self.exps) if e != 0))

    def __bool__(self) -> bool:
        return bool(self.exps)

    def numeric(self) -> bool:
        return all(v.is_Number for _, v in self.exps)

    def to_pint(self) -> Any:
        from pint.util import UnitsContainer

        return UnitsContainer({k: (int(v) if v.is_Integer else float(v)) for k, v in self.exps})


def _registry():
    from .units import _registry as reg

    return reg()


def _dims(unit: str) -> Dim:
    """The dimension of an SI unit string, as pint reads it (raises on a unit pint cannot read)."""
    from .units import parse_unit

    return Dim.of_pint(parse_unit(unit).dimensionality)


def describe_dimension(dim: Any) -> str:
    """``"[mass] * [length] ** 2 / [time] ** 3 (W)"``: pint's dimensionality and, where there is one, the SI
    unit of that dimension (a named one, or the base units)."""
    if isinstance(dim, _Any):
        return f"any (the value of {dim.what})"
    if not dim:
        return "dimensionless"
    if not dim.numeric():
        return " * ".join(f"{k} ** ({v})" for k, v in dim.exps)
    from .units import _named_by_dimension, simplify_unit

    dim = dim.to_pint()
    named = _named_by_dimension().get(dim)
    if named is None:
        ureg = _registry()
        base = ureg.Quantity(1.0, " * ".join(f"({_BASE_UNIT[k]})**({v})" for k, v in dim.items())).units
        named = simplify_unit(str(base))
    return f"{dim} ({named})"


_BASE_UNIT = {"[length]": "m", "[mass]": "kg", "[time]": "s", "[current]": "A", "[temperature]": "K",
              "[substance]": "mol", "[luminosity]": "cd"}


def symbol_dimensions(comp: Any, s: Any, sizes: tuple[int, ...], domain: str) -> dict[Any, Any]:
    """Symbol of ``s`` (the component's :class:`~bondflow.components.Symbols`) -> its dimension; generic
    ports take ``domain``. A unit with a placeholder that cannot be filled (a vector port's) is left out
    (its symbol fits any dimension)."""
    from .ports import DOMAINS, Power
    from .units import fill_placeholders

    out: dict[Any, Any] = {s.t: _dims("s")}
    units: dict[str, tuple[str, str]] = {}
    for spec, size in zip(comp.port_specs(), sizes):
        if isinstance(spec, Power):
            d = DOMAINS[spec.domain or domain]
            ps = getattr(s, spec.name)
            es = ps.e if size > 1 else (ps.e,)
            fs = ps.f if size > 1 else (ps.f,)
            for i, (e, f) in enumerate(zip(es, fs)):
                out[e], out[f] = _dims(d.effort_units[i]), _dims(d.flow_units[i])
            if size == 1:
                units[spec.name] = (d.effort_units[0], d.flow_units[0])
    for spec in comp.port_specs():
        if not isinstance(spec, Power):
            filled = fill_placeholders(spec.unit, units)
            if "{" not in filled:
                out[getattr(s, spec.name)] = _dims(filled)
    for decls, syms in ((comp.active_parameters(), s.params), (comp.active_states(), s.state_symbols),
                        (comp.active_variables(), [getattr(s, v.name) for v in comp.active_variables()])):
        for decl, sym in zip(decls, syms):
            filled = fill_placeholders(decl.unit, units)
            if "{" not in filled:
                out[sym] = _dims(filled)
    for x, dx in zip(s.state_symbols, s.derivatives):
        if x in out:
            out[dx] = out[x] / _dims("s")
    for m, decl in zip(s.modes, comp.modes):
        out[m] = _dims(getattr(decl, "unit", "") or "")
    for name in comp.unchecked_dimensions():
        sym = getattr(s, name, None)
        out.pop(sym, None)  # (left out: it fits any dimension)
    return out


#: functions whose argument must be dimensionless and whose value is
_TRANSCENDENTAL = ("exp", "log", "sin", "cos", "tan", "cot", "sec", "csc", "asin", "acos", "atan", "acot",
                   "sinh", "cosh", "tanh", "coth", "asinh", "acosh", "atanh", "erf", "erfc", "gamma", "loggamma")


class _Walker:
    def __init__(self, dims: dict[Any, Any], show: Any, params: set[Any] = frozenset()):
        import sympy

        self.sp = sympy
        self.dims = dims
        self.show = show  # expression -> readable text
        self.params = set(params)
        self.skipped: list[str] = []
        self.one = Dim()

    def same(self, parts: list[tuple[Any, Any]], what: str) -> Any:
        """The one dimension of ``parts`` ((expression, dimension) pairs), or a DimensionError."""
        known = [(e, d) for e, d in parts if not isinstance(d, _Any)]
        for e, d in known[1:]:
            if d / known[0][1]:
                e0, d0 = known[0]
                raise DimensionError(f"{what}: expected {describe_dimension(d0)}, as {self.show(e0)} has, but "
                                     f"{self.show(e)} is {describe_dimension(d)}")
        return known[0][1] if known else parts[0][1]

    def dimensionless(self, arg: Any, what: str) -> None:
        d = self.of(arg)
        if not isinstance(d, _Any) and d:
            raise DimensionError(f"{what}: {self.show(arg)} must be dimensionless; it is {describe_dimension(d)}")

    def of(self, e: Any) -> Any:
        sp = self.sp
        if e in self.dims:
            return self.dims[e]
        if e.is_Number and e == 0:
            return _Any("0")  # (zero has every dimension: x >= 0, a branch that is 0)
        if e.is_Number or e.is_NumberSymbol or e in (sp.true, sp.false) or isinstance(e, sp.logic.boolalg.BooleanAtom):
            return self.one
        if e.is_Symbol:
            return _Any(str(e))
        if isinstance(e, sp.Add):
            return self.same([(a, self.of(a)) for a in e.args], f"the terms of {self.show(e)} disagree")
        if isinstance(e, sp.Mul):
            out: Any = self.one
            for a in e.args:
                d = self.of(a)
                if isinstance(d, _Any):
                    return d
                out = out * d
            return out
        if isinstance(e, sp.Pow):
            base, exp = e.args
            d = self.of(base)
            if not exp.is_Number:
                # an exponent of parameters (and numbers) scales the base's dimension symbolically; one of
                # unknowns must leave the base dimensionless
                self.dimensionless(exp, f"the exponent of {self.show(e)}")
                if exp.free_symbols - self.params and not isinstance(d, _Any) and d:
                    raise DimensionError(f"the base of {self.show(e)}, raised to a power that varies, must be "
                                         f"dimensionless; it is {describe_dimension(d)}")
            return d if isinstance(d, _Any) else d ** exp
        name = type(e).__name__
        if name in _TRANSCENDENTAL:
            for a in e.args:
                self.dimensionless(a, f"the argument of {name} in {self.show(e)}")
            return self.one
        if name == "atan2":
            self.same([(a, self.of(a)) for a in e.args], f"the two arguments of {self.show(e)} disagree")
            return self.one
        if name in ("Min", "Max"):
            return self.same([(a, self.of(a)) for a in e.args], f"the arguments of {self.show(e)} disagree")
        if name == "Abs":
            return self.of(e.args[0])
        if name in ("sign", "Heaviside"):
            self.of(e.args[0])
            return self.one
        if name == "DiracDelta":
            d = self.of(e.args[0])
            return d if isinstance(d, _Any) else d ** -1
        if isinstance(e, sp.Piecewise):
            for _, cond in e.args:
                self.of(cond)
            return self.same([(v, self.of(v)) for v, _ in e.args], f"the branches of {self.show(e)} disagree")
        if isinstance(e, sp.core.relational.Relational):
            self.same([(a, self.of(a)) for a in e.args], f"the two sides of {self.show(e)} disagree")
            return self.one
        if isinstance(e, (sp.And, sp.Or, sp.Not, sp.Xor)):
            for a in e.args:
                self.of(a)
            return self.one
        # a function of the author's (or one sympy keeps unevaluated): not looked into
        self.skipped.append(self.show(e))
        return _Any(self.show(e))


def equation_dimensions(eqs: list[Any], dims: dict[Any, Any], show: Any = str, modes: list[Any] | tuple = (),
                        params: set[Any] | frozenset = frozenset()) -> tuple[list[Any], list[str]]:
    """The dimension of each residual of ``eqs`` (a residual equates its terms, so a sum's terms must
    agree), and the functions it could not look into. ``modes``: the symbols of dimensionless modes (an
    equation with some is checked with each at 0 and at 1); ``params``: the parameter symbols (which may
    be exponents). Raises :class:`DimensionError` naming the equation (1-based, as the author wrote
    them), the parts and their dimensions."""
    import itertools

    import sympy

    w = _Walker(dims, show, params)
    out = []
    for i, e in enumerate(eqs):
        mine = sorted((m for m in modes if m in e.free_symbols), key=str)
        if len(mine) <= 4:
            combos = list(itertools.product((0, 1), repeat=len(mine)))
        else:  # (all off, all on, each alone on: every term is kept in one of them)
            combos = [(0,) * len(mine), (1,) * len(mine)] + [tuple(int(j == k) for j in range(len(mine)))
                                                              for k in range(len(mine))]
        dim: Any = None
        for combo in combos:
            case = e.xreplace(dict(zip(mine, map(sympy.Integer, combo)))) if mine else e
            if case == 0:
                continue
            try:
                dim = w.of(case)
            except DimensionError as exc:
                at = f" with {', '.join(f'{m} = {v}' for m, v in zip(mine, combo))}" if mine else ""
                raise DimensionError(f"equation {i + 1} ({show(e)} = 0){at} is not dimensionally homogeneous: "
                                     f"{exc}") from None
        out.append(dim)
    return out, w.skipped


def dimension_of(expr: Any, dims: dict[Any, Any], show: Any = str, params: set[Any] | frozenset = frozenset()) -> Any:
    """The dimension of one expression (DimensionError if its parts disagree)."""
    return _Walker(dims, show, params).of(expr)


def port_power(domain: Any) -> list[str]:
    """Problems of a domain whose effort times flow is not a power, pair by pair (none if all are)."""
    watt = _dims("W")
    out = []
    for i, (e, f) in enumerate(zip(domain.effort_units, domain.flow_units)):
        d = _dims(f"({e or '1'})*({f or '1'})")
        if d / watt:
            pair = f" pair {i} ({domain.effort_names[i]}, {domain.flow_names[i]})" if domain.size > 1 else ""
            out.append(f"domain {domain.name!r}{pair}: effort [{e}] times flow [{f}] is {describe_dimension(d)}, "
                       f"not a power: expected {describe_dimension(watt)}")
    return out
