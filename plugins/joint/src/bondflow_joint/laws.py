"""Laws given as text: expressions of time, of parameters given by keyword and of the motion of a point.

The loads (:class:`~bondflow_joint.forces.Torque`, :class:`~bondflow_joint.forces.Force`) and the
prescribed motions (:mod:`bondflow_joint.sources`) read their laws here, with one set of rules:

- a law is a number (SI) or a text: an expression of ``t`` [s], of the component's parameters named in
  it and given by keyword, of the names the component offers (the motion of its point: ``vx``,
  ``vy`` [m/s], ``w`` [rad/s], ``x``, ``y`` [m], ``theta`` [rad]) and of quantities written inline in
  pint's syntax (``0.4 rad/s**2 * t**2``; the rule is :data:`bondflow.units.INLINE_RULE`);
- a parameter given with a unit (``Omega = "6 rad/s"``) keeps it (it is declared in the SI unit of the
  value given, so ``set_param`` converts to it); one given as a plain number is SI of unknown unit;
- where every parameter of a law has a unit (or it has none), the law's unit is checked against what
  it sets (a torque in N m, an angle in rad); a law with a plain-number parameter is not checked, nor
  one that is a plain number ("0": SI);
- the times where a prescribed motion's law has a corner (a ``Piecewise`` condition or a
  ``Heaviside``, ``Abs``, ``sign``, ``Min`` or ``Max`` argument that is linear in t) are the
  component's stop times, so the solver lands on them instead of stepping across (a load's corners
  are not: a kink in a force is one the step control handles, and a stop time restarts the run at
  order 1 from a small first step, which a stiff flexible model pays for in thousands of steps).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any
from collections.abc import Iterable, Mapping

import numpy as np
import pint
import sympy

from bondflow import ModelError, Param
from bondflow.units import INLINE_RULE, InlineQuantity, UnitError, expression_unit, inline_quantities, parse_unit, ureg

T = sympy.Symbol("t", real=True)

#: names a law may call (beside sympy's own, which sympify knows)
FUNCTION_NAMES = {"sin", "cos", "tan", "exp", "log", "sqrt", "atan2", "asin", "acos", "atan", "sinh", "cosh", "tanh",
                  "Abs", "abs", "sign", "Min", "Max", "min", "max", "Heaviside", "Piecewise", "pi"}


def _sym(name: str) -> sympy.Symbol:
    return sympy.Symbol(name, real=True)


@dataclass(frozen=True)
class Law:
    """One law: ``key`` (what it sets), ``text`` (as given), ``expr`` (sympy, SI, in t, parameters and
    motion names) and ``corners`` (the times of its corners, as expressions of the parameters)."""

    key: str
    text: str
    expr: sympy.Expr
    corners: tuple[sympy.Expr, ...]
    #: the quantities written inline, each a parameter of the component (``<key>_q<k>``, SI): the
    #: equations then carry their units, which the contract kit's dimension check reads
    inline: tuple[InlineQuantity, ...] = ()


def law_parameters(where: str, values: dict[str, Any], reserved: Iterable[str],
                   taken: Iterable[str] = ()) -> dict[str, str | None]:
    """The law parameters among ``values`` (every key not in ``reserved``, the component's own settable
    names) -> the SI unit of the value given (None for a plain number: SI of unknown unit). Checks that
    each is a number or a quantity and is not one of the names ``taken`` by the component."""
    out: dict[str, str | None] = {}
    reserved, taken = set(reserved), set(taken)
    for name, v in values.items():
        if name in reserved:
            continue
        if name in taken:
            raise ModelError(f"{where}: {name!r} is the component's own name ({', '.join(sorted(taken))} are); "
                             f"give the law parameter another name")
        if not name.isidentifier() or name == "t" or name in FUNCTION_NAMES:
            raise ModelError(f"{where}: {name!r} cannot name a law parameter (t and function names are taken)")
        if isinstance(v, bool):
            raise ModelError(f"{where}: parameter {name!r}: expected a number or a quantity, got {v!r}")
        if isinstance(v, (int, float)):
            out[name] = None
            continue
        try:
            q = ureg.Quantity(v) if isinstance(v, str) else v
            out[name] = str(q.to_base_units().units) if isinstance(q, pint.Quantity) else None
        except Exception as exc:  # noqa: BLE001 - pint raises several kinds
            raise ModelError(f"{where}: parameter {name!r}: cannot read {v!r} as a number or a quantity: {exc}") \
                from None
    return out


def declared(params: Mapping[str, str | None]) -> list[Param]:
    """The law parameters as declarations (unit: that of the value given, "" for a plain number)."""
    return [Param(n, u or "", None, "law parameter (given by keyword; SI, or in the unit it was given in)")
            for n, u in params.items()]


def _corners(expr: sympy.Expr) -> tuple[sympy.Expr, ...]:
    """Times where ``expr`` has a corner or a jump: zeros of the arguments of its switching functions
    that are linear in t (as expressions of the parameters)."""
    args: list[sympy.Expr] = []
    for rel in expr.atoms(sympy.core.relational.Relational):
        args.append(rel.lhs - rel.rhs)
    for f in expr.atoms(sympy.Heaviside, sympy.Abs, sympy.sign):
        args.append(f.args[0])
    for f in expr.atoms(sympy.Min, sympy.Max):
        args += [a - b for i, a in enumerate(f.args) for b in f.args[i + 1:]]
    out = []
    for g in args:
        if not g.has(T):
            continue
        try:
            poly = sympy.Poly(sympy.expand(g), T)
        except sympy.PolynomialError:
            continue  # not polynomial in t: no corner found (documented)
        if poly.degree() == 1:
            a, b = poly.all_coeffs()
            out.append(sympy.simplify(-b / a))
    return tuple(dict.fromkeys(out))


def parse_law(where: str, key: str, value: Any, *, target: str, params: Mapping[str, str | None],
              motion: Mapping[str, str] | None = None) -> Law:
    """Read the law ``key = value`` of component ``where``.

    ``target``: the SI unit of what it sets (checked where the units are known); ``params``: the law
    parameters and their units (:func:`law_parameters`); ``motion``: names of the point's motion the
    law may use, with their units. Raises :class:`ModelError` naming the component, the law and what
    was expected.
    """
    motion = dict(motion or {})
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ModelError(f"{where}: {key} must be a number (SI) or an expression of t (a string), got {value!r}")
    if isinstance(value, (int, float)):
        if not np.isfinite(value):
            raise ModelError(f"{where}: {key} = {value!r} is not finite")
        return Law(key, repr(value), sympy.Float(float(value)), ())
    text = value
    try:
        rewritten, literals = inline_quantities(text, reserved={*params, *motion, *FUNCTION_NAMES},
                                                 prefix=f"{key}_q")
    except UnitError as exc:
        raise ModelError(f"{where}: {key} = {text!r}: {exc}") from None
    names = {"t": T, **{n: _sym(n) for n in (*params, *motion)}, **{q.name: _sym(q.name) for q in literals}}
    try:
        expr = sympy.sympify(rewritten, locals={**names, "abs": sympy.Abs, "min": sympy.Min, "max": sympy.Max})
    except (sympy.SympifyError, SyntaxError, TypeError, AttributeError) as exc:
        raise ModelError(f"{where}: cannot read the law {key} = {text!r}: {exc}") from None
    if not isinstance(expr, sympy.Expr):
        raise ModelError(f"{where}: the law {key} = {text!r} is not an expression of t")
    unknown = sorted(str(x) for x in expr.free_symbols if str(x) not in names)
    if unknown:
        offered = ", ".join(sorted(motion)) or "none"
        raise ModelError(f"{where}: the law {key} = {text!r} uses {unknown}; a law may use t, the parameters given by "
                         f"keyword ({', '.join(params) or 'none'}), the motion of its point ({offered}) and "
                         f"quantities written inline (0.4 rad/s**2)")
    used = {str(x) for x in expr.free_symbols}
    # checked where the units are known: every parameter it names has one, and it has something with a
    # unit (t, a motion, a quantity written inline, a parameter): a plain number ("0") is SI
    if used and all(params[n] is not None for n in used & set(params)):
        units = {T: "s", **{_sym(n): (params[n] or "") for n in used & set(params)},
                 **{_sym(n): u for n, u in motion.items() if n in used},
                 **{_sym(q.name): q.unit for q in literals}}
        try:
            got = expression_unit(expr, units)
        except pint.DimensionalityError as exc:
            raise ModelError(f"{where}: the law {key} = {text!r} mixes units ({exc}); {INLINE_RULE}") from None
        except Exception:  # noqa: BLE001 - a function pint cannot carry units through: not checked
            got = None
        if got is not None and got.dimensionality != parse_unit(target).dimensionality:
            shown = f"{got.to_base_units().units:~P}" or "dimensionless"
            raise ModelError(f"{where}: the law {key} = {text!r} is in {shown}, expected {target} "
                             f"({INLINE_RULE})")
    return Law(key, text, expr, _corners(expr), tuple(literals))


def add_inline_parameters(laws: Iterable[Law], params: dict[str, str | None], values: dict[str, Any]) -> None:
    """Declare the quantities written inline in ``laws`` as law parameters (``params``: name -> SI unit)
    with their SI values (``values``, the component's keyword values)."""
    for law in laws:
        for q in law.inline:
            params[q.name] = q.unit
            values[q.name] = q.value


def law_stop_times(laws: Iterable[Law], p: Mapping[str, float], t0: float, t_end: float) -> list[float]:
    """The corners of ``laws`` in (t0, t_end] at the parameter values ``p`` (SI, by name)."""
    out = []
    for law in laws:
        for c in law.corners:
            try:
                v = float(c.xreplace({_sym(k): sympy.Float(x) for k, x in p.items()}))
            except (TypeError, ValueError):
                continue
            if np.isfinite(v) and t0 < v <= t_end:
                out.append(v)
    return out


def motion_of_port(port: Any, names: Iterable[str]) -> dict[sympy.Symbol, Any]:
    """Substitutions of the velocity names a law used by the port's flows (vx, vy, w -> f[0], f[1], f[2])."""
    flows = {"vx": port.f[0], "vy": port.f[1], "w": port.f[2]}
    return {_sym(n): flows[n] for n in names if n in flows}
