"""What a scene records: variables by dotted name and expressions of them, with units.

:class:`OutputPlan` resolves the names of ``[outputs]`` against a compiled
DAE once; :meth:`OutputPlan.columns` turns rows of the solution (the needed
variables only) into the recorded columns, vectorised over a chunk of rows.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pint
import sympy
from sympy.core.function import AppliedUndef
from sympy.core.relational import Relational

from ..components import did_you_mean
from ..dae import DIFFERENTIAL
from ..units import simplify_unit, ureg
from .schema import SceneError, SceneSpec

_DOTTED = re.compile(r"(?<![\w.])([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)")
FUNCTIONS = {name: getattr(sympy, name) for name in ("sin", "cos", "tan", "exp", "log", "sqrt", "atan2", "Min",
                                                       "Max", "asin", "acos", "atan", "sinh", "cosh", "tanh")}
FUNCTIONS["abs"] = sympy.Abs
FUNCTIONS["pi"] = sympy.pi
#: names an expression may not take: the time column and the .npz's own arrays
RESERVED = ("t", "names", "units", "status", "message", "run_id")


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


def _unit_of(q: pint.Quantity) -> str:
    """The unit of an expression's value, by its dimension: a named SI unit where there is one
    (:func:`~bondflow.units.simplify_unit`); an energy is J (an expression's N*m is more often an energy
    than a torque: 0.5*k*x**2)."""
    dims = q.dimensionality
    if not dims:
        return ""
    if dims == ureg.Unit("J").dimensionality:
        return "J"
    return simplify_unit(str(q.to_base_units().units))


def _total(t: np.ndarray, value: np.ndarray) -> np.ndarray:
    """A recorded eliminated variable: its one input, the weighted sum (:attr:`Column.mix`)."""
    return value


class OutputPlan:
    """The columns a run records, resolved against ``dae``; ``needed``: DAE indices read per row."""

    def __init__(self, dae, spec: SceneSpec):
        src = spec.source
        out = spec.outputs
        self.columns: list[Column] = []
        needed: dict[int, int] = {}

        def need(i: int) -> int:
            return needed.setdefault(i, len(needed))

        eliminated: set[str] = set()

        def lookup(name: str, path, what: str) -> list[tuple[int, float]]:
            """The unknowns and weights whose sum is the variable ``name``: [(index, sign)] for a kept one,
            the combination of kept unknowns for one the compiler eliminated (then in ``eliminated``)."""
            try:
                return [dae.lookup(name)]
            except KeyError:
                pass
            try:
                cols, weights = dae.combination(name)
                eliminated.add(name)
                return list(zip(cols.tolist(), weights.tolist()))
            except (AttributeError, KeyError):
                states = [dae.names[i] for i in np.flatnonzero(dae.kinds == DIFFERENTIAL)][:8]
                known = getattr(dae, "full", dae).alias
                raise src.error(path, f"{what}: no variable {name!r} in the compiled scene"
                                      f"{did_you_mean(name, known)}; names are dotted paths to a port's e or "
                                      f"f (r.port.f), a state (c.q) or a signal (sine.y); states here: "
                                      f"{', '.join(states) or 'none'}") from None

        def unit_of(name: str, terms: list[tuple[int, float]]) -> str:
            return dae.unit_of(name) if name in eliminated else dae.units[terms[0][0]]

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
            terms = lookup(name, path, "record")
            if name not in eliminated:
                i, sgn = terms[0]
                need(i)
                self.columns.append(Column(name, dae.units[i], i, int(sgn)))
                continue
            pos = tuple(need(i) for i, _ in terms)  # (an eliminated variable: a sum of kept unknowns)
            self.columns.append(Column(name, unit_of(name, terms), func=(_total, np.ones(1)),
                                       args=pos[:1], mix=[(pos, tuple(w for _, w in terms))]))
        t = sympy.Symbol("t", real=True)
        for e in out.expressions:
            if e.name in RESERVED:
                raise src.error(e.path, f"expression {e.name!r}: the name is taken by the outputs themselves (the "
                                        f".npz holds {', '.join(RESERVED)}); choose another")
            if e.name in seen:
                raise src.error(e.path, f"expression {e.name!r}: the name is already recorded")
            seen.add(e.name)
            dotted = list(dict.fromkeys(_DOTTED.findall(e.expr)))
            syms = {d: sympy.Symbol(f"_x{k}", real=True) for k, d in enumerate(dotted)}
            text = _DOTTED.sub(lambda m: syms[m.group(1)].name, e.expr)
            local = {**FUNCTIONS, "t": t, **{s.name: s for s in syms.values()}}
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
            free = {str(x) for x in expr.free_symbols} - {"t", *(s.name for s in syms.values())}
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
            for d in dotted:
                par = None if d in getattr(dae, "full", dae).alias else _param(dae, d)
                if par is not None:  # a parameter: a constant of the run
                    consts[syms[d]], const_units[syms[d]] = par
                    continue
                terms = lookup(d, e.path, f"expression {e.name!r}")
                idx.append(terms)
                units.append(unit_of(d, terms))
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
                raise src.error(e.path, f"expression {e.name!r}: {e.expr!r} mixes units: {exc}") from None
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
            plain = all(len(terms) == 1 and abs(terms[0][1]) == 1 for terms in idx)
            pos = tuple(need(terms[0][0]) if terms else 0 for terms in idx)
            signs = np.array([terms[0][1] if plain else 1.0 for terms in idx], dtype=float)
            mix = None if plain else [(tuple(need(i) for i, _ in terms), tuple(w for _, w in terms)) for terms in idx]
            self.columns.append(Column(e.name, unit, func=(f, signs), args=pos, symbolic=(expr, args), mix=mix))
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
