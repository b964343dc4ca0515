"""One vectorised numpy kernel per component type.

A component *type* is its class, active effects, port sizes and structural
options. Its residuals are derived symbolically once, with their partial
derivatives with respect to the local unknowns and to the state
derivatives; the nonzero ones are turned into Python source (sympy's NumPy
printer after common-subexpression elimination) that evaluates all N
instances at once on arrays of shape (m, N); the same source also runs on one instance's Python
floats, which is faster for a few instances (Kernel.on_floats); the two agree to roundoff. The
source is kept, so a kernel pickles by its text and rebuilds in a worker process.

Derived kernels are also kept on disk between processes (the derivation of a
beam element takes seconds), as JSON in the cache's ``kernels/`` folder
(:func:`bondflow.cache.cache_folder`: under ``$BONDFLOW_CACHE_DIR``, else
``$XDG_CACHE_HOME/bondflow``, else ``~/.cache/bondflow``; ``BONDFLOW_CACHE_DIR=off``
turns that off). An entry is found by the component
type and a fingerprint of the source files of the packages that define the
class and its bases, of bondflow itself, and of the sympy and Python versions,
so editing a component's package derives its kernels again.

A kernel's code, both forms, is run as two generated modules (:func:`bondflow.cache.generated_module`:
real files in the cache's ``generated/`` folder, whose lines tracebacks show): one for numpy
arrays, one for floats (its functions from :mod:`bondflow.compile.floatmath`).

sympy is imported only to derive a kernel (:class:`Kernel`, :attr:`Kernel.symbolic`): a kernel read from
the disk cache (:meth:`Kernel.from_json`) runs its generated modules, which import numpy and scipy only.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any
from collections.abc import Callable

import numpy as np

from ..cache import cache_folder, generated_module, write_atomically
from ..components import Component, ModelError, Symbols
from ..ports import Power
from . import floatmath

if TYPE_CHECKING:  # pragma: no cover
    import sympy


@dataclass(frozen=True)
class LocalVar:
    """One unknown of a component instance: a port variable, state or internal variable."""

    name: str  # "port.e", "p.e[1]", "q", "u"
    kind: str  # "effort" | "flow" | "signal" | "state" | "var"
    port: str | None = None
    index: int = 0  # component of a vector port


@functools.cache
def _printer_class() -> type:
    """sympy's NumPy printer with bondflow's few changes (made on first use: it needs sympy)."""
    import sympy
    from sympy.printing.numpy import NumPyPrinter

    class _Printer(NumPyPrinter):
        def _print_Heaviside(self, expr):  # H(0) = the second argument, 1/2 unless given (sympy's)
            h0 = expr.args[1] if len(expr.args) > 1 else sympy.Rational(1, 2)
            return f"numpy.heaviside({self._print(expr.args[0])}, {self._print(h0)})"

        def _print_DiracDelta(self, expr):
            # the derivative of a step, in a Jacobian: zero wherever it is defined, which is what the
            # Newton matrix can use (a switch's law e H(e) has the partial derivative H(e) there)
            return f"numpy.zeros_like({self._print(expr.args[0])})"

        # (sympy's NumPy printer writes these through math, which takes no arrays)
        def _print_erf(self, expr):
            return f"scipy.special.erf({self._print(expr.args[0])})"

        def _print_erfc(self, expr):
            return f"scipy.special.erfc({self._print(expr.args[0])})"

    return _Printer


#: the modules that a generated kernel file's header imports (for the printer's numpy functions, Min
#: and Max as functools.reduce, erf as scipy.special's); any other module that a printed call names
#: (a function of the component author's, printed by its own ``_numpycode``) the source imports
_HEADER_MODULES = ("numpy", "scipy", "functools")


def _codegen(name: str, args: list[str], outputs: list[sympy.Expr], unpack: list[str], modules: set[str]) -> str:
    """Source of ``def name(t, V, D, P, M, N)`` returning an array (len(outputs), N); adds to
    ``modules`` the modules beyond :data:`_HEADER_MODULES` that its calls name."""
    import sympy

    printer = _printer_class()({"fully_qualified_modules": True, "inline": True, "allow_unknown_functions": False})
    lines = [f"def {name}({', '.join(args)}):", *("    " + u for u in unpack)]
    # no pre-optimizations: "basic" adds factor_terms, which doubles a beam element's derivation and makes
    # its kernels slower to evaluate
    subexprs, reduced = sympy.cse(outputs, symbols=sympy.numbered_symbols("_c"))
    for sym, expr in subexprs:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    lines.append(f"    out = numpy.empty(({len(outputs)}, N))")
    for i, expr in enumerate(reduced):
        lines.append(f"    out[{i}] = {printer.doprint(expr)}")
    lines.append("    return out")
    modules.update(m for m in printer.module_imports if m.split(".")[0] not in _HEADER_MODULES)
    return "\n".join(lines) + "\n"


def _hoist_parameters(exprs: list[sympy.Expr], params: set[sympy.Symbol]
                      ) -> tuple[list[sympy.Expr], list[sympy.Symbol], list[sympy.Expr]]:
    """Take the parameter-only parts out of ``exprs``: every largest subexpression of parameters
    and numbers alone (at least one operation on at least one parameter), and in a sum or product
    the group of its parameter-only terms or factors, becomes a new symbol. Returns the
    rewritten expressions, the symbols and what each stands for. These parts are the same at every
    call for given parameter values, so they are evaluated once per value (:meth:`Kernel.prepare`)
    instead of at every call."""
    import sympy

    found: dict[sympy.Expr, sympy.Symbol] = {}

    def symbol_for(e: sympy.Expr) -> sympy.Symbol:
        q = found.get(e)
        if q is None:
            # a Dummy: no name a component declares (a state "_q0") can be taken for it
            q = found[e] = sympy.Dummy(f"q{len(found)}", real=True)
        return q

    def fixed(e: sympy.Expr) -> bool:  # numbers and parameters only
        return e.free_symbols <= params

    def walk(e: sympy.Expr) -> sympy.Expr:
        if e.is_Atom or not e.args:
            return e
        if fixed(e) and isinstance(e, sympy.Expr):
            # (not a condition or a (value, condition) pair of a Piecewise: numpy.select takes boolean
            # arrays, P holds floats)
            return symbol_for(e) if e.free_symbols else e
        if isinstance(e, (sympy.Add, sympy.Mul)):
            mine = [a for a in e.args if fixed(a)]
            rest = [walk(a) for a in e.args if not fixed(a)]
            if sum(1 for a in mine if a.free_symbols) and (len(mine) > 1 or not mine[0].is_Atom):
                mine = [symbol_for(e.func(*mine))]
            return e.func(*mine, *rest)
        return e.func(*[walk(a) for a in e.args])

    out = [walk(sympy.sympify(e)) for e in exprs]
    return out, list(found.values()), list(found)


class _NumpyPowers(ast.NodeTransformer):
    """The float code's powers of an operand that is an array in the vectorised call: x ** 2 ->
    x * x (``_square(x)`` of an expression), x ** -1 -> 1.0 / x, x ** 0.5 -> numpy.sqrt(x), any
    other -> ``_pow(x, c)`` (math.pow: :mod:`bondflow.compile.floatmath`).

    For speed, and for an error where numpy gives nan. On floats, ``**`` calls C's pow through
    CPython's generic power; a product or a quotient is an inline operation, several times cheaper,
    and math.sqrt a direct call, about half the cost; numpy takes the same fast paths (square,
    reciprocal, sqrt) for these exponents on arrays. math.pow is ``**``'s C pow at ``**``'s cost. A
    negative base to a fractional power is a complex number for ``**`` but nan for numpy: math.sqrt
    and math.pow raise ValueError instead, on which the caller evaluates with numpy. A power of t
    and numbers alone stays ``**``: t is a float in the vectorised call too."""

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        self.arrays = {"V", "D", "P", "M"}  # (and every name assigned from one of them)
        for stmt in node.body:
            self.visit(stmt)
            if isinstance(stmt, ast.Assign) and self._is_array(stmt.value):
                self.arrays.update(t.id for t in stmt.targets if isinstance(t, ast.Name))
        return node

    def _is_array(self, e: ast.AST) -> bool:
        return any(isinstance(x, ast.Name) and x.id in self.arrays for x in ast.walk(e))

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        power = node.right
        if isinstance(power, ast.UnaryOp) and isinstance(power.op, ast.USub) and \
                isinstance(power.operand, ast.Constant):
            power = ast.Constant(-power.operand.value)
        if not (isinstance(node.op, ast.Pow) and (self._is_array(node.left) or self._is_array(node.right))):
            return node
        if not (isinstance(power, ast.Constant) and self._is_array(node.left)):
            return ast.Call(ast.Name("_pow", ast.Load()), [node.left, node.right], [])
        x = node.left
        if power.value == 2 and isinstance(x, ast.Name):
            return ast.BinOp(x, ast.Mult(), ast.Name(x.id, ast.Load()))
        if power.value == 2:
            return ast.Call(ast.Name("_square", ast.Load()), [x], [])
        if power.value == -1:
            return ast.BinOp(ast.Constant(1.0), ast.Div(), x)
        if power.value == 0.5:
            return ast.Call(ast.Attribute(ast.Name("numpy", ast.Load()), "sqrt", ast.Load()), [x], [])
        return ast.Call(ast.Name("_pow", ast.Load()), [x, node.right], [])


def _numpy_powers(tree: ast.Module) -> ast.Module:
    return ast.fix_missing_locations(_NumpyPowers().visit(tree))


def _float_form(source: str) -> tuple[str | None, dict[str, tuple[float, float]]]:
    """A kernel's source for one instance's Python floats: the vectorised source with its powers
    written out (:class:`_NumpyPowers`), whose ``numpy`` is :mod:`bondflow.compile.floatmath`; and
    the estimated costs (:func:`_float_costs`) of its calls residual, jacobian and events. (None,
    {}) where the source calls a numpy function that floatmath lacks."""
    if not (set(re.findall(r"\bnumpy\.(\w+)", source)) <= floatmath.NUMPY_NAMES
            and set(re.findall(r"\bscipy\.special\.(\w+)", source)) <= floatmath.SCIPY_SPECIAL_NAMES):
        return None, {}
    tree = ast.parse(source)
    costs = {f.name: _float_costs(f) for f in tree.body  # (counted before the powers are rewritten)
             if isinstance(f, ast.FunctionDef) and f.name != "derived"}
    return ast.unparse(_numpy_powers(tree)) + "\n", costs


def _float_costs(fn: ast.FunctionDef) -> tuple[float, float]:
    """Estimated cost [us] of a generated function vectorised with numpy (at small N, whatever N) and
    on one instance's floats. numpy costs about 1 us an operation, floats 0.03 us an operation (plus
    1.2 us an instance converting, and 3 us a call: :meth:`bondflow.compile.system.Group.evaluate`);
    fitted to the kernels of the rotating beam (bondflow, Python 3.11, numpy 2: a beam element's
    residual, 252 operations, 245 us vectorised at N = 10 against 113 us on floats; a ground's, 1
    operation, 2.7 against 4.4 us at N = 1)."""
    ops = sum(isinstance(x, (ast.BinOp, ast.UnaryOp, ast.Call, ast.Compare)) for x in ast.walk(fn))
    assigns = sum(isinstance(x, ast.Assign) for x in ast.walk(fn))
    return 1.5 + 0.95 * ops + 0.15 * assigns, 1.2 + 0.03 * ops + 0.01 * assigns


#: The two generated files of a kernel: what each is (for its header) and the imports that give its
#: code the names it reads (the kernel printer writes Min, Max as functools.reduce; erf, erfc as
#: scipy.special's)
_NUMPY_CODE = ("residual, jacobian, events: every instance at once, V, D, P, M numpy arrays (rows, N);\n"
               "derived: the derived parameters (Kernel.prepare).",
               "import functools\n\nimport numpy\nimport scipy.special")
_FLOAT_CODE = ("residual, jacobian, events on one instance's Python floats (V, D, P, M lists, N = 1): the\n"
               "vectorised kernel's source with numpy's functions from bondflow.compile.floatmath (math's)\n"
               "and its powers written out (bondflow.compile.kernels._NumpyPowers).",
               "import functools\n\nfrom bondflow.compile import floatmath as numpy\n"
               "from bondflow.compile.floatmath import _pow, _square, scipy")


class Kernel:
    """The compiled equations of one component type.

    Attributes: ``local`` (the m local unknowns), ``state_local`` (position in
    ``local`` of each state, k of them), ``n_eq``, ``params`` and ``modes``
    (names), ``jac_y`` / ``jac_yp`` ((equation, local unknown) pairs of the
    nonzero partial derivatives), ``equations`` (the residuals as text) and
    ``n_events`` with ``event_directions``; ``linear`` (per equation: homogeneous and linear in the
    local unknowns with coefficients that depend on parameters only); ``constant_jacobian`` (every
    partial derivative depends on parameters only).

    ``n_derived``: parameter-only subexpressions (:func:`_hoist_parameters`) that :meth:`prepare`
    appends to the parameters as rows, evaluated once per parameter value.

    Calls, with V of shape (m, N), D (k, N), P = ``prepare(params (len(params), N))``
    (len(params) + n_derived, N), M (len(modes), N):
    ``residual(t, V, D, P, M, N)`` -> (n_eq, N); ``jacobian(...)`` ->
    (len(jac_y) + len(jac_yp), N); ``events(...)`` -> (n_events, N). ``on_floats[name]``: the same
    calls on one instance, V, D, P, M lists of its values and N = 1, returning a list, with the
    estimated costs of a vectorised call and of one instance on floats.

    ``source`` and ``float_source`` are the two forms' text (kept, derived once: a kernel pickles
    and is cached on disk by them); each runs as a generated module (:meth:`_build`).
    """

    def __init__(self, proto: Component, sizes: tuple[int, ...]):

        cls = type(proto)
        self.type_name = cls.__name__
        #: the class, effects and port sizes of the type, for the generated files' headers
        effects = ", ".join(sorted(proto.active_effects)) or "none"
        self.origin = f"{cls.__module__}.{cls.__qualname__} (effects: {effects}; port sizes {tuple(sizes)})"
        s = self._symbols(proto, sizes)
        eqs = self._equations(proto, s, sizes)
        jexprs = self._derivatives(eqs, s)
        evs = self._events(proto, s)
        self._generate(s, eqs, jexprs, evs)
        self._build()

    def _symbols(self, proto: Component, sizes: tuple[int, ...]) -> Symbols:
        """The symbols the type's equations are written in, and its local unknowns (``local``: port
        variables in the order of the specs, efforts before flows, then states, then variables;
        ``state_local``, ``params``, ``modes``)."""
        specs = proto.port_specs()
        params = [p.name for p in proto.active_parameters()]
        states = [s.name for s in proto.active_states()]
        variables = [v.name for v in proto.active_variables()]
        modes = [m.name for m in proto.modes]
        s = Symbols(list(zip(specs, sizes)), params, states, variables, modes, proto.active_effects)
        local: list[LocalVar] = []
        for spec, size in zip(specs, sizes):
            if isinstance(spec, Power):
                for kind, letter in (("effort", "e"), ("flow", "f")):
                    for k in range(size):
                        nm = f"{spec.name}.{letter}" if size == 1 else f"{spec.name}.{letter}[{k}]"
                        local.append(LocalVar(nm, kind, spec.name, k))
            else:
                local.append(LocalVar(spec.name, "signal", spec.name))
        local += [LocalVar(n, "state") for n in states] + [LocalVar(n, "var") for n in variables]
        self.local = tuple(local)
        self.state_local = tuple(len(local) - len(variables) - len(states) + i for i in range(len(states)))
        self.params, self.modes = tuple(params), tuple(modes)
        return s

    def _equations(self, proto: Component, s: Symbols, sizes: tuple[int, ...]) -> list[sympy.Expr]:
        """The component's residuals, checked: as many as its unknowns, in declared symbols only, not
        folded to infinity by sympy; sets ``n_eq``, ``equations`` and ``equations_srepr``."""
        import sympy

        specs = proto.port_specs()
        try:
            eqs = [sympy.sympify(e) for e in proto.residuals(s)]
        except ModelError:
            raise
        except Exception as exc:
            raise ModelError(f"{self.type_name}: its equations fail to build: {type(exc).__name__}: {exc}") from exc
        if s.port_derivatives:  # (port variables differentiated by the equations: after the states)
            self.state_local = self.state_local + tuple(s.local.index(x) for x in s.port_derivatives)
        n_unknown = sum(1 for lv in self.local if lv.kind in ("state", "var")) \
            + sum(size for spec, size in zip(specs, sizes) if isinstance(spec, Power)) \
            + sum(1 for spec in specs if not isinstance(spec, Power) and spec.direction == "out")
        if len(eqs) != n_unknown:
            raise ModelError(
                f"{self.type_name}: {len(eqs)} equations for {n_unknown} unknowns (one per power-port pair, "
                f"signal output, state and variable); the equations must balance")
        allowed = set(s.local) | set(s.derivatives) | set(s.params) | set(s.modes) | {s.t}
        for i, e in enumerate(eqs):
            stray = e.free_symbols - allowed
            if stray:
                raise ModelError(f"{self.type_name}: equation {i + 1} ({e}) uses undeclared symbols "
                                 f"{sorted(map(str, stray))}")
        for i, e in enumerate(eqs):  # (sympy folds x/0 to zoo, which no printer can write as numpy code)
            if e.has(sympy.zoo, sympy.nan, sympy.oo):
                raise ModelError(f"{self.type_name}: equation {i + 1} ({e}) is not finite for any value of its "
                                 f"unknowns (sympy folds a division by zero to zoo, 0/0 to nan); write a law "
                                 f"that is finite")
        self.n_eq = len(eqs)
        self.equations = tuple(str(e) for e in eqs)
        #: the residuals as sympy's exact representation (the text of ``equations`` would parse some
        #: names, E, I, S, N, Q, O, as sympy's constants and objects, not as the component's symbols)
        self.equations_srepr = tuple(sympy.srepr(e) for e in eqs)
        self._symbolic: tuple[sympy.Expr, ...] | None = tuple(eqs)
        return eqs

    def _derivatives(self, eqs: list[sympy.Expr], s: Symbols) -> list[sympy.Expr]:
        """The nonzero partial derivatives of the residuals with respect to the local unknowns, then to
        the states' derivatives (``jac_y``, ``jac_yp``: their (equation, local unknown) pairs); sets
        ``constant_jacobian`` and ``linear``."""
        import sympy

        jy, jyp, jexprs = [], [], []
        for i, e in enumerate(eqs):
            for j, v in enumerate(s.local):
                d = sympy.diff(e, v)
                if d != 0:
                    jy.append((i, j))
                    jexprs.append(d)
        for i, e in enumerate(eqs):
            for k, dv in enumerate(s.derivatives):
                d = sympy.diff(e, dv)
                if d != 0:
                    jyp.append((i, self.state_local[k]))
                    jexprs.append(d)
        self.jac_y, self.jac_yp = tuple(jy), tuple(jyp)
        # every Jacobian entry a function of the parameters only (no unknowns, t or modes): the residual
        # is affine in (y, y') with a constant Jacobian, and Newton with an iteration matrix at the
        # current c is exact in one iteration
        self.constant_jacobian = all(d.free_symbols <= set(s.params) for d in jexprs)
        # rows sum_j a_j(P) v_j = 0: homogeneous, linear in the local unknowns, coefficients of parameters
        # only (no t, modes or derivatives); the compiler may solve them for one unknown (eliminate.py)
        params_set, locals_ = set(s.params), list(s.local)
        zero = {v: 0 for v in locals_}
        self.linear = tuple(
            not (e.free_symbols & (set(s.derivatives) | set(s.modes) | {s.t}))
            and all(sympy.diff(e, v).free_symbols <= params_set for v in locals_ if e.has(v))
            and sympy.expand(e.xreplace(zero)) == 0
            for e in eqs)
        return jexprs

    def _events(self, proto: Component, s: Symbols) -> list[Any]:
        """The component's event functions, checked; sets ``n_events``, ``event_directions`` and
        ``event_labels``."""
        evs = list(proto.events(s))
        for i, ev in enumerate(evs):
            if not (isinstance(ev, (tuple, list)) and len(ev) in (2, 3) and ev[1] in (-1, 0, 1)):
                raise ModelError(f"{self.type_name}: events() must return (expression, direction) or (expression, "
                                 f"direction, name) with direction -1, 0 or 1; item {i} is {ev!r}")
        self.n_events = len(evs)
        self.event_directions = tuple(int(ev[1]) for ev in evs)
        #: what each event function detects (the optional third item of events(), else "event i")
        self.event_labels = tuple(str(ev[2]) if len(ev) == 3 else f"event {i}" for i, ev in enumerate(evs))
        return evs

    def _generate(self, s: Symbols, eqs: list[sympy.Expr], jexprs: list[sympy.Expr], evs: list[Any]) -> None:
        """The source of the four calls (residual, jacobian, events, derived) in positional names, with
        the parameter-only parts hoisted (:func:`_hoist_parameters`), and its float form; sets
        ``n_derived``, ``imports``, ``source``, ``float_source`` and ``float_costs``."""
        import sympy

        body = [*eqs, *jexprs, *(ev[0] for ev in evs)]
        body, qsyms, qexprs = _hoist_parameters(body, set(s.params))
        self.n_derived = len(qsyms)
        # rename to positional identifiers for the generated source; the derived parameters are rows
        # len(params) .. of P (see prepare)
        ren: dict[sympy.Symbol, sympy.Symbol] = {s.t: sympy.Symbol("t", real=True)}
        unpack = []
        for group, arr in ((s.local, "V"), (s.derivatives, "D"), ([*s.params, *qsyms], "P"), (s.modes, "M")):
            for i, sym in enumerate(group):
                new = sympy.Symbol(f"{arr.lower()}{i}", real=True)
                ren[sym] = new
                unpack.append(f"{new} = {arr}[{i}]")
        args = ["t", "V", "D", "P", "M", "N"]
        modules: set[str] = set()

        def gen(name: str, exprs: list[Any]) -> str:
            import sympy

            exprs = [sympy.sympify(x).xreplace(ren) for x in exprs]
            used = set().union(*(x.free_symbols for x in exprs)) if exprs else set()
            unp = [u for u in unpack if u.split(" = ")[0] in {str(x) for x in used}]
            return _codegen(name, args, exprs, unp, modules)

        ne, nj = len(eqs), len(jexprs)
        try:
            functions = (gen("residual", body[:ne]) + gen("jacobian", body[ne:ne + nj])
                         + gen("events", body[ne + nj:]) + gen("derived", qexprs))
        except NotImplementedError as exc:  # (sympy's PrintMethodNotImplementedError)
            raise self._unprintable(exc, s, jexprs) from exc
        #: the modules the source imports (beyond those of the files' headers: :data:`_HEADER_MODULES`)
        self.imports = tuple(sorted(modules))
        self.source = "".join(f"import {m}\n" for m in self.imports) + ("\n\n" if modules else "") + functions
        #: the source on one instance's floats (:func:`_float_form`), None where there is none; the
        #: estimated costs of each of its calls (a vectorised call, one instance on floats)
        self.float_source, self.float_costs = _float_form(self.source)

    def _unprintable(self, exc: NotImplementedError, s: Symbols, jexprs: list[sympy.Expr]) -> ModelError:
        """The ModelError for equations (or derivatives) that sympy's printer cannot write as numpy code."""
        import sympy

        what = str(exc).split("\n")[0].rsplit(": ", 1)[-1]
        left = sorted(set().union(*(d.atoms(sympy.Derivative) for d in jexprs)), key=str)
        if "Derivative" in what and left:  # (a function sympy cannot differentiate: Derivative(f(x), x))
            shown = {sym: sympy.Symbol(lv.name) for sym, lv in zip(s.local, self.local)}
            shown.update({dv: sympy.Symbol(f"der({lv.name})") for dv, lv in
                          zip(s.derivatives, (self.local[i] for i in self.state_local))})
            f, x = (e.xreplace(shown) for e in (left[0].expr, left[0].variables[0]))
            return ModelError(f"{self.type_name}: the derivative of {f} with respect to {x}, which the "
                              f"iteration matrix needs, has no closed form; write the law with differentiable "
                              f"functions (exp, log, sqrt, sin, atan2, tanh, Abs, Min, Max, Heaviside, "
                              f"Piecewise, ...), a step as a mode switched by an event")
        return ModelError(f"{self.type_name}: its equations (or their derivatives) use {what}, which bondflow "
                          f"cannot evaluate with numpy; write the law with functions numpy has (exp, log, "
                          f"sqrt, sin, atan2, tanh, Abs, Min, Max, Heaviside, Piecewise, ...)")

    def _build(self) -> None:
        numeric = generated_module(f"kernel_{self.type_name}", self.source, self._header(_NUMPY_CODE))
        self.residual: Callable[..., np.ndarray] = numeric.residual
        self.jacobian: Callable[..., np.ndarray] = numeric.jacobian
        self.events: Callable[..., np.ndarray] = numeric.events
        self._derived: Callable[..., np.ndarray] = numeric.derived
        #: call name -> (the same source on one instance's Python floats, the estimated cost [us] of a
        #: vectorised call and of one instance on floats: :func:`_float_costs`); empty where the source
        #: calls a numpy function that :mod:`bondflow.compile.floatmath` lacks
        self.on_floats: dict[str, tuple[Callable[..., list[float]], float, float]] = {}
        if self.float_source is not None:
            floats = generated_module(f"kernel_{self.type_name}_floats", self.float_source, self._header(_FLOAT_CODE))
            self.on_floats = {name: (getattr(floats, name), *c) for name, c in self.float_costs.items()}

    @functools.cached_property
    def float_defs(self) -> dict[str, ast.FunctionDef]:
        """The float code's functions as syntax trees, by call name (what :mod:`bondflow.compile.flat`
        writes out instance by instance); parsed when first asked for."""
        if self.float_source is None:
            return {}
        return {f.name: f for f in ast.parse(self.float_source).body
                if isinstance(f, ast.FunctionDef) and f.name in self.float_costs}

    def _header(self, code: tuple[str, str]) -> str:
        """The comment and imports at the top of a generated file of this kernel: what made it and
        what it is (``code``: :data:`_NUMPY_CODE` or :data:`_FLOAT_CODE`), which component
        variable each of its names is, and the equations."""
        states = [self.local[i].name for i in self.state_local]
        names = [("V", [lv.name for lv in self.local]), ("D", [f"der({x})" for x in states]),
                 ("P", [*self.params, *["derived"] * self.n_derived]), ("M", list(self.modes))]
        what, imports = code
        lines = ["# Generated by bondflow.compile.kernels from the equations of the component type",
                 f"# {self.origin}:", *(f"# {ln}" for ln in what.splitlines()),
                 "# Do not edit: bondflow writes it again from the equations (a file named by a hash of its text).",
                 "#", "# names of the component's variables:"]
        for arr, items in names:
            lines.append(f"#   {arr}: " + (", ".join(f"{arr.lower()}{i} {x}" for i, x in enumerate(items)) or "-"))
        lines += ["# residuals, in the symbols' own names:", *(f"#   0 = {e}" for e in self.equations)]
        if "scipy.special" not in self.source:  # (importing scipy.special costs ~30 ms a process: only if used)
            imports = imports.replace("\nimport scipy.special", "")
        return "\n".join(lines) + "\n" + imports + "\n\n\n"

    def prepare(self, P: np.ndarray) -> np.ndarray:
        """The parameter array the other calls take: ``P`` (len(params), N) with the derived
        parameters appended, (len(params) + n_derived, N). Made again whenever P changes."""
        N = P.shape[1]
        if not self.n_derived:
            return P.copy()
        return np.vstack([P, self._derived(0.0, None, None, P, None, N)])

    @property
    def symbolic(self) -> tuple[sympy.Expr, ...]:
        """The residuals as sympy expressions (parsed again from ``equations`` after unpickling)."""
        if self._symbolic is None:
            import sympy

            self._symbolic = tuple(sympy.sympify(e) for e in self.equations_srepr)
        return self._symbolic

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for k in ("residual", "jacobian", "events", "_derived", "_symbolic", "on_floats", "float_defs"):
            state.pop(k, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._symbolic = None
        self._build()

    def to_json(self) -> str:
        """The kernel as JSON (what the disk cache keeps)."""
        state = self.__getstate__()
        state["local"] = [[lv.name, lv.kind, lv.port, lv.index] for lv in self.local]
        return json.dumps({"format": _FORMAT, **state})

    @classmethod
    def from_json(cls, text: str) -> Kernel:
        state = json.loads(text)
        if state.pop("format", None) != _FORMAT:
            raise ValueError("another kernel format")
        state["local"] = tuple(LocalVar(*x) for x in state["local"])
        for key in ("state_local", "params", "modes", "linear", "event_directions", "event_labels"):
            state[key] = tuple(state[key])
        for key in ("jac_y", "jac_yp"):
            state[key] = tuple(tuple(x) for x in state[key])
        state["float_costs"] = {name: tuple(c) for name, c in state["float_costs"].items()}
        state["imports"] = tuple(state["imports"])
        state["equations"] = tuple(state["equations"])
        state["equations_srepr"] = tuple(state["equations_srepr"])
        k = cls.__new__(cls)
        k.__setstate__(state)
        return k


_CACHE: dict[Any, Kernel] = {}


def type_key(comp: Component, sizes: tuple[int, ...]) -> Any:
    return (type(comp), comp.active_effects, sizes, comp.options())


def kernel_for(comp: Component, sizes: tuple[int, ...]) -> Kernel:
    """The kernel of ``comp``'s type: derived once per process (or read from the disk cache) and kept."""
    key = type_key(comp, sizes)
    k = _CACHE.get(key)
    if k is None:
        k = _CACHE[key] = _from_disk_or_derived(comp, sizes)
    return k


#: bumped whenever the derivation or the stored fields change
_FORMAT = 6
_FINGERPRINTS: dict[str, tuple[tuple, str]] = {}  # top-level package -> (files' sizes and times, hash)


def _package_fingerprint(module_name: str) -> str | None:
    """A hash of every source file of the top-level package holding ``module_name`` (None: no files).

    Asked once per component type and process (a kernel found in memory is not looked up on disk);
    the files' sizes and times are checked each time, so a module edited and reloaded in a running
    session is hashed again."""
    top = module_name.split(".")[0]
    mod = sys.modules.get(top)
    roots = list(getattr(mod, "__path__", None) or []) or ([mod.__file__] if getattr(mod, "__file__", None) else [])
    try:
        files = [(root, f) for root in map(Path, roots)
                 for f in (sorted(root.rglob("*.py")) if root.is_dir() else [root])]
        stamp = tuple((str(f), st.st_size, st.st_mtime_ns) for _, f in files for st in [f.stat()])
    except OSError:
        return None
    if not files:
        return None
    known = _FINGERPRINTS.get(top)
    if known is not None and known[0] == stamp:
        return known[1]
    h = hashlib.sha256()
    try:
        for root, f in files:
            h.update(str(f.relative_to(root) if root.is_dir() else f.name).encode() + b"\0")
            h.update(f.read_bytes())
    except OSError:
        return None
    _FINGERPRINTS[top] = (stamp, h.hexdigest())
    return _FINGERPRINTS[top][1]


@functools.cache
def _sympy_version() -> str:
    """sympy's version, from its metadata when it is not imported (a kernel read from the cache needs no
    sympy: importing it only for its version would cost a fifth of a second)."""
    mod = sys.modules.get("sympy")
    if mod is not None:
        return mod.__version__
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("sympy")
    except PackageNotFoundError:  # (a sympy without metadata: ask it)
        import sympy

        return sympy.__version__


def _disk_key(comp: Component, sizes: tuple[int, ...]) -> str | None:
    cls = type(comp)
    if "<locals>" in cls.__qualname__:
        return None  # a class made in a function may close over its variables: its source does not fix it
    parts = [f"format {_FORMAT}", f"python {sys.version_info[0]}.{sys.version_info[1]}", f"sympy {_sympy_version()}"]
    # the packages whose source fixes the equations: the class and its bases, the cross-domain effects on
    modules = {k.__module__ for k in cls.__mro__ if k.__module__ != "builtins"}
    modules |= {m for e in comp.port_effects() for m in (e.modules or (e.equations.__module__,))}
    for name in sorted({"bondflow", *modules}):
        fp = _package_fingerprint(name)
        if fp is None:
            return None  # a class without source files on disk (made at run time): not cached
        parts.append(f"{name.split('.')[0]} {fp}")
    options = repr(comp.options())
    if " at 0x" in options:
        return None  # options that print an object's address differ between processes
    parts += [f"{cls.__module__}.{cls.__qualname__}", repr(sorted(comp.active_effects)), repr(sizes), options]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _from_disk_or_derived(comp: Component, sizes: tuple[int, ...]) -> Kernel:
    folder = cache_folder("kernels")
    key = _disk_key(comp, sizes) if folder is not None else None
    if key is None:
        return Kernel(comp, sizes)
    path = folder / f"{key}.json"
    try:
        return Kernel.from_json(path.read_text())
    except (OSError, ValueError, KeyError, TypeError, SyntaxError):
        pass  # absent, unreadable, or from another format: derive it again
    kernel = Kernel(comp, sizes)
    try:
        write_atomically(path, kernel.to_json())
    except OSError:
        pass  # a read-only or full disk: the kernel still works, it is only not kept
    return kernel
