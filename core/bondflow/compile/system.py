"""The compiled DAE: variables, kernels over index arrays, a fixed sparse pattern.

Built by :func:`bondflow.compile.compile_model`. It implements the DAE
protocol of :mod:`bondflow.dae` and holds parameter values in arrays, so
:meth:`CompiledDAE.set_param` changes a value without a rebuild.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..components import Component, EventContext, ModelError, did_you_mean
from ..dae import KIND_NAMES, EventAction, FastPaths
from .flat import FLOAT_ERRORS, as_matrix, flat_function
from .kernels import Kernel


#: Estimated fixed costs [us] (bondflow, Python 3.11, numpy 2): of one group's call on floats in
#: :meth:`Group.evaluate` (converting to lists and back); of the residual evaluated group by group,
#: beyond its kernels' calls: the gathers and the junction product, and per group (RLC ladders of
#: 5-160 stages, 3 groups: 56-69 us).
FLOAT_CALL_US = 3.0
SYSTEM_VECTORISED_US = 20.0
GROUP_US = 7.0
#: The generated straight-line residual (:mod:`bondflow.compile.flat`), per instance: FLAT_OP_SCALE
#: times the float code's own estimated cost beyond the 1.2 us of a call (Kernel.on_floats), plus
#: FLAT_INSTANCE_US (its junction rows, its loads); fitted to RLC ladders of 5-160 stages (0.37 us a
#: stage's R, L or C) and rotating beams of 10-80 elements (12-13.5 us an element): the estimate picks
#: the faster way for every one of them (ladders up to 40 stages and beams up to 20 elements generated).
FLAT_OP_SCALE = 1.38
FLAT_INSTANCE_US = 0.19
#: Up to this many unknowns the dense iteration matrix is generated code too (the solver's dense LU
#: goes up to bondflow.solver.linear.DENSE_MAX_N = 150 unknowns).
FLAT_MATRIX_MAX_N = 150


@dataclass
class Group:
    """All instances of one component type: the kernel and its index arrays.

    L, S: (m, N) global variable index and sign of each local unknown
    (local value = S * y[L]); Ld, Sd: (k, N) for the states' derivatives;
    P: (n_params, N) SI parameter values; PX: P with the kernel's derived
    parameters appended (:meth:`Kernel.prepare`), what the kernel calls take,
    made again by :meth:`refresh` when P changes; M: (n_modes, N) modes; rows
    row0 .. row0 + n_eq * N (equation i of instance j is row0 + i * N + j).
    """

    kernel: Kernel
    leaves: list[int]
    L: np.ndarray
    S: np.ndarray
    Ld: np.ndarray
    Sd: np.ndarray
    P: np.ndarray
    M: np.ndarray
    row0: int
    ev0: int = 0
    sign_y: np.ndarray = field(default=None)  # (nnz_y, N)
    sign_yp: np.ndarray = field(default=None)
    port_domains: dict = field(default_factory=dict)  # power port -> domain of each instance
    PX: np.ndarray = field(default=None)

    def __post_init__(self) -> None:
        self.refresh()

    def refresh(self) -> None:
        """Make PX again from P. (A derived parameter that is not finite, 2 pi / Tp at Tp = 0, gives inf or
        nan without a warning: the start's check reports the equation it makes non-finite, by component.)"""
        with np.errstate(all="ignore"):
            self.PX = self.kernel.prepare(self.P)
        self._PXt: list[list[float]] | None = None

    @property
    def PXt(self) -> list[list[float]]:
        """PX by instance, as lists of floats (made when first asked for; a large group never is)."""
        if self._PXt is None:
            self._PXt = self.PX.T.tolist()
        return self._PXt

    def evaluate(self, name: str, t: float, V: np.ndarray, D: np.ndarray) -> np.ndarray:
        """The kernel's call ``name`` ("residual", "jacobian", "events") at the instances' local
        unknowns V (m, N) and states' derivatives D (k, N): (outputs, N). Few instances are evaluated
        one at a time on Python floats (:attr:`Kernel.on_floats`: numpy's fixed cost per call outweighs
        the arithmetic of a few instances), more with numpy on all at once. Both give the same values to roundoff
        (math's functions on floats, numpy's on arrays: :mod:`bondflow.compile.floatmath`); where math
        raises, numpy's call answers (nan or inf)."""
        one = self.kernel.on_floats.get(name)
        if one is not None and FLOAT_CALL_US + self.N * one[2] < one[1]:
            try:
                return np.array([one[0](t, v, d, p, m, 1) for v, d, p, m in
                                 zip(V.T.tolist(), D.T.tolist(), self.PXt, self.M.T.tolist())], dtype=float).T
            except (ArithmeticError, ValueError, TypeError):
                pass  # (math's domain error or overflow, or a complex power: numpy gives inf or nan)
        return getattr(self.kernel, name)(t, V, D, self.PX, self.M, self.N)

    @property
    def N(self) -> int:
        return len(self.leaves)


class Pattern:
    """A fixed CSC pattern for COO entries (rows, cols), duplicates summed."""

    def __init__(self, n: int, rows: np.ndarray, cols: np.ndarray):
        # the pattern from scipy's conversion (a counting sort by column), each entry's place in it by
        # a search of its (column, row) key: half the time of np.unique's sort of all keys
        shape = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsc()
        uniq = np.repeat(np.arange(n, dtype=np.int64), np.diff(shape.indptr)) * n + shape.indices
        self.pos = np.searchsorted(uniq, cols.astype(np.int64) * n + rows)
        self.n, self.nnz = n, len(uniq)
        self.indices = shape.indices.astype(np.int32)
        self.indptr = shape.indptr.astype(np.int32)

    def matrix(self, values: np.ndarray) -> sp.csc_matrix:
        data = np.bincount(self.pos, weights=values, minlength=self.nnz)
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))


def _error_test(leaves: list[Component], groups: list[Group], n: int) -> np.ndarray | None:
    """The mask (n,) of the unknowns in the local error test (False for every instance's variables
    declared ``Var(error_test=False)``), or None when every unknown is in it."""
    mask = None
    for g in groups:
        untested = {v.name for v in leaves[g.leaves[0]].active_variables() if not v.error_test}
        rows = [j for j, lv in enumerate(g.kernel.local) if lv.kind == "var" and lv.name in untested]
        if rows:
            mask = np.ones(n, dtype=bool) if mask is None else mask
            mask[g.L[rows].ravel()] = False
    return mask


class CompiledDAE:
    """A model compiled to F(t, y, y') = 0; the DAE protocol of :mod:`bondflow.dae`.

    Beyond the protocol: ``index`` (structural), ``param(path)`` /
    ``set_param(path, value)``, ``lookup(name)`` -> (index, sign) for every
    alias of a variable, ``equation_owner(row)``, ``describe()``,
    ``initial_values()`` (consistent values and what had to change), and
    ``simulate(t_end, **options)``.
    """

    t0 = 0.0

    def __init__(self, *, leaves: list[Component], paths: list[str], groups: list[Group], n: int,
                 names: list[str] | None, units: list[str] | None, alias: dict[str, tuple[int, int]] | None,
                 junction_matrix: sp.csr_matrix, junction_leaves: list[int], y0: np.ndarray,
                 kinds: np.ndarray | None = None, eq_kinds: np.ndarray | None = None, index: int = 0,
                 alias_builder: Any = None, jrow0: int | None = None, resolver: Any = None,
                 names_of: Any = None):
        self.leaves, self.paths, self.groups = leaves, paths, groups
        self.n = n
        self._names, self._units = names, units
        #: idx (or None for all) -> (names, units) of those unknowns, when ``names`` is not given
        self._names_of = names_of
        self._alias = alias
        self._alias_builder = alias_builder
        #: name -> (index, sign) or None, for one name without the whole map (a large model's map of
        #: every alias takes a while to make)
        self._resolver = resolver
        self.A = junction_matrix
        self.junction_leaves = junction_leaves
        self.jrow0 = n - junction_matrix.shape[0] if jrow0 is None else jrow0
        self.y0 = y0
        self.yp0 = np.zeros(n)
        self.kinds = kinds if kinds is not None else np.zeros(n, dtype=np.int8)
        self.eq_kinds = eq_kinds if eq_kinds is not None else np.zeros(n, dtype=np.int8)
        self.index = index
        #: F affine in (y, y') with dF/dy, dF/dy' fixed by the parameters (every kernel's are; junction
        #: rows always): a solver's Newton step with a matrix at the current c is then exact
        self.constant_jacobian = all(getattr(g.kernel, "constant_jacobian", False) for g in groups)
        caps = [type(leaves[g.leaves[0]]).max_order for g in groups]
        #: the highest BDF order the components allow (see Component.max_order); solvers honour it
        self.max_order = min([c for c in caps if c is not None], default=None)
        #: the solver's filtered error estimate, asked for by a component: how many times the filter is
        #: applied (Component.error_filter; 0: not asked for)
        self.error_filter = max((int(type(leaves[g.leaves[0]]).error_filter) for g in groups), default=0)
        #: the unknowns in the solver's local error test: False for the derived quantities components
        #: declare with ``Var(error_test=False)``; None: every one
        self.error_test = _error_test(leaves, groups, n)
        self.n_events = sum(g.kernel.n_events * g.N for g in groups)
        dirs = [np.repeat(np.array(g.kernel.event_directions, dtype=np.int8), g.N) for g in groups if g.kernel.n_events]
        self.event_directions = np.concatenate(dirs) if dirs else np.zeros(0, dtype=np.int8)
        owners = [np.tile(np.asarray(g.leaves, dtype=np.int64), g.kernel.n_events) for g in groups if g.kernel.n_events]
        #: the leaf component of each event function (its kernel output is event-major over instances)
        self.event_owners = np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)
        #: each event function as "component path: what it detects" (Component.events' names)
        self.event_names = [f"{paths[leaves_j]}: {label}" for g in groups for label in g.kernel.event_labels
                            for leaves_j in g.leaves]
        #: what the compile did: ``passes`` (wall time of each pass [s]) and ``elimination`` (the choice of
        #: :func:`bondflow.compile.eliminate.choose_elimination`: chosen, unknowns before and after, reason)
        self.stats: dict[str, Any] = {}
        self._patterns()

    @property
    def fast(self) -> FastPaths:
        """The solver's fast paths for small systems (:class:`bondflow.dae.FastPaths`; made once)."""
        fast = self.__dict__.get("_fast")
        if fast is None:
            fast = self._fast = FastPaths(
                residual_floats=self.residual_floats, events_floats=self.events_floats,
                iteration_matrix_floats=self.iteration_matrix_floats,
                iteration_matrix_dense=self.iteration_matrix_dense,
                jacobians_dense=self.jacobians_dense, coo_patterns=self.coo_patterns)
        return fast

    # ----- sparsity -------------------------------------------------------------------------
    def coo_patterns(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """(rows, cols) of dF/dy and of dF/dy' entries (duplicates possible), in value order (read-only
        arrays, made once)."""
        made = self.__dict__.get("_coo")
        if made is None:
            made = self._coo = self._coo_patterns()
            for rc in made:
                for a in rc:
                    a.flags.writeable = False
        return made

    def _coo_patterns(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        ry, cy, rp, cp = [], [], [], []
        for g in self.groups:
            k, N = g.kernel, g.N
            inst = np.arange(N)
            for i, j in k.jac_y:
                ry.append(g.row0 + i * N + inst)
                cy.append(g.L[j])
            for i, j in k.jac_yp:
                rp.append(g.row0 + i * N + inst)
                cp.append(g.L[j])
        A = self.A.tocoo()
        ry.append(A.row + self.jrow0)
        cy.append(A.col)
        cat = lambda xs: np.concatenate(xs).astype(np.int64) if xs else np.zeros(0, dtype=np.int64)  # noqa: E731
        return (cat(ry), cat(cy)), (cat(rp), cat(cp))

    def _patterns(self) -> None:
        # the CSC patterns are made when first asked for (a reduced model asks for dF/dy' and dF/dy
        # once, never for the iteration matrix)
        self._pat_y: Pattern | None = None
        self._pat_yp: Pattern | None = None
        self._pat_iter: Pattern | None = None
        for g in self.groups:
            k = g.kernel
            g.sign_y = np.array([g.S[j] for _, j in k.jac_y], dtype=float).reshape(len(k.jac_y), g.N)
            g.sign_yp = np.array([g.S[j] for _, j in k.jac_yp], dtype=float).reshape(len(k.jac_yp), g.N)
        self._A_data = self.A.tocoo().data.astype(float)

    # ----- the protocol ---------------------------------------------------------------------
    def _local(self, g: Group, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return y[g.L] * g.S, yp[g.Ld] * g.Sd

    def _locals(self, y: np.ndarray, yp: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every group's (V, D) of :meth:`_local`, from one gather and one product for all groups (two per
        group cost ~9 us a group at small N: a flexible beam's residual spent 8 % of its time there)."""
        plan = self.__dict__.get("_gather")
        if plan is None:
            gs = self.groups
            cut_v = np.cumsum([0] + [g.L.size for g in gs])
            cut_d = np.cumsum([0] + [g.Ld.size for g in gs])
            views = [(slice(cut_v[i], cut_v[i + 1]), g.L.shape, slice(cut_d[i], cut_d[i + 1]), g.Ld.shape)
                     for i, g in enumerate(gs)]

            def cat(arrs: list[np.ndarray]) -> np.ndarray:
                return np.concatenate([a.ravel() for a in arrs]) if arrs else np.zeros(0)

            plan = self._gather = (cat([g.L for g in gs]).astype(np.int64), cat([g.S for g in gs]),
                                   cat([g.Ld for g in gs]).astype(np.int64), cat([g.Sd for g in gs]), views)
        L, S, Ld, Sd, views = plan
        v, d = y[L] * S, yp[Ld] * Sd
        return [(v[a].reshape(sa), d[b].reshape(sb)) for a, sa, b, sb in views]

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """F(t, y, y'), shape (n,)."""
        F = self._generated("residual", t, y.tolist(), yp.tolist()) if self._on_floats() else None
        return np.array(F, dtype=float) if F is not None else self._residual_grouped(t, y, yp)

    def residual_floats(self, t: float, y: list[float], yp: list[float]) -> list[float]:
        """F(t, y, y') on lists of n floats (a fast path: bondflow.dae.FastPaths): the generated float code where
        :meth:`_on_floats`, else :meth:`residual` on arrays made from the lists."""
        F = self._generated("residual", t, y, yp)
        return F if F is not None else self._residual_grouped(t, np.array(y, dtype=float),
                                                               np.array(yp, dtype=float)).tolist()

    def _residual_grouped(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        F = np.empty(self.n)
        for g, (V, D) in zip(self.groups, self._locals(y, yp)):
            F[g.row0:g.row0 + g.kernel.n_eq * g.N] = g.evaluate("residual", t, V, D).ravel()
        F[self.jrow0:] = self.A @ y
        return F

    def _on_floats(self) -> bool:
        """Whether the residual, the event functions and the dense Jacobians are evaluated by generated
        straight-line code on floats (:mod:`bondflow.compile.flat`: every instance's kernel float code
        written out), rather than group by group (:meth:`Group.evaluate`, each vectorised or on floats):
        where every kernel has float code and the estimated costs favour it. Decided once."""
        if "_floats" not in self.__dict__:
            grouped, flat = SYSTEM_VECTORISED_US, 0.0
            ok = True
            for g in self.groups:
                one = g.kernel.on_floats.get("residual")
                if one is None:
                    ok = False
                    break
                _, vectorised, per = one
                grouped += GROUP_US + min(vectorised, FLOAT_CALL_US + g.N * per)
                flat += g.N * (FLAT_OP_SCALE * max(per - 1.2, 0.0) + FLAT_INSTANCE_US)
            self._floats = ok and flat < grouped
        return self._floats

    def _flat(self, what: str) -> Any:
        """The generated function ``what`` ("residual", "events", "matrix", "jacobians") where
        :meth:`_on_floats`, else None; made when first asked for."""
        fns = self.__dict__.setdefault("_flat_fns", {})
        if what not in fns:
            fns[what] = flat_function(self, what) if self._on_floats() else None
        return fns[what]

    def _generated(self, what: str, *args: Any) -> Any:
        """The generated function ``what`` at ``args`` (lists of floats), or None where there is none
        or where math raised (its callers then evaluate with numpy, which gives inf or nan)."""
        fn = self._flat(what)
        if fn is None:
            return None
        try:
            return fn(*args)
        except FLOAT_ERRORS:
            return None

    def _jac_values(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vy, vp = [], []
        for g, (V, D) in zip(self.groups, self._locals(y, yp)):
            J = g.evaluate("jacobian", t, V, D)
            ny = len(g.kernel.jac_y)
            vy.append((J[:ny] * g.sign_y).ravel())
            vp.append((J[ny:] * g.sign_yp).ravel())
        vy.append(self._A_data)
        return np.concatenate(vy), (np.concatenate(vp) if vp else np.zeros(0))

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(dF/dy, dF/dy'), CSC (n, n), fixed patterns."""
        vy, vp = self._jac_values(t, y, yp)
        if self._pat_y is None:
            (ry, cy), (rp, cp) = self.coo_patterns()
            self._pat_y, self._pat_yp = Pattern(self.n, ry, cy), Pattern(self.n, rp, cp)
        return self._pat_y.matrix(vy), self._pat_yp.matrix(vp)

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix:
        """dF/dy + c dF/dy', CSC (n, n), fixed pattern."""
        vy, vp = self._jac_values(t, y, yp)
        if self._pat_iter is None:
            (ry, cy), (rp, cp) = self.coo_patterns()
            self._pat_iter = Pattern(self.n, np.concatenate([ry, rp]), np.concatenate([cy, cp]))
        return self._pat_iter.matrix(np.concatenate([vy, c * vp]))

    def jacobians_dense(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dF/dy, dF/dy') as dense (n, n) arrays (for small systems: the solver's error filter and
        consistent initialisation); equal to ``jacobians(t, y, yp)`` as arrays (``toarray()``), to
        roundoff."""
        n = self.n
        small = n <= FLAT_MATRIX_MAX_N and self._on_floats()
        values = self._generated("jacobians", t, y.tolist(), yp.tolist()) if small else None
        if values is not None:
            at_y, at_yp = self._flat("jacobians").positions
            return as_matrix(at_y, values[0], n, "C"), as_matrix(at_yp, values[1], n, "C")
        jy, jyp = self.jacobians(t, y, yp)
        return jy.toarray(), jyp.toarray()

    def iteration_matrix_dense(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> np.ndarray:
        """dF/dy + c dF/dy' as a dense (n, n) Fortran-ordered array, the kernels' values scattered
        straight into it (no scipy.sparse: for the solver's dense LU of small systems). Equal to
        ``jacobian(t, y, yp, c).toarray()`` to roundoff, duplicates summed in the same order."""
        n = self.n
        if n <= FLAT_MATRIX_MAX_N and self._on_floats():
            out = self._matrix_generated(t, y.tolist(), yp.tolist(), c)
            if out is not None:
                return out
        vy, vp = self._jac_values(t, y, yp)
        flat = self.__dict__.get("_dense_flat")
        if flat is None:
            (ry, cy), (rp, cp) = self.coo_patterns()
            flat = self._dense_flat = np.concatenate([cy * n + ry, cp * n + rp])
        return np.bincount(flat, weights=np.concatenate([vy, c * vp]), minlength=n * n).reshape((n, n), order="F")

    def iteration_matrix_floats(self, t: float, y: list[float], yp: list[float], c: float) -> list[float]:
        """:meth:`iteration_matrix_dense` at y, yp given as lists of n floats, as its n * n entries
        column by column (a fast path: bondflow.dae.FastPaths)."""
        n = self.n
        if n <= FLAT_MATRIX_MAX_N and self._on_floats():
            values = self._generated("matrix", t, y, yp, c)
            if values is not None:
                out = [0.0] * (n * n)
                for at, v in zip(self._flat("matrix").position_list, values):
                    out[at] = v
                return out
        return self.iteration_matrix_dense(t, np.array(y, dtype=float), np.array(yp, dtype=float), c
                                           ).ravel(order="F").tolist()

    def _matrix_generated(self, t: float, y: list[float], yp: list[float], c: float) -> np.ndarray | None:
        values = self._generated("matrix", t, y, yp, c)
        return None if values is None else as_matrix(self._flat("matrix").positions, values, self.n)

    def events(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        on_floats = self.n_events and self._on_floats()
        g_values = self._generated("events", t, y.tolist(), yp.tolist()) if on_floats else None
        if g_values is not None:
            return np.array(g_values, dtype=float)
        out = [g.evaluate("events", t, *self._local(g, y, yp)).ravel()
               for g in self.groups if g.kernel.n_events]
        return np.concatenate(out) if out else np.zeros(0)

    def events_floats(self, t: float, y: list[float], yp: list[float]) -> list[float]:
        """:meth:`events` at y, yp given as lists of n floats, as a list (a fast path: bondflow.dae.FastPaths)."""
        g = self._generated("events", t, y, yp) if self.n_events and self._on_floats() else None
        return g if g is not None else self.events(t, np.array(y, dtype=float), np.array(yp, dtype=float)).tolist()

    def on_event(self, t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray) -> EventAction:
        y_new = y.copy()
        stop, messages = False, []
        for g in self.groups:
            k = g.kernel
            if not k.n_events:
                continue
            block = fired[g.ev0:g.ev0 + k.n_events * g.N].reshape(k.n_events, g.N)
            for which, j in zip(*np.nonzero(block)):
                comp = self.leaves[g.leaves[j]]
                values = {lv.name: float(g.S[m, j] * y[g.L[m, j]]) for m, lv in enumerate(k.local)}
                modes = {name: float(g.M[m, j]) for m, name in enumerate(k.modes)}
                ctx = EventContext(t, values, modes, dict(zip(k.params, g.P[:, j].tolist())))
                comp.on_event(int(which), ctx)
                for m, name in enumerate(k.modes):
                    g.M[m, j] = ctx.modes[name]
                for name, value in ctx.reset.items():
                    m = next((m for m, lv in enumerate(k.local) if lv.name == name), None)
                    if m is None:
                        raise ModelError(f"{self.paths[g.leaves[j]]}: on_event reset unknown variable {name!r}")
                    y_new[g.L[m, j]] = value * g.S[m, j]
                stop = stop or ctx.stop
                if ctx.message:
                    messages.append(f"{self.paths[g.leaves[j]]}: {ctx.message}")
        return EventAction(y=y_new, stop=stop, message="; ".join(messages))

    def stop_times(self, t0: float, t_end: float) -> list[float]:
        """The components' stop times in (t0, t_end] (:meth:`Component.stop_times`, with each
        instance's current parameter values), sorted, without repeats (DAE protocol item 9)."""
        out: set[float] = set()
        for g in self.groups:
            proto = self.leaves[g.leaves[0]]
            if type(proto).stop_times is Component.stop_times:
                continue
            names = g.kernel.params
            for j, leaf in enumerate(g.leaves):
                p = dict(zip(names, g.P[:, j].tolist()))
                for t in self.leaves[leaf].stop_times(p, t0, t_end):
                    t = float(t)
                    if not np.isfinite(t):
                        raise ModelError(f"{self.paths[leaf]}: stop_times gave {t!r}; expected finite times in s")
                    if t0 < t <= t_end:
                        out.add(t)
        return sorted(out)

    def mode_state(self) -> list[np.ndarray]:
        return [g.M.copy() for g in self.groups]

    def set_mode_state(self, state: list[np.ndarray]) -> None:
        for g, M in zip(self.groups, state):
            g.M[...] = M

    # ----- names, parameters ----------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """The name of each unknown (n_var,): the best-named port, signal or own name."""
        if self._names is None:
            self._names, self._units = self._names_of(None)
        return self._names

    @property
    def units(self) -> list[str]:
        """The SI unit of each unknown (n_var,)."""
        if self._units is None:
            self._names, self._units = self._names_of(None)
        return self._units

    def names_of(self, idx: np.ndarray) -> tuple[list[str], list[str]]:
        """(names, units) of the unknowns ``idx`` only."""
        if self._names is None and self._names_of is not None:
            return self._names_of(idx)
        return [self.names[i] for i in idx], [self.units[i] for i in idx]

    @property
    def alias(self) -> dict[str, tuple[int, int]]:
        """Every name of every variable -> (index, sign): value = sign * y[index]."""
        if self._alias is None:
            self._alias = self._alias_builder()
        return self._alias

    def lookup(self, name: str) -> tuple[int, int]:
        if self._alias is None and self._resolver is not None:
            found = self._resolver(name)
            if found is not None:
                return found
        try:
            return self.alias[name]
        except KeyError:
            raise KeyError(f"no variable {name!r}{did_you_mean(name, self.alias)}") from None

    def _param_slot(self, path: str) -> tuple[Group, int, int]:
        comp_path, _, pname = path.rpartition(".")
        for g in self.groups:
            for j, leaf in enumerate(g.leaves):
                if self.paths[leaf] == comp_path:
                    if pname in g.kernel.params:
                        return g, g.kernel.params.index(pname), j
                    raise KeyError(f"{comp_path} has no parameter {pname!r}"
                                   f"{did_you_mean(pname, g.kernel.params)}; it has {list(g.kernel.params)}")
        raise KeyError(f"no component {comp_path!r} with parameters{did_you_mean(comp_path, self.paths)}")

    def param(self, path: str) -> float:
        """The SI value of the parameter at a dotted path (``motor.armature.R``)."""
        g, i, j = self._param_slot(path)
        return float(g.P[i, j])

    def set_param(self, path: str, value: Any) -> None:
        """Change a parameter (plain float: SI; or a quantity) without rebuilding. Raises
        :class:`~bondflow.units.UnitError` for a value of the wrong dimension and
        :class:`~bondflow.components.ModelError` (a ValueError) for one outside the declared bounds."""
        g, i, j = self._param_slot(path)
        comp = self.leaves[g.leaves[j]]
        decl = next(p for p in comp.active_parameters() if p.name == g.kernel.params[i])
        from ..units import fill_placeholders, simplify_unit, to_si
        unit = fill_placeholders(decl.unit, {name: (ds[j].effort_units[0], ds[j].flow_units[0])
                                             for name, ds in g.port_domains.items()})
        si = to_si(value, unit, f"{path}")
        decl.check(si, self.paths[g.leaves[j]], simplify_unit(unit), value)
        g.P[i, j] = si
        g.refresh()

    def equation_owner(self, row: int) -> str:
        """'component path: equation' for a row of F."""
        if row >= self.jrow0:
            leaf = self.junction_leaves[row - self.jrow0]
            return f"{self.paths[leaf]} ({type(self.leaves[leaf]).__name__}-junction balance)"
        for g in self.groups:
            k = g.kernel
            if g.row0 <= row < g.row0 + k.n_eq * g.N:
                i, j = divmod(row - g.row0, g.N)
                return f"{self.paths[g.leaves[j]]} ({k.type_name}: {k.equations[i]} = 0)"
        return f"row {row}"

    def describe(self) -> str:
        """A text summary: variables by kind, equations with the component they come from."""
        lines = [f"{self.n} unknowns, structural index {self.index}"]
        if "elimination" in self.stats:
            lines.append(f"elimination: {self.stats['elimination']['reason']}")
        for code, label in KIND_NAMES.items():
            idx = np.flatnonzero(self.kinds == code)
            lines.append(f"{label} ({len(idx)}): " + ", ".join(self.names[i] for i in idx[:50])
                         + (" ..." if len(idx) > 50 else ""))
        lines.append("equations:")
        for r in range(min(self.n, 200)):
            lines.append(f"  {r}: {self.equation_owner(r)}")
        if self.n > 200:
            lines.append(f"  ... {self.n - 200} more")
        return "\n".join(lines)

    def initial_values(self, rtol: float = 1e-6, atol: float = 1e-8):
        """Consistent (y, y', record) at t0 from the user's initial states.

        ``record.changes`` lists every value that had to change (old, new, by
        name), ``record.projected`` the differential ones (dependent storages,
        closed kinematic loops); see :func:`bondflow.solver.initial.consistent_init`.
        """
        from ..solver.initial import consistent_init

        return consistent_init(self, self.t0, self.y0, self.yp0, rtol=rtol, atol=atol)

    def simulate(self, t_end: float | str, **options: Any):
        """Solve from t0 to ``t_end`` with the core BDF; options as :func:`bondflow.solver.solve`.

        ``t_end`` and the time options (``max_step``, ``h0``, ``t_eval``) are seconds or times with units
        (``"5 ms"``). The settings are checked first, as a scene's are
        (:func:`bondflow.validation.simulation_settings`: a ``ValueError``, or a ``UnitError`` for a time of
        the wrong dimension), and so is the start (:func:`bondflow.compile.diagnose.check_start`: a
        ``StartError``, a ``ValueError``, for values that are not finite or a singular iteration matrix,
        naming the components). A failing integration does not raise: the Results say why.
        """
        from ..solver import solve
        from ..validation import simulation_settings
        from .diagnose import check_start

        kw = simulation_settings(t_end, t0=self.t0, n=self.n, **options)
        check_start(self)
        res = solve(self, kw.pop("t_end"), **kw)
        if "elimination" in self.stats:  # (what the compiler chose, beside the solver's counters)
            res.stats["elimination"] = self.stats["elimination"]
        return res

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_alias"] = self.alias
        state["_names"], state["_units"] = self.names, self.units
        state["_alias_builder"] = state["_resolver"] = state["_names_of"] = None
        state.pop("_flat_fns", None)  # (generated code: made again when asked for)
        state.pop("_fast", None)
        return state
