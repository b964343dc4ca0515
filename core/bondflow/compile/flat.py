"""A small compiled model as straight-line Python on floats: its residual, its event functions and its
dense iteration matrix, one generated function each.

A :class:`~bondflow.compile.system.CompiledDAE` evaluates each component type's kernel over index
arrays. For the few instances of most mechatronic models, numpy's fixed cost of about 1 us a call
dominates, and gathering the local unknowns, scattering the outputs and the junction product cost
more than the kernels themselves (a 6-unknown mass-spring-damper: 25 us a residual). The functions
here write out every instance's kernel float code (:attr:`bondflow.compile.kernels.Kernel.float_defs`,
its locals renamed for the instance, its local unknowns read straight from y and y': ``v0_2_1 =
-y[4]``), and the junction balances and the matrix entries as sums, in the order numpy sums them
(2.1 us for that residual). They agree with the vectorised calls to roundoff: the arithmetic is the
same, in the same order, but the kernels' float code calls math's functions where the vectorised
calls have numpy's (:mod:`bondflow.compile.floatmath`). A float function of another form than the
kernel printer's is called instead, with lists made for the instance. Each function is a generated
module (:func:`flat_function`), a file that tracebacks show.

Parameters and modes are read from the groups at every call (``Group.PXt``, ``Group.M``): a changed
parameter or a switched mode needs no new code. Where math raises (a domain error or an overflow,
where numpy gives inf or nan), the caller evaluates with numpy instead.
"""

from __future__ import annotations

import ast
import copy
import re
import textwrap
from typing import TYPE_CHECKING, Any
from collections.abc import Callable

import numpy as np

from ..cache import generated_module

if TYPE_CHECKING:
    from .system import CompiledDAE, Group

#: The errors on which a caller falls back to numpy (math's domain error or overflow, a complex power).
FLOAT_ERRORS = (ArithmeticError, ValueError, TypeError)


def _signed(s: float, x: str) -> str:
    """s * x, written as numpy's product rounds (a sign is exact)."""
    return x if s == 1 else f"-{x}" if s == -1 else f"{x} * {float(s)!r}"


def _term(s: float, x: str) -> str:
    """'+ s * x' as a term of a sum (a - b is a + (-b) bit for bit)."""
    return f"+ {x}" if s == 1 else f"- {x}" if s == -1 else f"+ {x} * {float(s)!r}"


def _call(gi: int, g: Group, j: int, call: str) -> str:
    """The call of group gi's kernel on floats for its instance j."""
    v = ", ".join(_signed(g.S[a, j], f"y[{g.L[a, j]}]") for a in range(g.L.shape[0]))
    d = ", ".join(_signed(g.Sd[a, j], f"yp[{g.Ld[a, j]}]") for a in range(g.Ld.shape[0]))
    m = f"m{gi}[{j}]" if g.M.shape[0] else "_NONE"
    return f"{call}{gi}(t, [{v}], [{d}], p{gi}[{j}], {m}, 1)"


#: What stands for an instance's suffix in a kernel's template (no printed name contains it)
_MARK = "__i"


class _Rename(ast.NodeTransformer):
    """A kernel function's statements as a template: its locals marked, N = 1, numpy.f -> _np_f."""

    def __init__(self, local: set[str]):
        self.local = local

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.local:
            return ast.Name(node.id + _MARK, node.ctx)
        if node.id == "N":
            return ast.Constant(1)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        if isinstance(node.value, ast.Name) and node.value.id == "numpy":
            return ast.Name(f"_np_{node.attr}", ast.Load())
        return self.generic_visit(node)


#: a template's items: ("load", name, array, index) of a V, D, P or M item; ("out", i, expr);
#: ("set", name, expr), names and expressions with _MARK for the instance's suffix
_Item = tuple[str, Any, Any, Any]


def _template(fn: ast.FunctionDef) -> list[_Item] | None:
    """A kernel float function's statements as a template for its instances; None where the
    function is not of the form the kernel printer writes (loads of V, D, P, M items, assignments,
    ``out = numpy.empty(...)``, ``out[i] = ...``, return)."""
    local = {t.id for st in fn.body if isinstance(st, ast.Assign) for t in st.targets if isinstance(t, ast.Name)}
    local.discard("out")
    rename = _Rename(local)
    items: list[_Item] = []
    for st in fn.body:
        if isinstance(st, ast.Return):
            continue
        if not (isinstance(st, ast.Assign) and len(st.targets) == 1):
            return None
        target, value = st.targets[0], st.value
        if isinstance(target, ast.Name) and target.id == "out":
            continue  # (numpy.empty: the outputs are names)
        if isinstance(target, ast.Subscript):
            if not (isinstance(target.value, ast.Name) and target.value.id == "out"
                    and isinstance(target.slice, ast.Constant)):
                return None
            items.append(("out", target.slice.value, ast.unparse(rename.visit(copy.deepcopy(value))), None))
            continue
        if not isinstance(target, ast.Name):
            return None
        if isinstance(value, ast.Subscript) and isinstance(value.value, ast.Name) and \
                value.value.id in ("V", "D", "P", "M") and isinstance(value.slice, ast.Constant):
            items.append(("load", target.id + _MARK, value.value.id, value.slice.value))
            continue
        items.append(("set", target.id + _MARK, ast.unparse(rename.visit(copy.deepcopy(value))), None))
    arrays = {"V", "D", "P", "M"}
    if any(isinstance(x, ast.Name) and x.id in arrays for kind, _, expr, _ in items if kind != "load"
           for x in ast.walk(ast.parse(expr))):
        return None  # (an array read inside an expression: no name to give it)
    return items


def _instance(gi: int, g: Group, j: int, template: list[_Item] | None, prefix: str, out: str,
              count: int) -> list[str]:
    """Instance j of group gi: its kernel's float function written out from its template (or, where
    there is none, called), its outputs assigned to ``{out}_{i}`` for i < count."""
    if template is None:
        return [f"    {_outputs(out, count)}= {_call(gi, g, j, prefix)}"]
    suffix = f"_{gi}_{j}"
    lines = []
    for kind, a, b, c in template:
        if kind == "load":
            src = (_signed(g.S[c, j], f"y[{g.L[c, j]}]") if b == "V" else
                   _signed(g.Sd[c, j], f"yp[{g.Ld[c, j]}]") if b == "D" else
                   f"p{gi}[{j}][{c}]" if b == "P" else f"m{gi}[{j}][{c}]")
            lines.append(f"    {a.replace(_MARK, suffix)} = {src}")
        elif kind == "out":
            lines.append(f"    {out}_{a} = {b.replace(_MARK, suffix)}")
        else:
            lines.append(f"    {a.replace(_MARK, suffix)} = {b.replace(_MARK, suffix)}")
    return lines


def _instances(gi: int, g: Group, call: str, prefix: str, out: str, count: int) -> list[str]:
    """Every instance of group gi (``{out}`` with {j} for the instance)."""
    fn = g.kernel.float_defs.get(call)
    template = _template(fn) if fn is not None else None
    return [ln for j in range(g.N) for ln in _instance(gi, g, j, template, prefix, out.format(j=j), count)]


def _reads(gi: int, g: Group) -> list[str]:
    """The group's parameters and modes by instance, read at the call."""
    out = [f"    p{gi} = G{gi}.PXt"]
    if g.M.shape[0]:
        out.append(f"    m{gi} = G{gi}.M.T.tolist()")
    return out


def _outputs(name: str, count: int) -> str:
    return "".join(f"{name}_{e}, " for e in range(count))


def residual_source(dae: CompiledDAE) -> str:
    """``residual(t, y, yp)`` -> F as a list (n,), from y, yp lists (n,)."""
    rows: list[str | None] = [None] * dae.n
    lines = ["def residual(t, y, yp):"]
    for gi, g in enumerate(dae.groups):
        lines += _reads(gi, g)
        k = g.kernel
        if not k.n_eq:
            continue
        lines += _instances(gi, g, "residual", "res", f"r{gi}_{{j}}", k.n_eq)
        for j in range(g.N):
            for i in range(k.n_eq):
                rows[g.row0 + i * g.N + j] = f"r{gi}_{j}_{i}"
    A = dae.A.tocsr()
    for r in range(A.shape[0]):
        # scipy's product sums each row from 0.0 in the stored order
        terms = " ".join(_term(a, f"y[{c}]") for a, c in zip(A.data[A.indptr[r]:A.indptr[r + 1]],
                                                              A.indices[A.indptr[r]:A.indptr[r + 1]]))
        rows[dae.jrow0 + r] = f"0.0 {terms}"
    if any(r is None for r in rows):
        raise ValueError("internal: the groups and junctions do not cover every row")
    lines.append("    return [" + ", ".join(rows) + "]")  # type: ignore[arg-type]
    return "\n".join(lines) + "\n"


def events_source(dae: CompiledDAE) -> str:
    """``events(t, y, yp)`` -> the event functions as a list (n_events,)."""
    out: list[str | None] = [None] * dae.n_events
    lines = ["def events(t, y, yp):"]
    for gi, g in enumerate(dae.groups):
        k = g.kernel
        if not k.n_events:
            continue
        lines += _reads(gi, g)
        lines += _instances(gi, g, "events", "ev", f"g{gi}_{{j}}", k.n_events)
        for j in range(g.N):
            for i in range(k.n_events):
                out[g.ev0 + i * g.N + j] = f"g{gi}_{j}_{i}"
    lines.append("    return [" + ", ".join(out) + "]")  # type: ignore[arg-type]
    return "\n".join(lines) + "\n"


def _jacobian_terms(dae: CompiledDAE) -> tuple[list[str], dict[int, list[str]], dict[int, list[tuple[float, str]]]]:
    """Every instance's partial derivatives written out (the statements), and the terms of each
    column-major position (n * n) of dF/dy (signed, the junctions' coefficients after the kernels'
    values) and of dF/dy' ((sign, name)), in the order of the compiled model's value arrays."""
    n = dae.n
    lines: list[str] = []
    names: list[list[list[str]]] = []
    for gi, g in enumerate(dae.groups):
        k = g.kernel
        nj = len(k.jac_y) + len(k.jac_yp)
        names.append([[f"j{gi}_{j}_{e}" for e in range(nj)] for j in range(g.N)])
        if not nj:
            continue
        lines += _reads(gi, g)
        lines += _instances(gi, g, "jacobian", "jac", f"j{gi}_{{j}}", nj)
    ty: dict[int, list[str]] = {}
    tp: dict[int, list[tuple[float, str]]] = {}
    for gi, g in enumerate(dae.groups):
        for e, (i, a) in enumerate(g.kernel.jac_y):
            for j in range(g.N):
                ty.setdefault(int(g.L[a, j]) * n + g.row0 + i * g.N + j, []).append(_term(g.S[a, j], names[gi][j][e]))
    A = dae.A.tocoo()
    for r, col, a in zip(A.row, A.col, A.data):
        ty.setdefault(int(col) * n + dae.jrow0 + int(r), []).append(f"+ {float(a)!r}")
    for gi, g in enumerate(dae.groups):
        ny = len(g.kernel.jac_y)
        for e, (i, a) in enumerate(g.kernel.jac_yp):
            for j in range(g.N):
                tp.setdefault(int(g.L[a, j]) * n + g.row0 + i * g.N + j, []).append((g.S[a, j], names[gi][j][ny + e]))
    return lines, ty, tp


def _sum(terms: list[str]) -> str:
    """A sum from 0.0, as numpy's bincount adds (0.0 + -0.0 is 0.0)."""
    return "0.0 " + " ".join(terms)


def matrix_source(dae: CompiledDAE) -> tuple[str, np.ndarray]:
    """``matrix(t, y, yp, c)`` -> the entries of dF/dy + c dF/dy' that can be nonzero, as a list, and
    their column-major positions in the (n, n) matrix (ascending). Each entry sums its terms from 0.0
    in the order of :meth:`CompiledDAE.iteration_matrix_dense` (every dF/dy value, the junctions'
    coefficients, then c times every dF/dy' value), as its bincount does."""
    lines, ty, tp = _jacobian_terms(dae)
    terms = {pos: list(v) for pos, v in ty.items()}
    for pos, v in tp.items():
        # c * (x * s): c * (-x) is -(c * x) bit for bit
        terms.setdefault(pos, []).extend(f"+ c * {x}" if s == 1 else f"- c * {x}" if s == -1
                                         else f"+ c * ({x} * {float(s)!r})" for s, x in v)
    order = sorted(terms)
    body = ["def matrix(t, y, yp, c):", *lines, "    return [" + ", ".join(_sum(terms[p]) for p in order) + "]"]
    return "\n".join(body) + "\n", np.array(order, dtype=np.int64)


def jacobians_source(dae: CompiledDAE) -> tuple[str, tuple[np.ndarray, np.ndarray]]:
    """``jacobians(t, y, yp)`` -> (the entries of dF/dy, those of dF/dy') that can be nonzero, as
    lists, and their row-major positions (ascending); each summed as the CSC Jacobians'
    duplicates are (:class:`bondflow.compile.system.Pattern`)."""
    lines, ty, tp = _jacobian_terms(dae)
    n = dae.n
    row_major = lambda p: (p % n) * n + p // n  # noqa: E731
    oy, op = sorted(ty, key=row_major), sorted(tp, key=row_major)
    ys = ", ".join(_sum(ty[p]) for p in oy)
    ps = ", ".join(_sum([_term(s, x) for s, x in tp[p]]) for p in op)
    body = ["def jacobians(t, y, yp):", *lines, f"    return [{ys}], [{ps}]"]
    return "\n".join(body) + "\n", (np.array([row_major(p) for p in oy], dtype=np.int64),
                                     np.array([row_major(p) for p in op], dtype=np.int64))


_SOURCES = {"residual": (residual_source, "res", "residual"), "events": (events_source, "ev", "events"),
            "matrix": (matrix_source, "jac", "jacobian"), "jacobians": (jacobians_source, "jac", "jacobian")}


def flat_function(dae: CompiledDAE, what: str) -> Callable[..., list[float]] | None:
    """The generated ``what`` ("residual", "events", "matrix" or "jacobians") of dae, or None where a
    kernel it calls has no float code.

    Its code is a generated module (:func:`bondflow.cache.generated_module`) whose ``make(...)``
    takes the groups ``G<i>`` (their parameters and modes, read at every call) and the kernels'
    float functions ``<prefix><i>`` (for instances not written out) and returns the function; the
    text depends on the model's structure only, so models alike share one file."""
    make, prefix, call = _SOURCES[what]
    objects: dict[str, Any] = {}
    for gi, g in enumerate(dae.groups):
        if what == "events" and not g.kernel.n_events:
            continue
        one = g.kernel.on_floats.get(call)
        if one is None:
            return None
        objects[f"{prefix}{gi}"], objects[f"G{gi}"] = one[0], g
    made = make(dae)
    source, positions = made if isinstance(made, tuple) else (made, None)
    factory = f"def make({', '.join(objects)}):\n" + textwrap.indent(source, "    ") + f"    return {what}\n"
    module = generated_module(f"flat_{what}_n{dae.n}", factory, _header(dae, what, source))
    fn = module.make(**objects)
    if positions is not None:
        fn.positions = positions
    if what == "matrix":
        fn.position_list = positions.tolist()
    return fn


def _header(dae: CompiledDAE, what: str, source: str) -> str:
    """What made a generated file of :func:`flat_function`, and the imports its code needs."""
    types = ", ".join(f"{g.kernel.type_name} x{g.N}" for g in dae.groups)
    used = sorted(set(re.findall(r"\b_np_(\w+)", source)))
    lines = [f"# Generated by bondflow.compile.flat: the {what} of a compiled model of {dae.n} unknowns",
             f"# ({types}; {dae.A.shape[0]} junction rows),",
             "# every instance's kernel float code written out, on Python floats (numpy's functions from",
             "# bondflow.compile.floatmath, as _np_<name>). Do not edit: bondflow writes it again from the model",
             "# (a file named by a hash of its text).",
             "import functools",
             "",
             "from bondflow.compile.floatmath import _pow, _square, scipy",
             *sorted({f"import {m}" for g in dae.groups for m in g.kernel.imports})]
    if used:
        lines += ["from bondflow.compile.floatmath import (",
                  *(f"    {name} as _np_{name}," for name in used), ")"]
    lines += ["", "#: the modes of a kernel that has none", "_NONE = ()", "", ""]
    return "\n".join(lines) + "\n"


def as_matrix(positions: np.ndarray, values: list[float], n: int, order: str = "F") -> np.ndarray:
    """Entries at ``positions`` (column-major for order "F", row-major for "C") as an (n, n) array
    of that order."""
    out = np.zeros(n * n)
    out[positions] = values
    return out.reshape((n, n), order=order)
