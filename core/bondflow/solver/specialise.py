"""The BDF stepper for small systems: the rules of :mod:`bondflow.solver.bdf`, specialised to one size n.

At small n a numpy call costs about 1 us whatever it does, and a step of the numpy stepper makes
about 30 of them: Robertson's three unknowns take ~4x the time a step that the same rules take on
Python floats. :func:`specialised_stepper` therefore writes, for a given n, one ``_steps``
function from the rules' own text (read with :mod:`ast` from ``bdf.py``) by three mechanical
rewrites:

1. every block of the rules (:data:`bondflow.solver.bdf.BLOCKS`) called from ``_steps`` is
   inlined where it is called, its parameters bound by assignment, its one ``return`` turned into
   an assignment, and its local names suffixed where they would clash with the caller's;
2. every state attribute (:data:`~bondflow.solver.bdf.STATE`) becomes a local variable ``st_<name>``,
   loaded when ``_steps`` starts and stored back in a ``finally`` (so an exception or an interrupt
   leaves the last accepted step's state), and every read-only attribute
   (:data:`~bondflow.solver.bdf.CONSTANTS`) a local ``cn_<name>``;
3. every vector operation ``self._v_<op>(...)`` is replaced by straight-line code on local floats,
   one statement per component: y, y', the correction and the Newton correction are locals
   ``y<i>``, ``q<i>``, ``e<i>``, ``d<i>``, the history phi is ``z<j>_<i>`` while ``_steps`` runs, and
   up to :data:`SUBSTITUTE_MAX_N` unknowns the LU's row order and entries are locals too.

The module is written to the cache (:func:`bondflow.cache.generated_module`) as a real file and
imported, so tracebacks through it show its lines. Its results equal the numpy stepper's to
roundoff (sums run in another order); a test checks that both take the same steps within a
tolerance. :class:`FloatBDF` is the generated classes' base: the stepper's vectors kept as lists
of floats between calls, offered as arrays for dense output, events and diagnostics.
"""

from __future__ import annotations

import ast
import copy
import hashlib
import inspect
import math
import re
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgetrf as _getrf

from bondflow.cache import keyed_module
from bondflow.dae import fast_paths

from . import bdf as _rules
from .bdf import BDF, BLOCKS, CONSTANTS, STATE
from .vectors import HISTORY_ROWS, filtered_rows

#: Up to this many unknowns (with a dense LU) the solver steps with the specialised stepper (measured:
#: a step takes ~0.5x the numpy stepper's time at n = 3-5, ~0.8x at n = 8-12, and the same at ~24)
SPECIALISE_MAX_N = 20
#: Up to this many unknowns the LU's substitutions are written out; above, LAPACK's getrs solves
#: on an array made from the residual (measured: written out is faster below ~8 unknowns)
SUBSTITUTE_MAX_N = 8
#: Up to this many unknowns the stepper factors the iteration matrix itself in generated float code
#: (Gaussian elimination with partial pivoting as LAPACK's getrf: the largest |entry| of a column,
#: the first of equals, is its pivot), from the DAE's fast ``iteration_matrix_floats``; above, LAPACK's
#: getrf on an array (measured: the float code is ~3x faster at n = 3, even at ~5, ~2.5x slower at 8)
LU_FLOATS_MAX_N = 5

_CLASSES: dict[int, type] = {}


def specialised_stepper(n: int) -> type:
    """The stepper class for systems of n unknowns (1 <= n <= SPECIALISE_MAX_N), made once per process."""
    if n not in _CLASSES:
        def text() -> str:
            return (f'"""The BDF stepper for systems of {n} unknowns: the rules of bondflow.solver.bdf specialised\n'
                    'by bondflow.solver.specialise (blocks inlined, state in locals, vector operations on floats).\n'
                    'Generated: do not edit; it is written again whenever the rules change."""\n' + stepper_source(n))
        _CLASSES[n] = getattr(keyed_module(f"bdf_stepper_n{n}", _sources_key(n), text), f"BDF{n}")
    return _CLASSES[n]


def _sources_key(n: int) -> str:
    """A hash of what the stepper for n is made from: the rules, this module and the Python version."""
    h = hashlib.sha256(f"{n} {sys.version_info[:2]}".encode())
    for module in (_rules, sys.modules[__name__]):
        h.update(Path(inspect.getfile(module)).read_bytes())
    return h.hexdigest()[:20]


# --- the stepper's base: vectors as lists of floats ----------------------------------------------
class _AsArray:
    """An attribute kept as (lists of) floats, read as a new array and set from anything array-like."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: Any = None) -> Any:
        return self if obj is None else np.array(getattr(obj, self.name))

    def __set__(self, obj: Any, value: Any) -> None:
        setattr(obj, self.name, np.asarray(value, dtype=float).tolist())


class FloatBDF(BDF):
    """The vectors of a specialised stepper as lists of floats; the generated subclass adds ``_steps``
    (and, up to LU_FLOATS_MAX_N unknowns, ``_lu_floats``)."""

    y = _AsArray("_yl")
    yp = _AsArray("_ypl")
    #: (HISTORY_ROWS, n): a copy of the history
    phi = _AsArray("_p")
    e = _AsArray("_ze")
    iw = _AsArray("_iwl")

    def _v_setup(self, linear_solver: str) -> None:
        self._setup_linear(linear_solver)
        on_floats = fast_paths(self.dae).residual_floats
        if on_floats is None:
            residual = self._residual

            def on_floats(t: float, y: list[float], yp: list[float]) -> list[float]:
                return np.asarray(residual(t, np.array(y), np.array(yp)), dtype=float).tolist()
        #: F(t, y, y') on lists of floats
        self._res_floats = on_floats
        self._rtl, self._atl = self.rtol.tolist(), self.atol.tolist()
        self._keepl = self._keep.tolist()
        self._i2l = self.i2.tolist()
        #: the LU as the step's code reads it (:func:`_lu_names`), or None
        self._lu_entries: list[Any] | None = None

    #: what ``stats["stepper"]`` says; the state is held as lists of floats
    kind = "specialised"
    holds_floats = True

    def state(self) -> tuple[list[float], list[float]]:
        """(y, y') at the last accepted step: the stepper's own lists of n floats (not to be modified)."""
        return self._yl, self._ypl

    def _v_restart(self, y: np.ndarray, yp: np.ndarray) -> float:
        self._yl = np.asarray(y, dtype=float).tolist()
        self._ypl = np.asarray(yp, dtype=float).tolist()
        self._set_weights(self._yl)
        self._p = [[0.0] * self.n for _ in range(HISTORY_ROWS)]
        self._p[0] = list(self._yl)
        self._ze = [0.0] * self.n
        return math.sqrt(sum(a * b * (a * b) for a, b in zip(self._ypl, self._iwl)) / self.n)

    def _set_weights(self, y: list[float]) -> None:
        """The weights 1 / (rtol |y| + atol) as lists (an infinite weight where both are 0, as numpy's
        1 / 0); the error test's with the unknowns it leaves out (excluded INDEX2, masked) at 0."""
        iw = self._iwl = [1.0 / v if v else math.inf for v in (abs(a) * r + b for a, r, b in
                                                              zip(y, self._rtl, self._atl))]
        self._iwe = [w * m for w, m in zip(iw, self._keepl)] if self._masked else iw
        self._iwn = iw

    def _v_history(self, k: int) -> np.ndarray:
        return np.array(self._p[: k + 1])

    def _error_weights(self) -> Any:
        return self._iwe

    def _v_set_history(self, rows: np.ndarray) -> None:
        for j, r in enumerate(np.asarray(rows, dtype=float)):
            self._p[j] = r.tolist()

    def _new_matrix_floats(self, t: float, cj: float) -> bool:
        """The iteration matrix at the prediction (``_zy``, ``_zyp``, lists), factored; ``_lu_entries``
        the LU as the step's code reads it (n <= SUBSTITUTE_MAX_N). False when singular."""
        n = self.n
        self._matrix_cj = cj
        if n > SUBSTITUTE_MAX_N:
            return self._factor_at(t, np.array(self._zy), np.array(self._zyp), cj)
        if self.error_filter:  # (which keeps dF/dy' too)
            if not self._factor_at(t, np.array(self._zy), np.array(self._zyp), cj):
                return False
            lu, piv = self.lin._lu
            entries = lu_entries(lu.tolist(), piv.tolist(), n)
        elif n <= LU_FLOATS_MAX_N:
            entries = self._lu_floats(self._dense.entries(t, self._zy, self._zyp, cj))  # type: ignore[attr-defined]
            self.lin._lu = None  # (the step's code holds the LU)
        else:
            # getrf on the matrix made from the lists, the pivots judged on the floats the step reads
            a = np.array(self._dense.entries(t, self._zy, self._zyp, cj)).reshape((n, n), order="F")
            lu, piv, info = _getrf(a, overwrite_a=True)
            entries = lu_entries(lu.tolist(), piv.tolist(), n) if info == 0 else None
            self.lin._lu = (lu, piv) if entries is not None else None
        if entries is None:
            return False
        self._lu_entries = entries
        return True

    def _filtered_norms(self, k: int) -> tuple[float, float]:
        """With the error filter on: ||P e|| and (k > 1) ||P e + P phi_k|| in the error weights, from the
        history and correction the step's code has stored (``_p``, ``_ze``, ``_iwe``)."""
        p, js = self._p, filtered_rows(k, self.max_order)
        e, *rows = self._filter(np.array([self._ze, *[p[j] for j in js]])).tolist()
        self._e_est = e
        self._fphil = dict(zip(js, rows))
        w = self._iwe
        enorm = _wrms_lists(e, w)
        if k <= 1:
            return enorm, 0.0
        self._dl = [a + b for a, b in zip(self._fphil[k], e)]
        return enorm, _wrms_lists(self._dl, w)

    def _filtered_norm2(self, k: int) -> float:
        """||P e + P phi_k + P phi_{k-1}|| (after :meth:`_filtered_norms`)."""
        return _wrms_lists([a + b for a, b in zip(self._dl, self._fphil[k - 1])], self._iwe)

    def _filtered_norm_up(self, kp1: int) -> float:
        """||P e - P phi_{k+1}||."""
        return _wrms_lists([a - b for a, b in zip(self._e_est, self._fphil[kp1])], self._iwe)


def _wrms_lists(v: list[float], w: list[float]) -> float:
    s = 0.0
    for a, b in zip(v, w):
        c = a * b
        s += c * c
    return math.sqrt(s / len(v))


def lu_entries(rows: list[list[float]], piv: list[int], n: int) -> list[Any] | None:
    """LAPACK's LU (rows of the factored array, 0-based pivots) as the step's code reads it
    (:func:`_lu_names`): the row order, L below the diagonal and U, row by row; None where a pivot is
    not finite (a non-finite Jacobian entry, as LinearSolver.factor judges)."""
    if not all(math.isfinite(rows[i][i]) for i in range(n)):
        return None
    order = list(range(n))
    for i in range(n - 1):
        j = piv[i]
        order[i], order[j] = order[j], order[i]
    lower = [rows[i][j] for i in range(n) for j in range(i)]
    upper = [rows[i][j] for i in range(n) for j in range(i, n)]
    return order + lower + upper


def _lu_names(n: int) -> list[str]:
    """The locals that hold an LU in the step's code (n <= SUBSTITUTE_MAX_N): the row order P<i>,
    then L's entries l<i>_<j> below the diagonal and U's u<i>_<j>, row by row."""
    return ([f"P{i}" for i in range(n)] + [f"l{i}_{j}" for i in range(n) for j in range(i)]
            + [f"u{i}_{j}" for i in range(n) for j in range(i, n)])


# --- rewrite 1 and 2: the rules' blocks inlined, their state in locals ----------------------------
def _rules_functions() -> dict[str, ast.FunctionDef]:
    """The methods of :class:`BDF` as syntax trees, from the rules' source file."""
    tree = ast.parse(inspect.getsource(_rules))
    cls = next(node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "BDF")
    return {f.name: f for f in cls.body if isinstance(f, ast.FunctionDef)}


def _self_call(node: ast.AST, prefix: str = "") -> str | None:
    """The method name of a call ``self.<name>(...)`` whose name starts with ``prefix``, else None."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
            isinstance(node.func.value, ast.Name) and node.func.value.id == "self" and \
            node.func.attr.startswith(prefix):
        return node.func.attr
    return None


def _names(nodes: list[ast.stmt]) -> set[str]:
    return {x.id for node in nodes for x in ast.walk(node) if isinstance(x, ast.Name)}


class _Rename(ast.NodeTransformer):
    def __init__(self, mapping: dict[str, str]) -> None:
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.Name:
        return ast.Name(self.mapping.get(node.id, node.id), node.ctx)


class _Inliner:
    """Inlines the rules' blocks into the function that calls them."""

    def __init__(self, functions: dict[str, ast.FunctionDef]) -> None:
        self.functions = functions

    def body(self, name: str) -> list[ast.stmt]:
        """The statements of method ``name`` with every block call in it inlined."""
        fn = copy.deepcopy(self.functions[name])
        if fn.body and isinstance(fn.body[0], ast.Expr) and isinstance(fn.body[0].value, ast.Constant):
            fn.body = fn.body[1:]  # (the docstring)
        return self._statements(fn.body, fn)

    def _statements(self, stmts: list[ast.stmt], fn: ast.FunctionDef) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for stmt in stmts:
            call = stmt.value if isinstance(stmt, (ast.Expr, ast.Assign)) else None
            block = _self_call(call) if call is not None else None
            if block in BLOCKS:
                target = stmt.targets[0] if isinstance(stmt, ast.Assign) else None
                out += self._inline(block, call, target, _names(fn.body))
                continue
            for field in ("body", "orelse", "finalbody"):
                if isinstance(getattr(stmt, field, None), list):
                    setattr(stmt, field, self._statements(getattr(stmt, field), fn))
            out.append(stmt)
        return out

    def _inline(self, name: str, call: ast.Call, target: ast.expr | None, caller: set[str]) -> list[ast.stmt]:
        fn = self.functions[name]
        body = self.body(name)
        params = [a.arg for a in fn.args.args[1:]]
        if len(call.args) != len(params) or call.keywords:
            raise SyntaxError(f"the rules call {name} with {len(call.args)} positional arguments for {params}")
        returns = [x for x in ast.walk(ast.Module(body, [])) if isinstance(x, ast.Return)]
        if returns and (len(returns) > 1 or body[-1] is not returns[0]):
            raise SyntaxError(f"the rules' block {name} must have one return, as its last statement")
        local = set(params) | {x.id for x in ast.walk(ast.Module(body, []))
                               if isinstance(x, ast.Name) and isinstance(x.ctx, ast.Store)}
        suffix = name.strip("_")
        mapping = {v: f"{v}_{suffix}" for v in local if v in caller}
        body = [_Rename(mapping).visit(s) for s in body]
        stored = {x.id for x in ast.walk(ast.Module(body, []))
                  if isinstance(x, ast.Name) and isinstance(x.ctx, ast.Store)}
        # a parameter never assigned in the block, given a plain name, is that name (no binding)
        forward = {mapping.get(p, p): arg.id for p, arg in zip(params, call.args)
                   if isinstance(arg, ast.Name) and mapping.get(p, p) not in stored}
        bind: list[ast.stmt] = [ast.Assign([ast.Name(mapping.get(p, p), ast.Store())], arg)
                                for p, arg in zip(params, call.args) if mapping.get(p, p) not in forward]
        if returns:
            value = body.pop().value
            if isinstance(target, ast.Name) and isinstance(value, ast.Name) and value.id in stored \
                    and value.id not in forward and target.id not in _names(body):
                forward[value.id] = target.id  # (the block's result is built in the target itself)
            elif target is not None and value is not None:
                body.append(ast.Assign([target], value))
        body = [_Rename(forward).visit(s) for s in body]
        return bind + body


class _Constants(ast.NodeTransformer):
    """The rules' module-level numbers (OK, CONVERGED, MAX_RATE, UROUND, ...) as literals: the same
    values (a float's repr reads back exactly), without a global lookup each time."""

    def __init__(self) -> None:
        self.values = {k: v for k, v in vars(_rules).items()
                       if k.isupper() and type(v) in (int, float) and math.isfinite(v)}

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.values:
            return ast.Constant(self.values[node.id])
        return node


class _StateToLocals(ast.NodeTransformer):
    """``self.<state>`` -> ``st_<state>``, ``self.<constant>`` -> ``cn_<constant>``."""

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        if isinstance(node.value, ast.Name) and node.value.id == "self":
            if node.attr in STATE:
                return ast.Name(f"st_{node.attr}", node.ctx)
            if node.attr in CONSTANTS:
                if not isinstance(node.ctx, ast.Load):
                    raise SyntaxError(f"the rules assign self.{node.attr}, which CONSTANTS lists as read-only")
                return ast.Name(f"cn_{node.attr}", ast.Load())
        return self.generic_visit(node)


def _alias_pairs(stmt: ast.stmt) -> list[tuple[str, str]] | None:
    """(name, constant) for an assignment that only binds names to read-only locals ``cn_*``
    (``psi = cn_psi``, ``psi, beta = (cn_psi, cn_beta)``), else None."""
    if not (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1):
        return None
    target, value = stmt.targets[0], stmt.value
    targets = target.elts if isinstance(target, ast.Tuple) else [target]
    values = value.elts if isinstance(value, ast.Tuple) and isinstance(target, ast.Tuple) else [value]
    if len(targets) != len(values) or not all(isinstance(t, ast.Name) for t in targets) or \
            not all(isinstance(v, ast.Name) and v.id.startswith("cn_") for v in values):
        return None
    return [(t.id, v.id) for t, v in zip(targets, values)]


def _propagate_aliases(body: list[ast.stmt]) -> list[ast.stmt]:
    """A local that the rules bind only ever to one read-only attribute (``psi = self.psi``, now
    ``psi = cn_psi``) is replaced by it, and the bindings go: the rules read well with short names,
    and the specialised code does not pay for them."""
    module = ast.Module(body, [])
    stores: dict[str, int] = {}
    for x in ast.walk(module):
        if isinstance(x, ast.Name) and isinstance(x.ctx, ast.Store):
            stores[x.id] = stores.get(x.id, 0) + 1
    bound: dict[str, set[str]] = {}
    counts: dict[str, int] = {}
    for stmt in ast.walk(module):
        for name, const in _alias_pairs(stmt) or []:  # type: ignore[arg-type]
            bound.setdefault(name, set()).add(const)
            counts[name] = counts.get(name, 0) + 1
    alias = {name: next(iter(c)) for name, c in bound.items() if len(c) == 1 and counts[name] == stores[name]}

    class Drop(ast.NodeTransformer):
        def generic_visit(self, node: ast.AST) -> ast.AST:
            super().generic_visit(node)
            for field in ("body", "orelse", "finalbody"):
                stmts = getattr(node, field, None)
                if isinstance(stmts, list) and stmts and isinstance(stmts[0], ast.stmt):
                    kept = [s for s in stmts if not (_alias_pairs(s) and all(n in alias for n, _ in _alias_pairs(s)))]
                    setattr(node, field, kept or ([ast.Pass()] if field == "body" else []))
            return node

    module = _Rename(alias).visit(Drop().visit(module))
    return module.body


class _UnrollOrders(ast.NodeTransformer):
    """``for i in orders(k): body`` -> one branch for each order k = 1 .. MAX_ORDER, the body written
    out for i = 1 .. k with i a constant (and sums and differences of constants folded)."""

    def visit_For(self, node: ast.For) -> Any:
        self.generic_visit(node)
        it = node.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "orders"
                and len(it.args) == 1 and isinstance(it.args[0], ast.Name) and isinstance(node.target, ast.Name)):
            return node
        if node.orelse or any(isinstance(x, (ast.Break, ast.Continue)) for s in node.body for x in ast.walk(s)):
            raise SyntaxError(f"a loop over orders(...) (line {node.lineno}) must have no break, continue or else")
        k, var = it.args[0].id, node.target.id
        branches = None
        for kk in reversed(range(1, _rules.MAX_ORDER + 1)):
            body = [_Fold(var, i).visit(copy.deepcopy(s)) for i in range(1, kk + 1) for s in node.body]
            test = ast.Compare(ast.Name(k, ast.Load()), [ast.Eq()], [ast.Constant(kk)])
            branches = ast.If(test, body or [ast.Pass()], [branches] if branches is not None else [])
        return branches


class _Fold(ast.NodeTransformer):
    """The name ``var`` as the constant ``value``, and a sum or difference of two constants folded."""

    def __init__(self, var: str, value: int) -> None:
        self.var, self.value = var, value

    def visit_Name(self, node: ast.Name) -> ast.AST:
        return ast.Constant(self.value) if node.id == self.var and isinstance(node.ctx, ast.Load) else node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.left, ast.Constant) and isinstance(node.right, ast.Constant) and \
                isinstance(node.op, (ast.Add, ast.Sub)) and all(type(c.value) is int for c in (node.left, node.right)):
            a, b = node.left.value, node.right.value
            return ast.Constant(a + b if isinstance(node.op, ast.Add) else a - b)
        return node


def _check_operations(body: list[ast.stmt]) -> None:
    """Every vector operation is a statement ``self._v_<op>(...)`` or ``target = self._v_<op>(...)``."""
    allowed = {id(s.value) for s in ast.walk(ast.Module(body, [])) if isinstance(s, (ast.Expr, ast.Assign))}
    for node in ast.walk(ast.Module(body, [])):
        op = _self_call(node, "_v_")
        if op is not None and id(node) not in allowed:
            raise SyntaxError(f"the rules use self.{op}(...) inside an expression (line {node.lineno}); "
                              "a vector operation must be a statement of its own")


# --- rewrite 3: the vector operations on floats -----------------------------------------------------
_OPERATION = re.compile(r"^(\s*)(?:(.+?) = )?self\.(_v_\w+)\((.*)\)$")


class _FloatCode:
    """For size n, each vector operation's straight-line code: a method of the operation's targets (a
    list of their source texts) and arguments (source texts) that returns lines. The locals: y, y',
    the correction and a Newton correction are y<i>, q<i>, e<i>, d<i>; the history phi is z<j>_<i>;
    the weights are the lists iwl (all), iwe (the error test's), iwn (the Newton test's)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.rn = range(n)
        self.lu_load = f"{', '.join(_lu_names(n))}, = self._lu_entries" if n <= SUBSTITUTE_MAX_N else None

    def table(self) -> dict[str, Callable[..., list[str]]]:
        """The code of each operation ``_v_<name>``, by that name."""
        return {f"_v_{name}": getattr(self, name) for name in (
            "first", "new_coefficients", "scale", "unscale", "i2_weights", "predict", "residual", "not_finite",
            "new_matrix", "newton", "note_correction", "error_norms", "error_norm2", "error_norm_up", "note_error",
            "accept")}

    # --- pieces ---
    def vec(self, fmt: str) -> str:
        return "[" + ", ".join(fmt.format(i=i) for i in self.rn) + "]"

    def each(self, fmt: str) -> str:
        return "; ".join(fmt.format(i=i) for i in self.rn)

    def norm(self, fmt: str, into: str) -> list[str]:
        """into = the weighted RMS of the n terms fmt (each term once into b<i>, then the squares summed
        in order)."""
        return ["; ".join(f"b{i} = {fmt.format(i=i)}" for i in self.rn),
                f"{into} = _sqrt(({' + '.join(f'b{i} * b{i}' for i in self.rn)}) / {self.n})"]

    def row(self, j: int) -> str:
        return ", ".join(f"z{j}_{i}" for i in self.rn)

    @staticmethod
    def by_value(var: str, values: range, branch: Callable[[int], list[str]]) -> list[str]:
        """Straight-line code for each value of ``var`` in ``values``."""
        out: list[str] = []
        for v in values:
            out += [f"{'if' if v == values[0] else 'elif'} {var} == {v}:", *("    " + x for x in branch(v))]
        return out

    def by_order(self, k: str, branch: Callable[[int], list[str]]) -> list[str]:
        return self.by_value(k, range(1, HISTORY_ROWS - 1), branch)

    def store_rows(self) -> list[str]:
        return [f"p[{j}] = [{self.row(j)}]" for j in range(HISTORY_ROWS)]

    # --- the operations (as ArrayVectors' methods of the same names) ---
    def first(self, t: list[str], h: str) -> list[str]:
        return ["v = self._ypl; " + self.each(f"z1_{{i}} = v[{{i}}] * {h}")]

    def new_coefficients(self, t: list[str], k: str) -> list[str]:
        return []  # (the predictor reads gamma where it needs it)

    def scale(self, t: list[str], lo: str, hi: str, op: str = "*") -> list[str]:
        # phi_j times (or over) beta_j for lo <= j < hi (1 <= lo, hi <= MAX_ORDER + 1)
        return [line for j in range(1, HISTORY_ROWS - 1) for line in (
            f"if {lo} <= {j} < {hi}:", f"    c = cn_beta[{j}]; " + self.each(f"z{j}_{{i}} {op}= c"))]

    def unscale(self, t: list[str], lo: str, hi: str) -> list[str]:
        return self.scale(t, lo, hi, "/")

    def i2_weights(self, t: list[str], h: str, relax: str) -> list[str]:
        # (the error weights without the unknowns the test leaves out; the Newton weights with every one)
        tested = self.vec("iwl[{i}] * c if m{i} else iwl[{i}] * keep[{i}]")
        scaled = self.vec("iwl[{i}] * c if m{i} else iwl[{i}]")
        return ["if not exclude_i2:", f"    c = abs({h})", f"    iwe = {tested}",
                f"if {relax}:", f"    c = min(abs({h}), 1.0)", f"    iwn = {scaled}", "else:", "    iwn = iwl"]

    def predict(self, t: list[str], k: str) -> list[str]:
        # y = phi_0 + ... + phi_k and y' = gamma_1 phi_1 + ... + gamma_k phi_k, summed in that order
        def branch(kk: int) -> list[str]:
            js = range(kk + 1)
            return ["; ".join(f"gm{j} = cn_gamma[{j}]" for j in js[1:]),
                    *(f"y{i} = " + " + ".join(f"z{j}_{i}" for j in js) for i in self.rn),
                    *(f"q{i} = " + " + ".join(f"gm{j} * z{j}_{i}" for j in js[1:]) for i in self.rn)]
        return [*self.by_order(k, branch), " = ".join(f"e{i}" for i in self.rn) + " = 0.0",
                *self.norm("y{i} * iwl[{i}]", t[0])]

    def residual(self, t: list[str], tt: str) -> list[str]:
        return [f"F = res({tt}, {self.vec('y{i}')}, {self.vec('q{i}')})"]

    def not_finite(self, t: list[str]) -> list[str]:
        # (the sum is finite where every entry is; one that overflows sends it to the list)
        return ["fs = " + " + ".join(f"F[{i}]" for i in self.rn),
                f"{t[0]} = [names[i] for i, r in enumerate(F) if not isfinite(r)][:3] if fs - fs != 0.0 else ()"]

    def new_matrix(self, t: list[str], tt: str, cj: str) -> list[str]:
        return [f"self._zy = {self.vec('y{i}')}; self._zyp = {self.vec('q{i}')}",
                f"{t[0]} = self._new_matrix_floats({tt}, {cj})",
                *([f"if {t[0]}:", "    " + self.lu_load] if self.lu_load else [])]

    def newton(self, t: list[str], scale: str, cj: str) -> list[str]:
        n, rn, each = self.n, self.rn, self.each
        if n > SUBSTITUTE_MAX_N:  # LAPACK's substitutions on an array made from the residual
            lines = ["lu, pv = self.lin._lu",
                     ", ".join(f"d{i}" for i in rn) + ", = _getrs(lu, pv, np.array(F))[0].tolist()"]
        else:  # the LU's row order and entries in locals (_lu_names)
            lines = [each("b{i} = F[P{i}]")]
            for i in range(1, n):  # forward: L unit lower triangular
                lines.append(f"b{i} -= " + " + ".join(f"l{i}_{j} * b{j}" for j in range(i)))
            for i in reversed(rn):  # back: U upper triangular
                rest = " - ".join([f"b{i}"] + [f"u{i}_{j} * d{j}" for j in range(i + 1, n)])
                lines.append(f"d{i} = ({rest}) / u{i}_{i}")
        return lines + [f"if {scale} != 1.0:", "    " + each(f"d{{i}} *= {scale}"),
                        each("y{i} -= d{i}"), each(f"q{{i}} -= d{{i}} * {cj}"), each("e{i} -= d{i}"),
                        *self.norm("d{i} * iwn[{i}]", t[0])]

    def note_correction(self, t: list[str]) -> list[str]:
        return [f"self._dom = ({self.vec('d{i}')}, iwn)"]

    def error_norms(self, t: list[str], k: str) -> list[str]:
        out, out1 = t[0].split(", ")
        terms = self.by_value(k, range(2, HISTORY_ROWS - 1), lambda j: [self.each(f"dl{{i}} = z{j}_{{i}} + e{{i}}")])
        return ["if self.error_filter:", *("    " + x for x in self.store_rows()),
                f"    self._ze = {self.vec('e{i}')}", "    self._iwe = iwe",
                f"    {out}, {out1} = self._filtered_norms({k})",
                "else:", *("    " + x for x in self.norm("e{i} * iwe[{i}]", out)),
                f"    if {k} <= 1:", f"        {out1} = 0.0", "    else:",
                *("        " + x for x in terms), *("        " + x for x in self.norm("dl{i} * iwe[{i}]", out1))]

    def error_norm2(self, t: list[str], k: str) -> list[str]:
        return ["if self.error_filter:", f"    {t[0]} = self._filtered_norm2({k})", "else:",
                *("    " + x for x in self.by_value(k, range(3, HISTORY_ROWS - 1), lambda kk: self.norm(
                    f"(dl{{i}} + z{kk - 1}_{{i}}) * iwe[{{i}}]", t[0])))]

    def error_norm_up(self, t: list[str], kp1: str) -> list[str]:
        return ["if self.error_filter:", f"    {t[0]} = self._filtered_norm_up({kp1})", "else:",
                *("    " + x for x in self.by_value(kp1, range(2, HISTORY_ROWS), lambda j: self.norm(
                    f"(e{{i}} - z{j}_{{i}}) * iwe[{{i}}]", t[0])))]

    def note_error(self, t: list[str]) -> list[str]:
        return [f"self._dom = (self._e_est if self.error_filter else {self.vec('e{i}')}, iwe)"]

    def accept(self, t: list[str], k: str) -> list[str]:
        # phi_{k+1} = e, then phi_j += phi_{j+1} for j = k .. 0; the new point and its weights, as
        # FloatBDF._set_weights makes them
        each = self.each

        def branch(kk: int) -> list[str]:
            return [each(f"z{kk + 1}_{{i}} = e{{i}}"),
                    *(each(f"z{j}_{{i}} = z{j}_{{i}} + z{j + 1}_{{i}}") for j in range(kk, -1, -1))]
        return [*self.by_order(k, branch), f"acc = ({', '.join(f'{v}{i}' for v in 'yqe' for i in self.rn)})",
                each("v{i} = abs(y{i}) * rtl[{i}] + atl[{i}]"),
                f"iwl = iwn = {self.vec('1.0 / v{i} if v{i} else _inf')}",
                f"iwe = {self.vec('iwl[{i}] * keep[{i}]')} if masked else iwl"]


def _prologue(n: int) -> list[str]:
    """The vectors into locals when ``_steps`` starts."""
    lines = ["p = self._p; res = self._res_floats; names = self.names", "rtl = self._rtl; atl = self._atl",
             "keep = self._keepl; exclude_i2 = self._exclude_i2; masked = self._masked",
             f"{', '.join(f'm{i}' for i in range(n))}, = self._i2l",
             "iwl = self._iwl; iwe = self._iwe; iwn = self._iwn",
             *(f"{', '.join(f'z{j}_{i}' for i in range(n))}, = p[{j}]" for j in range(HISTORY_ROWS)), "acc = None"]
    if n <= SUBSTITUTE_MAX_N:
        lines += ["if self._lu_entries is not None:", f"    {', '.join(_lu_names(n))}, = self._lu_entries"]
    return lines


def _epilogue(n: int) -> list[str]:
    """The vectors back into attributes when ``_steps`` returns: the rows 0..kold+1 of phi, the only
    ones a later step reads before it writes them, the weights, and y, y', e of the last accepted step."""
    rows = [f"p[{j}] = [{', '.join(f'z{j}_{i}' for i in range(n))}]" for j in range(HISTORY_ROWS)]
    lines: list[str] = []
    for kk in range(HISTORY_ROWS - 1):
        lines += [f"{'if' if kk == 0 else 'elif'} st_kold == {kk}:", *("    " + r for r in rows[: kk + 2])]
    acc = [f"ac{i}" for i in range(3 * n)]
    return lines + ["self._iwl = iwl; self._iwe = iwe; self._iwn = iwn", "if acc is not None:",
                    f"    {', '.join(acc)}, = acc",
                    f"    self._yl = [{', '.join(acc[:n])}]; self._ypl = [{', '.join(acc[n:2 * n])}]",
                    f"    self._ze = [{', '.join(acc[2 * n:])}]"]


def _assigned(lines: list[str]) -> set[str]:
    """The names that a block of statements (indented as one) assigns."""
    tree = ast.parse(textwrap.dedent("\n".join(lines)))
    scoped = (ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp, ast.Lambda)
    inner = {id(x) for c in ast.walk(tree) if isinstance(c, scoped) for x in ast.walk(c)}
    return {x.id for x in ast.walk(tree)
            if isinstance(x, ast.Name) and isinstance(x.ctx, ast.Store) and id(x) not in inner}


def _expand_operations(lines: list[str], ops: dict[str, Callable[..., list[str]]]) -> tuple[list[str], set[str]]:
    """The lines with every vector operation written out, and the names its code assigns (beyond
    the operation's targets)."""
    out: list[str] = []
    assigned: set[str] = set()
    for line in lines:
        m = _OPERATION.match(line)
        if m is None or "self._v_" not in line:
            out.append(line)
            continue
        indent, target, op, _ = m.groups()
        call = ast.parse(line.strip()).body[0]
        args = [ast.unparse(a) for a in (call.value.args if isinstance(call, (ast.Expr, ast.Assign)) else [])]
        if op not in ops:
            raise SyntaxError(f"no float code for the vector operation {op}")
        code = ops[op]([target] if target else [], *args)
        if code:
            assigned |= _assigned(code) - (_assigned([line.strip()]) if target else set())
        out += [indent + x for x in code]
    return out, assigned


def stepper_source(n: int) -> str:
    """The source of the module that defines ``BDF<n>``, the stepper specialised to n unknowns."""
    inliner = _Inliner(_rules_functions())
    body = _propagate_aliases([_Constants().visit(_UnrollOrders().visit(_StateToLocals().visit(s)))
                               for s in inliner.body("_steps")])
    module = ast.fix_missing_locations(ast.Module(body, []))
    _check_operations(module.body)
    left = sorted({b for node in ast.walk(module) if (b := _self_call(node)) in BLOCKS})
    if left:
        raise SyntaxError(f"the rules call the blocks {left} inside expressions; a block call must be a statement "
                          "of its own (self._block(...) or target = self._block(...))")
    rules_names = _names(module.body)
    text, assigned = _expand_operations(ast.unparse(module).splitlines(), _FloatCode(n).table())
    clash = sorted(rules_names & (assigned | _assigned(_prologue(n)) | _assigned(_epilogue(n))))
    if clash:
        raise SyntaxError(f"the rules use names that the float code of the vector operations assigns: {clash}")
    used = _names(ast.parse("\n".join(text)).body)
    header_names = {"math", "np", "_getrs", "FloatBDF", "_sqrt", "_inf", "isfinite"}
    rules_globals = sorted(name for name in used - header_names if not name.startswith("__")
                           and name in vars(_rules) and not inspect.ismodule(vars(_rules)[name]))
    ind = "    "
    lines = [
        "import math",
        "import numpy as np",
        "from scipy.linalg.lapack import dgetrs as _getrs",
        f"from bondflow.solver.bdf import {', '.join(rules_globals)}" if rules_globals else "",
        "from bondflow.solver.specialise import FloatBDF",
        "_sqrt, _inf, isfinite = math.sqrt, math.inf, math.isfinite",
        "",
        "",
        f"class BDF{n}(FloatBDF):",
        f'{ind}"""The BDF stepper for n = {n}."""',
        "",
        f"{ind}def _steps(self, t_out, count):",
        *(f"{ind * 2}st_{s} = self.{s}" for s in STATE),
        *(f"{ind * 2}cn_{c} = self.{c}" for c in CONSTANTS),
        *(ind * 2 + x for x in _prologue(n)),
        f"{ind * 2}try:",
        *(ind * 3 + x for x in text),
        f"{ind * 2}finally:",
        *(ind * 3 + x for x in _epilogue(n)),
        *(f"{ind * 3}self.{s} = st_{s}" for s in STATE),
    ]
    if n <= LU_FLOATS_MAX_N:
        lines += ["", *(ind + x for x in _lu_source(n))]
    return "\n".join(lines) + "\n"


def _lu_source(n: int) -> list[str]:
    """``_lu_floats(a)``: the LU of the (n, n) matrix whose entries, column by column, are the list a,
    as :func:`_lu_names` lists it, or None where a pivot is zero or not finite. The entries live in
    locals a<i>_<k> (the row now in place i, column k); a row interchange swaps two rows' locals."""
    rn = range(n)

    def row(i: int) -> list[str]:
        return [f"a{i}_{k}" for k in rn]

    out = ["def _lu_floats(self, a):"]
    out += [f"    {', '.join(row(i))} = {', '.join(f'a[{k * n + i}]' for k in rn)}" for i in rn]
    out.append(f"    {', '.join(f'o{i}' for i in rn)} = {', '.join(str(i) for i in rn)}")
    for j in rn:
        pivot = f"a{j}_{j}"
        if j < n - 1:
            # (|x| written out; the first of equal magnitudes stays the pivot, as idamax picks it)
            out.append(f"    m = {j}; big = {pivot} if {pivot} >= 0.0 else -{pivot}")
            for i in range(j + 1, n):
                out += [f"    v = a{i}_{j} if a{i}_{j} >= 0.0 else -a{i}_{j}", f"    if v > big: big = v; m = {i}"]
            for i in range(j + 1, n):
                lhs = ", ".join([*row(j), *row(i), f"o{j}", f"o{i}"])
                rhs = ", ".join([*row(i), *row(j), f"o{i}", f"o{j}"])
                out.append(f"    {'if' if i == j + 1 else 'elif'} m == {i}: {lhs} = {rhs}")
        out.append(f"    if not ({pivot} != 0.0 and -_inf < {pivot} < _inf):")
        out.append("        return None")
        for i in range(j + 1, n):
            out.append(f"    l = a{i}_{j} = a{i}_{j} / {pivot}")
            if j + 1 < n:
                out.append("    " + "; ".join(f"a{i}_{k} -= l * a{j}_{k}" for k in range(j + 1, n)))
    lower = [f"a{i}_{j}" for i in rn for j in range(i)]
    upper = [f"a{i}_{j}" for i in rn for j in range(i, n)]
    out.append(f"    return [{', '.join([*(f'o{i}' for i in rn), *lower, *upper])}]")
    return out
