"""The BDF stepper for small systems: the step's rules (:mod:`bondflow.solver.stepping`) expanded for
each size n with their vector operations as straight-line code on Python floats.

At small n a numpy call costs ~1 us whatever it does, and a step made about 30 of them; a list
comprehension costs as much (Python 3.11). Straight-line float code, one statement per component,
costs ~0.05 us a component, and local variables cost less than attributes: y, y', the correction
and the Newton correction are locals y0.., q0.., e0.., d0.. of the generated ``_steps``, the
predictor and the history update are written out for each order, and up to SUBSTITUTE_MAX_N
unknowns the LU's row order and entries are locals too (Robertson, n = 3: ~10 us a step where the
numpy stepper takes ~70 us, with the same steps, residuals and LU factorisations). The rules are
the template's, the same text as the numpy stepper's; their results equal numpy's to roundoff (sums
may run in another order).

The history phi is a list of MAX_ORDER + 2 lists of n floats; while ``_steps`` runs it lives in
locals z{j}_{i} (and y, y', e of the last accepted step in one tuple), written back when it returns
(Robertson, pendulum: 0.95x the time a step). y, y', phi, e are offered as arrays (properties, made
on request) for dense output, events and diagnostics. The iteration matrix is the one BDF assembles
(from the lists where the DAE offers ``iteration_matrix_floats``), factored by generated float code up
to LU_FLOATS_MAX_N unknowns, else by LAPACK getrf. The error filter, when on, runs on arrays made from
the lists (its solve is a LAPACK call either way).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgetrf as _getrf
from scipy.linalg.lapack import dgetrs as _getrs

from .bdf import BDF, MAX_ORDER, _filtered_rows, compile_steps
from .stepping import coefficients_written_out

#: Up to this many unknowns :func:`bondflow.solver.solve` steps with the generated code (bondflow,
#: a step against the numpy stepper's at rtol 1e-6, same rules, the residual on floats where the
#: problem offers it: Robertson n = 3 0.45x, pendulum n = 5 0.52x, transistor n = 8 0.80x, car axis
#: n = 12 0.70x; the slider crank, n = 24, 1.00x; compiled RLC ladders, whose residual is generated
#: float code: n = 14 0.78x, 21 0.89x, 28 0.98x, 35 1.14x; the half-wave rectifier scene, n = 14,
#: 0.86x, the stick-slip belt, n = 13, 0.90x).
UNROLLED_MAX_N = 20

#: Up to this many unknowns the LU's substitutions are written out too; above, LAPACK's getrs
#: solves on an array made from the residual (bondflow, a step with getrs against written-out
#: substitutions: pendulum n = 5 1.10x, transistor n = 8 1.00-1.02x, car axis n = 12 0.96x).
SUBSTITUTE_MAX_N = 8

#: Up to this many unknowns the stepper factors the iteration matrix itself, in generated float code
#: (Gaussian elimination with partial pivoting, as LAPACK's getrf: the largest |entry| of a column,
#: the first of equals, is its pivot), from the list the DAE's ``iteration_matrix_floats`` gives; above,
#: LAPACK's getrf on an array made from it (bondflow, a new matrix and its LU: Robertson n = 3 5.3 ->
#: 1.7 us; at n = 5 the elimination takes 2.4 us against getrf's 2.8 us and its entries' 1 us, at n = 8
#: 18 against 7 us).
LU_FLOATS_MAX_N = 5

_CLASSES: dict[int, type] = {}


def unrolled_bdf(n: int) -> type:
    """The BDF subclass for systems of n unknowns (made once per n)."""
    if n not in _CLASSES:
        _CLASSES[n] = _make(n)
    return _CLASSES[n]


def _vec(fmt: str, n: int) -> str:
    """'[' + fmt with {i} for each component + ']'."""
    return "[" + ", ".join(fmt.format(i=i) for i in range(n)) + "]"


def _sumsq(fmt: str, n: int) -> str:
    """The sum of squares of the n terms fmt (each computed once into b{i})."""
    return "; ".join(f"b{i} = {fmt.format(i=i)}" for i in range(n)), " + ".join(f"b{i} * b{i}" for i in range(n))


def _source(n: int) -> str:
    """The generated methods' source for size n."""
    rn = range(n)
    dn = ", ".join(f"d{i}" for i in rn)
    lines: list[str] = []
    add = lines.append

    def norm(fmt: str, into: str, indent: str = "    ") -> None:
        pre, ssq = _sumsq(fmt, n)
        add(f"{indent}{pre}")
        add(f"{indent}{into} = _sqrt(({ssq}) / {n})")

    # weights 1 / (rtol |y| + atol); error-test weights with INDEX2 excluded
    add("def _set_weights(self, y):")
    add("    r = self._rtl; a = self._atl")
    add("    " + "; ".join(f"v{i} = abs(y[{i}]) * r[{i}] + a[{i}]" for i in rn))
    # (a zero weight denominator, y = atol = 0, gives an infinite weight as numpy's 1 / 0 does)
    add(f"    iw = self._iwl = {_vec('1.0 / v{i} if v{i} else _inf', n)}")
    add("    if self._exclude_i2:")
    add("        m = self._keepl")
    add(f"        self._iwe = {_vec('iw[{i}] * m[{i}]', n)}")
    add("    else:")
    add("        self._iwe = iw")
    add("    self._iwn = iw")
    add("")
    # (the error norms with the filter on; off, the step's own code has them)
    add("def _v_error_norms(self, k):")
    add("    js = _filtered_rows(k); p = self._p")
    add("    e, *rows = self._filter(np.array([self._ze, *[p[j] for j in js]])).tolist()")
    add("    self._e_est = e")
    add("    ephi = self._ephi = self._fphil = dict(zip(js, rows))")
    add("    w = self._iwe")
    norm("e[{i}] * w[{i}]", "enorm")
    add("    if k <= 1:")
    add("        return enorm, 0.0")
    add("    r = ephi[k]")
    add("    " + "; ".join(f"d{i} = r[{i}] + e[{i}]" for i in rn))
    add(f"    self._dl = [{dn}]")
    norm("d{i} * w[{i}]", "out")
    add("    return enorm, out")
    add("")
    if n <= SUBSTITUTE_MAX_N:
        # the LU's row order (LAPACK's interchanges applied in turn) and entries, as _lu_names lists them
        add("def _lu_locals(self, rows, piv):")
        # (None where a pivot is not finite: a non-finite Jacobian entry, as LinearSolver.factor judges)
        add("    if not (" + " and ".join(f"isfinite(rows[{i}][{i}])" for i in rn) + "):")
        add("        return None")
        add(f"    o = {list(rn)}")
        for i in range(n - 1):
            add(f"    j = piv[{i}]; o[{i}], o[j] = o[j], o[{i}]")
        lower = [f"rows[{i}][{j}]" for i in rn for j in range(i)]
        upper = [f"rows[{i}][{j}]" for i in rn for j in range(i, n)]
        add(f"    return o + [{', '.join(lower + upper)}]")
        add("")
    if n <= LU_FLOATS_MAX_N:
        lines.extend(_lu_source(n))
        add("")
    add("def _v_error_norm2(self, k):")
    add("    r = self._ephi[k - 1]; d = self._dl; w = self._iwe")
    norm("(d[{i}] + r[{i}]) * w[{i}]", "out")
    add("    return out")
    add("")
    add("def _v_error_norm_up(self, kp1):")
    add("    e = self._e_est; r = self._fphil[kp1]; w = self._iwe")
    norm("(e[{i}] - r[{i}]) * w[{i}]", "out")
    add("    return out")
    add("")
    return "\n".join(lines) + "\n"


def _lu_source(n: int) -> list[str]:
    """``_lu_floats(a)``: the LU of the (n, n) matrix whose entries, column by column, are the list a,
    as :func:`_lu_names` lists it, or None where a pivot is zero or not finite. The entries live in
    locals a{i}_{k} (the row now in place i, column k); a row interchange swaps two rows' locals."""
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


def _lu_names(n: int) -> list[str]:
    """The locals of the step's code that hold an LU (n <= SUBSTITUTE_MAX_N): the row order P{i}
    (LAPACK's interchanges applied in turn), then L's entries l{i}_{j} below the diagonal and U's
    u{i}_{j}, row by row."""
    return ([f"P{i}" for i in range(n)] + [f"l{i}_{j}" for i in range(n) for j in range(i)]
            + [f"u{i}_{j}" for i in range(n) for j in range(i, n)])


def _ops(n: int) -> dict[str, Any]:
    """The vector operations of the step's template (:mod:`bondflow.solver.stepping`) for size n:
    straight-line code on local floats y{i}, q{i} (y'), e{i} (the correction), d{i} (a Newton
    correction), with the history p (phi, a list of lists) and the weights iwl, iwe, iwn (lists)."""
    rn = range(n)

    def vec(fmt: str) -> str:
        return _vec(fmt, n)

    def each(fmt: str) -> str:
        return "; ".join(fmt.format(i=i) for i in rn)

    def norm(fmt: str, into: str) -> list[str]:
        pre, ssq = _sumsq(fmt, n)
        return [pre, f"{into} = _sqrt(({ssq}) / {n})"]

    ys, qs = vec("y{i}"), vec("q{i}")

    def newton(out: str, scale: str, cj: str) -> list[str]:
        if n > SUBSTITUTE_MAX_N:  # LAPACK's substitutions on an array made from the residual
            lines = ["lu, pv = self.lin._lu",
                     ", ".join(f"d{i}" for i in rn) + ", = _getrs(lu, pv, np.array(F))[0].tolist()"]
        else:  # the LU's entries and row order in locals (_lu_names)
            lines = [each("b{i} = F[P{i}]")]
            for i in range(1, n):  # forward: L unit lower triangular
                lines.append(f"b{i} -= " + " + ".join(f"l{i}_{j} * b{j}" for j in range(i)))
            for i in reversed(rn):  # back: U upper triangular
                rest = " - ".join([f"b{i}"] + [f"u{i}_{j} * d{j}" for j in range(i + 1, n)])
                lines.append(f"d{i} = ({rest}) / u{i}_{i}")
        return lines + [f"if {scale} != 1.0:", "    " + each(f"d{{i}} *= {scale}"),
                        each("y{i} -= d{i}"), each(f"q{{i}} -= d{{i}} * {cj}"), each("e{i} -= d{i}"),
                        *norm("d{i} * iwn[{i}]", out)]

    rows = range(MAX_ORDER + 2)

    def row(j: int) -> str:
        """History row j as the locals z{j}_{i}."""
        return ", ".join(f"z{j}_{i}" for i in rn)

    def by_row(j: str, js: range, branch: Callable[[int], list[str]]) -> list[str]:
        """Straight-line code for the history row j, one branch for each value in js."""
        out: list[str] = []
        for jj in js:
            out += [f"{'if' if jj == js[0] else 'elif'} {j} == {jj}:", *("    " + x for x in branch(jj))]
        return out

    # (while _steps runs, the history phi lives in the locals z{j}_{i}, y, y' and e of the last
    # accepted step in the tuple acc, and the weights in iwl, iwe, iwn; store writes them back: the
    # rows 0..kold+1 of phi, the only ones a later step reads before it writes them (the predictor,
    # the rescaling and the error estimates read rows up to k + 1 <= kold + 2 only where k <= kold),
    # which matters where _steps takes one step a call: output at every step, events)
    each_name = [f"{v}{i}" for v in "yqe" for i in rn]
    store = [f"p[{j}] = [{row(j)}]" for j in rows]
    store_live = by_row("kold", range(MAX_ORDER + 1), lambda kk: store[: kk + 2])
    acc_names = [f"ac{i}" for i in range(3 * n)]
    store_acc = ["self._iwl = iwl; self._iwe = iwe; self._iwn = iwn", "if acc is not None:",
                 f"    {', '.join(acc_names)}, = acc",
                 f"    self._yl = [{', '.join(acc_names[:n])}]; self._ypl = [{', '.join(acc_names[n:2 * n])}]",
                 f"    self._ze = [{', '.join(acc_names[2 * n:])}]"]

    def error_norms(out: str, out1: str, k: str) -> list[str]:
        return ["if filt:", *("    " + x for x in store), f"    self._ze = {vec('e{i}')}", "    self._iwe = iwe",
                f"    {out}, {out1} = self._v_error_norms({k})",
                "else:", *["    " + x for x in norm("e{i} * iwe[{i}]", out)],
                f"    if {k} <= 1:", f"        {out1} = 0.0",
                "    else:",
                *("        " + x for x in by_row(k, range(2, MAX_ORDER + 1),
                                                lambda j: [each(f"dl{{i}} = z{j}_{{i}} + e{{i}}")])),
                *["        " + x for x in norm("dl{i} * iwe[{i}]", out1)]]

    def error_norm2(out: str, k: str) -> list[str]:
        return ["if filt:", f"    {out} = self._v_error_norm2({k})",
                "else:", *("    " + x for x in by_row(k, range(3, MAX_ORDER + 1), lambda kk: norm(
                    f"(dl{{i}} + z{kk - 1}_{{i}}) * iwe[{{i}}]", out)))]

    def error_norm_up(out: str, kp1: str) -> list[str]:
        return ["if filt:", f"    {out} = self._v_error_norm_up({kp1})",
                "else:", *("    " + x for x in by_row(kp1, range(2, MAX_ORDER + 2), lambda j: norm(
                    f"(e{{i}} - z{j}_{{i}}) * iwe[{{i}}]", out)))]

    def by_order(k: str, branch: Callable[[int], list[str]]) -> list[str]:
        """One branch of straight-line code for each order 1..MAX_ORDER."""
        return by_row(k, range(1, MAX_ORDER + 1), branch)

    def predict(k: str) -> list[str]:
        # y = phi_0 + ... + phi_k and y' = gamma_1 phi_1 + ... + gamma_k phi_k, summed in that order
        def branch(kk: int) -> list[str]:
            js = range(kk + 1)
            return ["; ".join(f"gm{j} = gamma[{j}]" for j in js[1:]),
                    *(f"y{i} = " + " + ".join(f"z{j}_{i}" for j in js) for i in rn),
                    *(f"q{i} = " + " + ".join(f"gm{j} * z{j}_{i}" for j in js[1:]) for i in rn)]
        return [*by_order(k, branch), " = ".join(f"e{i}" for i in rn) + " = 0.0", *norm("y{i} * iwl[{i}]", "pnorm")]

    def accept(k: str) -> list[str]:
        # phi_{k+1} = e, then phi_j += phi_{j+1} for j = k .. 0; the new point and its weights (as
        # _set_weights makes them)
        def branch(kk: int) -> list[str]:
            out = [each(f"z{kk + 1}_{{i}} = e{{i}}")]
            for j in range(kk, -1, -1):
                out.append(each(f"z{j}_{{i}} = z{j}_{{i}} + z{j + 1}_{{i}}"))
            return out
        return [*by_order(k, branch), f"acc = ({', '.join(each_name)})",
                each("v{i} = abs(y{i}) * rtl[{i}] + atl[{i}]"),
                f"iwl = iwn = {vec('1.0 / v{i} if v{i} else _inf')}",
                f"iwe = {vec('iwl[{i}] * keep[{i}]')} if exclude_i2 else iwl"]

    def i2_weights(h: str, *relax: str) -> list[str]:
        # as BDF._v_i2_weights: error-test weights of INDEX2 variables times |h| (unless excluded),
        # Newton-test weights times min(|h|, 1) when relaxed
        return ["if not exclude_i2:", f"    c = abs({h})",
                f"    iwe = {vec('iwl[{i}] * c if m{i} else iwl[{i}]')}",
                f"if {' '.join(relax)}:", f"    c = min(abs({h}), 1.0)",
                f"    iwn = {vec('iwl[{i}] * c if m{i} else iwl[{i}]')}",
                "else:", "    iwn = iwl"]

    def scale(lo: str, hi: str, op: str = "*") -> list[str]:
        # phi_j times (or over) beta_j for lo <= j < hi (lo >= 1, hi <= MAX_ORDER + 1)
        return [line for j in range(1, MAX_ORDER + 1)
                for line in (f"if {lo} <= {j} < {hi}:", f"    c = beta[{j}]; " + each(f"z{j}_{{i}} {op}= c"))]

    lu_load = [] if n > SUBSTITUTE_MAX_N else [f"{', '.join(_lu_names(n))}, = self._lu_entries"]
    return {
        "load": lambda: ["p = self._p; res = self._res_floats; names = self.names; filt = self.error_filter",
                         "rtl = self._rtl; atl = self._atl",
                         *(["if self._lu_entries is not None:", "    " + lu_load[0]] if lu_load else []),
                         "keep = self._keepl; exclude_i2 = self._exclude_i2",
                         f"{', '.join(f'm{i}' for i in rn)}, = self._i2l",
                         "iwl = self._iwl; iwe = self._iwe; iwn = self._iwn",
                         *(f"{row(j)}, = p[{j}]" for j in rows), "acc = None"],
        "store": lambda: store_live + store_acc,
        "first": lambda h: ["v = self._ypl; " + each(f"z1_{{i}} = v[{{i}}] * {h}")],
        "scale": scale,
        "unscale": lambda lo, hi: scale(lo, hi, "/"),
        "i2_weights": i2_weights,
        "filter_changed": lambda: ["filt = True"],
        "gamma": lambda k: [],
        "coefficients": lambda k: by_order(k, coefficients_written_out),
        "predict": predict,
        "residual": lambda t: [f"F = res({t}, {ys}, {qs})"],
        # (the sum is finite where every entry is; a sum that overflows sends it to the list)
        "not_finite": lambda bad: ["fs = " + " + ".join(f"F[{i}]" for i in rn),
                                   f"{bad} = [names[i] for i, r in enumerate(F) if not isfinite(r)][:3] "
                                   "if fs - fs != 0.0 else ()"],
        "new_matrix": lambda ok, t, cj: [f"self._zy = {ys}; self._zyp = {qs}", f"{ok} = self._v_new_matrix({t}, {cj})",
                                         *([f"if {ok}:", "    " + lu_load[0]] if lu_load else [])],
        "newton": newton,
        # (the variables that dominate a failing correction or error estimate are named only where a
        # rule or a message reads them: the property dominant)
        "dominant_correction": lambda: [f"self._dom = ({vec('d{i}')}, iwn)"],
        "error_norms": error_norms,
        "error_norm2": error_norm2,
        "error_norm_up": error_norm_up,
        "dominant_error": lambda: [f"self._dom = (self._e_est if filt else {vec('e{i}')}, iwe)"],
        "dominant_names": lambda bad: [f"self.dominant = [(name, inf) for name in {bad}]"],
        "dominant_now": lambda: [],  # (the property dominant names them when read)
        "accept": accept,
    }


class _AsArray:
    """An attribute kept as (lists of) Python floats, read as a new array and set from anything
    array-like."""

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, owner: Any = None) -> Any:
        return self if obj is None else np.array(getattr(obj, self.name))

    def __set__(self, obj: Any, value: Any) -> None:
        setattr(obj, self.name, np.asarray(value, dtype=float).tolist())


class _Unrolled(BDF):
    """The methods shared by every size; :func:`_make` adds the generated ones."""

    # --- the state as arrays, for the driver, dense output and diagnostics -------------------
    y = _AsArray("_yl")
    yp = _AsArray("_ypl")
    #: (MAX_ORDER + 2, n): a copy of the history
    phi = _AsArray("_p")
    e = _AsArray("_ze")
    iw = _AsArray("_iwl")

    @property
    def dominant(self) -> list[tuple[str, float]]:
        """(name, weighted value) of the variables that dominated the last failing correction or
        error estimate (named when first read: ~20 us, which a run that recovers never needs)."""
        if self._dom is not None:
            self._dominant_names = self._dominant(np.array(self._dom[0]), np.array(self._dom[1]))
            self._dom = None
        return self._dominant_names

    @dominant.setter
    def dominant(self, value: list[tuple[str, float]]) -> None:
        self._dominant_names = value
        self._dom = None

    def state_lists(self) -> tuple[list[float], list[float]]:
        """(y, y') at the last accepted step: the stepper's own lists of n floats (not to be modified)."""
        return self._yl, self._ypl

    # --- the operations that are not per component -----------------------------------------
    def _v_alloc(self, n: int) -> None:
        # (the lists are made by _v_restart)
        on_floats = getattr(self.dae, "residual_floats", None)  # (DAE protocol item 12)
        if on_floats is None:
            def on_floats(t: float, y: list[float], yp: list[float]) -> list[float]:
                return np.asarray(self._residual(t, np.array(y), np.array(yp)), dtype=float).tolist()
        #: F(t, y, y') on lists of floats
        self._res_floats = on_floats
        #: (vector, weights) of the last failure, whose dominant variables are not named yet
        self._dom: tuple[list[float], list[float]] | None = None
        #: the LU as the step's code reads it (:func:`_lu_names`), or None
        self._lu_entries: list[Any] | None = None

    def _v_restart(self, y: np.ndarray, yp: np.ndarray) -> float:
        self._rtl, self._atl = self.rtol.tolist(), self.atol.tolist()
        self._keepl = self._keep.tolist()
        self._i2l = self.i2.tolist()
        self._yl = np.asarray(y, dtype=float).tolist()
        self._ypl = np.asarray(yp, dtype=float).tolist()
        self._set_weights(self._yl)
        self._p = [[0.0] * self.n for _ in range(MAX_ORDER + 2)]
        self._p[0] = list(self._yl)
        self._ze = [0.0] * self.n
        return math.sqrt(sum(a * b * (a * b) for a, b in zip(self._ypl, self._iwl)) / self.n)

    def _v_history(self, k: int) -> np.ndarray:
        return np.array(self._p[: k + 1])

    def _v_set_history(self, rows: np.ndarray) -> None:
        for j, r in enumerate(np.asarray(rows, dtype=float)):
            self._p[j] = r.tolist()

    def _v_new_matrix(self, t: float, cj: float) -> bool:
        if self.n > SUBSTITUTE_MAX_N:
            return self._factor_at(t, np.array(self._zy), np.array(self._zyp), cj)
        if self.error_filter:  # (which keeps dF/dy' too)
            if not self._factor_at(t, np.array(self._zy), np.array(self._zyp), cj):
                return False
            lu, piv = self.lin._lu
            entries = self._lu_locals(lu.tolist(), piv.tolist())
        elif self.n <= LU_FLOATS_MAX_N:
            entries = self._lu_floats(self._dense.entries(t, self._zy, self._zyp, cj))
            self.lin._lu = None  # (the step's code holds the LU)
            if entries is None:
                return False
            self._lu_entries = entries
            return True
        else:
            # LinearSolver.factor's dense LU (n = 6..8), the matrix made from the lists and the pivots
            # judged on the floats the step's code reads (~5 us less a matrix than through it)
            n = self.n
            a = np.array(self._dense.entries(t, self._zy, self._zyp, cj)).reshape((n, n), order="F")
            lu, piv, info = _getrf(a, overwrite_a=True)
            entries = self._lu_locals(lu.tolist(), piv.tolist()) if info == 0 else None
        if entries is None:
            self.lin._lu = None
            return False
        self.lin._lu = (lu, piv)
        self._lu_entries = entries
        return True



def _make(n: int) -> type:
    env: dict[str, Any] = {"_sqrt": math.sqrt, "_inf": math.inf, "np": np, "_getrs": _getrs, "isfinite": math.isfinite,
                           "_filtered_rows": _filtered_rows}
    ns = dict(env)
    exec(compile(_source(n), f"<bondflow unrolled BDF n={n}>", "exec"), ns)  # noqa: S102 - generated here
    methods = {k: v for k, v in ns.items() if k not in env and k != "__builtins__"}
    methods["_steps"] = compile_steps(_ops(n), f"unrolled n={n}", env)
    return type(f"UnrolledBDF{n}", (_Unrolled,), {**methods, "__doc__": f"BDF for n = {n} (generated)."})
