"""What a scene records: variables by dotted name and expressions of them, with units.

:class:`OutputPlan` resolves the names of ``[outputs]`` against a compiled
DAE once; :meth:`OutputPlan.columns` turns rows of the solution (the needed
variables only) into the recorded columns, vectorised over a chunk of rows.

An expression of arithmetic and the listed functions on variables, parameters and t, whose units
:mod:`bondflow.si` reads, is resolved without sympy or pint (:func:`_fast_column`): Python's own parser
reads it, numpy evaluates it, and its unit is worked out on :mod:`bondflow.si`'s units, by the rules pint
applies to quantities. Anything else, and every expression the fast way has doubts about (a constant
part that is not a finite real number, a unit it cannot read, units that do not match), takes the
sympy and pint way, which says what is wrong. Both give the same columns and units.
"""

from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from ..components import did_you_mean
from ..dae import DIFFERENTIAL
from ..units import INLINE_RULE, UnitError, inline_quantities, simplify_unit
from .schema import SceneError, SceneSpec

_DOTTED = re.compile(r"(?<![\w.])([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)")
#: the functions an expression may call (sympy's names), and pi
FUNCTION_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "atan2", "Min", "Max", "asin", "acos", "atan", "sinh",
                  "cosh", "tanh", "abs")
#: names an expression may not take: the time column and the .npz's own arrays
RESERVED = ("t", "names", "units", "status", "message", "run_id")


def _functions() -> dict[str, Any]:
    import sympy

    out = {name: getattr(sympy, name) for name in FUNCTION_NAMES if name != "abs"}
    out["abs"] = sympy.Abs
    out["pi"] = sympy.pi
    return out


def __getattr__(name: str) -> Any:
    # PEP 562: FUNCTIONS (sympy's functions by name) needs sympy, which only the slow way imports
    if name == "FUNCTIONS":
        return _functions()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _LazySymbolic:
    """An expression's (sympy expression, [t, *its variables' symbols]), parameters substituted, made when
    first unpacked (bondflow.analysis differentiates it; a run does not need it, nor sympy)."""

    def __init__(self, text: str, names: list[str], consts: dict[str, float]):
        self._args = (text, names, consts)
        self._value: tuple | None = None

    def __iter__(self):
        if self._value is None:
            import sympy

            text, names, consts = self._args
            t = sympy.Symbol("t", real=True)
            syms = {n: sympy.Symbol(n, real=True) for n in names}
            expr = sympy.sympify(text, locals={**_functions(), "t": t, **syms})
            expr = expr.subs({sympy.Symbol(k, real=True): v for k, v in consts.items()})
            self._value = (expr, [t, *(syms[n] for n in names if n not in consts)])
        return iter(self._value)


@dataclass
class Column:
    """A recorded column: ``name``, ``unit`` (SI string), and either a variable (index into the DAE's y,
    sign) or an expression (a numpy function of the needed variables)."""

    name: str
    unit: str
    index: int = -1
    sign: int = 1
    func: object = None
    args: tuple[int, ...] = ()  # positions of the expression's inputs in OutputPlan.needed
    #: an expression's (sympy expression, [t, *its variables' symbols]), parameters substituted: what
    #: bondflow.analysis differentiates for an output's exact gradient
    symbolic: object = None
    #: for a DAE that eliminated some variables (:class:`bondflow.compile.eliminate.ReducedDAE`): each input
    #: of ``func`` as (positions in OutputPlan.needed, weights), its value the weighted sum (an eliminated
    #: variable is a linear combination of kept unknowns); None where every input is one unknown
    mix: object = None


def _param(dae, path: str) -> tuple[float, str] | None:
    """(SI value, SI unit) of the parameter at ``path``, or None if there is none."""
    from ..units import fill_placeholders

    try:
        g, i, j = dae._param_slot(path)
    except KeyError:
        return None
    comp = dae.leaves[g.leaves[j]]
    decl = next((p for p in comp.active_parameters() if p.name == g.kernel.params[i]), None)
    unit = "" if decl is None else fill_placeholders(decl.unit, {
        name: (ds[j].effort_units[0], ds[j].flow_units[0]) for name, ds in g.port_domains.items()})
    return float(g.P[i, j]), simplify_unit(unit) if unit else ""


def _unit_of(q: Any) -> str:
    """The unit of an expression's value (a pint Quantity), by its dimension: a named SI unit where there
    is one (:func:`~bondflow.units.simplify_unit`); an energy is J (an expression's N*m is more often an
    energy than a torque: 0.5*k*x**2)."""
    from ..units import ureg

    dims = q.dimensionality
    if not dims:
        # an angle (pint keeps radian as a dimensionless base unit): say so, as an angle variable does
        return "rad" if str(q.to_base_units().units) == "radian" else ""
    if dims == ureg.Unit("J").dimensionality:
        return "J"
    return simplify_unit(str(q.to_base_units().units))


def _total(t: np.ndarray, value: np.ndarray) -> np.ndarray:
    """A recorded eliminated variable: its one input, the weighted sum (:attr:`Column.mix`)."""
    return value


def _inputs(idx: list[list[tuple[int, float]]], need: Any) -> tuple[tuple[int, ...], np.ndarray, Any]:
    """An expression's inputs from each variable's terms (:meth:`OutputPlan` ``lookup``): the positions in
    ``needed``, the signs, and the mix (:attr:`Column.mix`) where a variable is not one unknown."""
    plain = all(len(terms) == 1 and abs(terms[0][1]) == 1 for terms in idx)
    pos = tuple(need(terms[0][0]) if terms else 0 for terms in idx)
    signs = np.array([terms[0][1] if plain else 1.0 for terms in idx], dtype=float)
    mix = None if plain else [(tuple(need(i) for i, _ in terms), tuple(w for _, w in terms)) for terms in idx]
    return pos, signs, mix


class OutputPlan:
    """The columns a run records, resolved against ``dae``; ``needed``: DAE indices read per row."""

    def __init__(self, dae, spec: SceneSpec):
        src = spec.source
        out = spec.outputs
        self.columns: list[Column] = []
        needed: dict[int, int] = {}

        def need(i: int) -> int:
            return needed.setdefault(i, len(needed))

        def lookup(name: str, path, what: str) -> tuple[list[tuple[int, float]], str]:
            """The unknowns and weights whose sum is the variable ``name`` ([(index, sign)] for a kept one, the
            combination of kept unknowns for one the compiler eliminated), and its unit."""
            try:
                i, sgn = dae.lookup(name)
                return [(i, sgn)], dae.units[i]
            except KeyError:
                pass
            try:
                cols, weights = dae.combination(name)
                return list(zip(cols.tolist(), weights.tolist())), dae.unit_of(name)
            except (AttributeError, KeyError):
                states = [dae.names[i] for i in np.flatnonzero(dae.kinds == DIFFERENTIAL)][:8]
                known = getattr(dae, "full", dae).alias
                raise src.error(path, f"{what}: no variable {name!r} in the compiled scene"
                                      f"{did_you_mean(name, known)}; names are dotted paths to a port's e or "
                                      f"f (r.port.f), a state (c.q) or a signal (sine.y); states here: "
                                      f"{', '.join(states) or 'none'}") from None

        if out.record is None:
            record = [(dae.names[i], None) for i in np.flatnonzero(dae.kinds == DIFFERENTIAL)]
            if not record:
                record = [(n, None) for n in dae.names[:20]]
        else:
            record = out.record
        seen: set[str] = set()
        for name, path in record:
            if name in seen:
                raise src.error(path, f"record: {name!r} is listed twice")
            seen.add(name)
            terms, unit = lookup(name, path, "record")
            if len(terms) == 1 and abs(terms[0][1]) == 1:
                i, sgn = terms[0]
                need(i)
                self.columns.append(Column(name, unit, i, int(sgn)))
                continue
            pos = tuple(need(i) for i, _ in terms)  # (an eliminated variable: a sum of kept unknowns)
            self.columns.append(Column(name, unit, func=(_total, np.ones(1)), args=pos[:1],
                                       mix=[(pos, tuple(w for _, w in terms))]))
        for e in out.expressions:
            if e.name in RESERVED:
                raise src.error(e.path, f"expression {e.name!r}: the name is taken by the outputs themselves (the "
                                        f".npz holds {', '.join(RESERVED)}); choose another")
            if e.name in seen:
                raise src.error(e.path, f"expression {e.name!r}: the name is already recorded")
            seen.add(e.name)
            column = _fast_column(e, dae, lookup, need)
            if column is None:
                column = _slow_column(e, dae, src, lookup, need)
            self.columns.append(column)
        self.needed = np.array(sorted(needed, key=needed.get), dtype=np.int64)
        self.signs = np.ones(len(self.needed))
        for c in self.columns:
            if c.index >= 0:
                self.signs[needed[c.index]] = c.sign
        self._pos = needed
        self.names = [c.name for c in self.columns]
        self.units = [c.unit for c in self.columns]

    def columns_of(self, t: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Recorded columns (m, k) from times (m,) and rows (m, len(needed)) of raw DAE values."""
        out = np.empty((len(t), len(self.columns)))
        for j, c in enumerate(self.columns):
            if c.index >= 0:
                out[:, j] = c.sign * rows[:, self._pos[c.index]]
            else:
                f, signs = c.func
                if c.mix is None:
                    vals = [rows[:, p] * s for p, s in zip(c.args, signs)]
                else:
                    vals = [rows[:, list(ps)] @ np.asarray(ws, dtype=float) if ps else np.zeros(len(t))
                            for ps, ws in c.mix]
                out[:, j] = np.broadcast_to(np.asarray(f(t, *vals), dtype=float), (len(t),))
        return out


#: what the fast way evaluates: sympy's name -> numpy's (the inverse trigonometric functions, Min and Max
#: take the slow way: pint gives an arcsine a unit, radians, and takes Min and Max of quantities its own way)
_FAST_FUNCTIONS = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log", "sqrt": "sqrt",
                   "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "abs": "abs"}
_NEEDS_DIMENSIONLESS = {"sin", "cos", "tan", "exp", "log", "sinh", "cosh", "tanh"}


class _Doubt(Exception):
    """The fast way is not sure: the slow way decides (and says what is wrong, if anything is)."""


def _fast_column(e: Any, dae: Any, lookup: Any, need: Any) -> Column | None:
    """An expression's column without sympy or pint, or None where the slow way must decide (see the
    module doc). Its variables are looked up as the slow way does (with the same errors)."""
    from .. import si
    from ..units import _simplify_si

    dotted = list(dict.fromkeys(_DOTTED.findall(e.expr)))
    names = {d: f"_x{k}" for k, d in enumerate(dotted)}
    text = _DOTTED.sub(lambda m: names[m.group(1)], e.expr)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError):
        return None
    allowed = {"t", "pi", *names.values()}
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in allowed and node.id not in _FAST_FUNCTIONS:
            return None
        if not isinstance(node, (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Call, ast.Load,
                                 ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)):
            return None
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name) and node.func.id in _FAST_FUNCTIONS
                                               and len(node.args) == 1 and not node.keywords):
            return None
        if isinstance(node, ast.Constant) and (type(node.value) not in (int, float)
                                               or not math.isfinite(float(node.value)) or abs(node.value) > 1e300):
            return None
    consts: dict[str, float] = {}
    unit_of: dict[str, Any] = {"t": si.parse("s")}
    idx: list[list[tuple[int, float]]] = []
    variables: list[str] = []
    for d in dotted:
        par = None if d in getattr(dae, "full", dae).alias else _param(dae, d)
        if par is not None:  # a parameter: a constant of the run
            consts[names[d]] = par[0]
            unit_of[names[d]] = si.parse(par[1] or "")
            continue
        terms, unit = lookup(d, e.path, f"expression {e.name!r}")
        idx.append(terms)
        variables.append(names[d])
        unit_of[names[d]] = si.parse(unit or "")
    if any(u is None for u in unit_of.values()):
        return None
    try:
        unit = _fast_unit(tree.body, unit_of, consts)
        _check_constants(tree.body, consts)
    except _Doubt:
        return None
    if not unit.dims or all(x == 0 for x in unit.dims):
        derived = ""
    elif unit.dims == si.parse("J").dims:
        derived = "J"
    else:
        derived = _simplify_si(unit.base())
        if derived is None:
            return None
    if e.unit:
        given = si.parse(e.unit)
        if given is None or given.dims != unit.dims:
            return None  # (the slow way reads it with pint and says what does not match)
    func = _numpy_function(tree, e.name, variables, consts)
    pos, signs, mix = _inputs(idx, need)
    return Column(e.name, derived, func=(func, signs), args=pos, mix=mix,
                  symbolic=_LazySymbolic(text, list(names.values()), consts))


def _is_constant(node: ast.AST, consts: dict[str, float]) -> bool:
    return all(n.id in consts or n.id == "pi" or n.id in _FAST_FUNCTIONS
               for n in ast.walk(node) if isinstance(n, ast.Name))


def _constant_value(node: ast.AST, consts: dict[str, float]) -> float:
    """The value of a part made of numbers and parameters; _Doubt unless it is a finite real number."""
    env = {**consts, "pi": math.pi,
           **{k: getattr(math, v if v != "abs" else "fabs") for k, v in _FAST_FUNCTIONS.items()}}
    try:
        value = eval(compile(ast.Expression(node), "<constant>", "eval"), {"__builtins__": {}}, env)  # noqa: S307
    except (ArithmeticError, ValueError, TypeError):
        raise _Doubt from None
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _Doubt  # (complex, beyond double precision: the slow way says so)
    return float(value)


def _check_constants(node: ast.AST, consts: dict[str, float]) -> None:
    """Every constant part a finite real number, and no division by a constant zero."""
    if _is_constant(node, consts) and not isinstance(node, ast.Name):
        _constant_value(node, consts)
        return
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and _is_constant(node.right, consts):
        if _constant_value(node.right, consts) == 0.0:
            raise _Doubt
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.expr):
            _check_constants(child, consts)


def _fast_unit(node: ast.AST, unit_of: dict[str, Any], consts: dict[str, float]) -> Any:
    """The unit of ``node``'s value by pint's rules for quantities, on :mod:`bondflow.si`'s units."""
    from .. import si

    one = si.parse("")
    if isinstance(node, ast.Constant):
        return one
    if isinstance(node, ast.Name):
        return one if node.id == "pi" else unit_of[node.id]
    if isinstance(node, ast.UnaryOp):
        return _fast_unit(node.operand, unit_of, consts)
    if isinstance(node, ast.Call):
        arg = _fast_unit(node.args[0], unit_of, consts)
        name = node.func.id
        if name in _NEEDS_DIMENSIONLESS:
            if any(arg.dims):
                raise _Doubt
            return one
        return arg ** Fraction(1, 2) if name == "sqrt" else arg
    if isinstance(node, ast.BinOp):
        left = _fast_unit(node.left, unit_of, consts)
        if isinstance(node.op, ast.Pow):
            if not _is_constant(node.right, consts):
                if any(left.dims) or any(_fast_unit(node.right, unit_of, consts).dims):
                    raise _Doubt
                return one
            exponent = _constant_value(node.right, consts)
            return left ** Fraction(exponent).limit_denominator(1000) if left.names or any(left.dims) else left
        right = _fast_unit(node.right, unit_of, consts)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            if left.dims != right.dims:
                raise _Doubt  # (pint's DimensionalityError: the slow way says the expression mixes units)
            return left
        return left * right if isinstance(node.op, ast.Mult) else left / right
    raise _Doubt


class _ToNumpy(ast.NodeTransformer):
    def __init__(self, consts: dict[str, float]):
        self.consts = consts

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.consts:
            return ast.Constant(self.consts[node.id])
        if node.id == "pi":
            return ast.Attribute(ast.Name("numpy", ast.Load()), "pi", ast.Load())
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        node.func = ast.Attribute(ast.Name("numpy", ast.Load()), _FAST_FUNCTIONS[node.func.id], ast.Load())
        return node


def _numpy_function(tree: ast.Expression, name: str, variables: list[str], consts: dict[str, float]) -> Any:
    """``lambda t, _x0, ...: <the expression>`` on numpy arrays (parameters as numbers), compiled from the
    expression's own syntax tree (a traceback names the output)."""
    body = _ToNumpy(consts).visit(tree.body)
    args = ast.arguments(posonlyargs=[], args=[ast.arg("t"), *(ast.arg(v) for v in variables)], kwonlyargs=[],
                         kw_defaults=[], defaults=[])
    lam = ast.fix_missing_locations(ast.Expression(ast.Lambda(args, body)))
    return eval(compile(lam, f"<scene output {name}>", "eval"), {"numpy": np})  # noqa: S307 - the user's expression


def _slow_column(e: Any, dae: Any, src: Any, lookup: Any, need: Any) -> Column:
    """An expression's column by sympy and pint, which read anything and say what is wrong."""
    import pint
    import sympy
    from sympy.core.function import AppliedUndef
    from sympy.core.relational import Relational

    from ..units import ureg

    FUNCTIONS = _functions()
    t = sympy.Symbol("t", real=True)
    dotted = list(dict.fromkeys(_DOTTED.findall(e.expr)))
    syms = {d: sympy.Symbol(f"_x{k}", real=True) for k, d in enumerate(dotted)}
    text = _DOTTED.sub(lambda m: syms[m.group(1)].name, e.expr)
    try:  # quantities written inline ("0.4 rad/s**2"): constants with their units, like parameters
        text, literals = inline_quantities(text, reserved=FUNCTIONS)
    except UnitError as exc:
        raise src.error(e.path, f"expression {e.name!r}: {exc}") from None
    local = {**FUNCTIONS, "t": t, **{s.name: s for s in syms.values()},
             **{q.name: sympy.Symbol(q.name, real=True) for q in literals}}
    try:
        expr = sympy.sympify(text, locals=local)
    except (sympy.SympifyError, SyntaxError, TypeError, AttributeError, ValueError) as exc:
        why = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise src.error(e.path, f"expression {e.name!r}: cannot read {e.expr!r} as an expression: "
                                f"{why}") from None
    if not isinstance(expr, sympy.Expr) or isinstance(expr, Relational):  # (c.q > 1, a tuple, True)
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} is not a number-valued expression")
    undefined = sorted({type(f).__name__ for f in expr.atoms(AppliedUndef)})
    if undefined:
        raise src.error(e.path, f"expression {e.name!r}: unknown function {undefined[0]!r} in {e.expr!r}; an "
                                f"expression may use the functions "
                                f"{', '.join(sorted(k for k in FUNCTIONS if k != 'pi'))}")
    free = {str(x) for x in expr.free_symbols} - {"t", *(s.name for s in syms.values()), *(q.name for q in literals)}
    if free:
        bad = sorted(free)[0]
        raise src.error(e.path, f"expression {e.name!r}: unknown name {bad!r} in {e.expr!r}; an expression "
                                f"uses dotted names of variables (r.port.f) and parameters (r.R), t, "
                                f"numbers and the functions "
                                f"{', '.join(sorted(k for k in FUNCTIONS if k != 'pi'))}")
    idx = []
    units = []
    consts: dict[sympy.Symbol, float] = {}
    const_units: dict[sympy.Symbol, str] = {}
    for q in literals:
        consts[sympy.Symbol(q.name, real=True)], const_units[sympy.Symbol(q.name, real=True)] = q.value, q.unit
    for d in dotted:
        par = None if d in getattr(dae, "full", dae).alias else _param(dae, d)
        if par is not None:  # a parameter: a constant of the run
            consts[syms[d]], const_units[syms[d]] = par
            continue
        terms, unit = lookup(d, e.path, f"expression {e.name!r}")
        idx.append(terms)
        units.append(unit)
    var_syms = [syms[d] for d in dotted if syms[d] not in consts]
    unit_expr = expr.subs({k: sympy.Symbol(f"_c_{k.name}", real=True) for k in consts})
    const_q = [ureg.Quantity(consts[k], const_units[k] or "") for k in consts]
    expr = expr.subs(consts)
    if expr.has(sympy.I):  # (sympy folds log(-1) to I*pi: a complex number, no column's value)
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} is not real (sympy makes it "
                                f"{sympy.sstr(expr)}); record a real quantity")
    if any(not math.isfinite(float(c)) for c in expr.atoms(sympy.Float)):  # (sympy's 1e400 is finite)
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} holds a number beyond double precision "
                                f"(above 1.8e308)")
    if expr.has(sympy.zoo, sympy.nan, sympy.oo):  # (sympy folds x/0 to zoo; no printer writes it)
        values = ", ".join(f"{d} = {consts[syms[d]]:g}" for d in dotted if syms[d] in consts)
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} is not finite"
                                + (f" with the parameters of the run ({values})" if values else "")
                                + ": it divides by zero" + ("; give the parameter another value"
                                                            if values else ""))
    args = [t, *var_syms]
    try:
        f = sympy.lambdify(args, expr, modules="numpy")
    except Exception as exc:  # noqa: BLE001 - sympy's printers raise several kinds
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} cannot be evaluated with numpy "
                                f"({type(exc).__name__}: {exc})") from None
    # the unit: evaluate once on quantities of value one (parameters at their values)
    try:
        fu = sympy.lambdify([*args, *(sympy.Symbol(f"_c_{k.name}", real=True) for k in consts)],
                            unit_expr, modules="numpy")
        qs = [ureg.Quantity(1.0, "s")] + [ureg.Quantity(1.0, u or "") for u in units] + const_q
        q = fu(*qs)
        q = q if isinstance(q, pint.Quantity) else ureg.Quantity(q, "")
        derived = _unit_of(q)
    except pint.DimensionalityError as exc:
        raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} mixes units: {exc}; {INLINE_RULE}") from None
    except Exception:  # noqa: BLE001 - a function pint cannot carry units through
        derived = None
    unit = derived if derived is not None else (e.unit or "")
    if e.unit:
        try:
            given = ureg.Unit(e.unit)
        except Exception:  # noqa: BLE001
            raise src.error(e.path, f"expression {e.name!r}: unit {e.unit!r} is not a unit pint knows") from None
        if derived is not None and given.dimensionality != ureg.Quantity(1.0, derived or "").dimensionality:
            raise src.error(e.path, f"expression {e.name!r}: stated unit {e.unit!r} does not match the unit "
                                    f"of {e.expr!r}, which is {derived or 'dimensionless'}")
        unit = e.unit if derived is None else derived
    pos, signs, mix = _inputs(idx, need)
    return Column(e.name, unit, func=(f, signs), args=pos, symbolic=(expr, args), mix=mix)


def check_plot_panels(plan: OutputPlan, spec: SceneSpec) -> None:
    plot = spec.outputs.plot
    if isinstance(plot, list):
        for i, panel in enumerate(plot):
            for j, name in enumerate(panel):
                if name not in plan.names:
                    raise spec.source.error(("outputs", "plot", i, j),
                                            f"plot panel {i}: {name!r} is not recorded{did_you_mean(name, plan.names)};"
                                            f" recorded: {', '.join(plan.names)}")


__all__ = ["OutputPlan", "Column", "SceneError"]
