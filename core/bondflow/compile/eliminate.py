"""Explicit algebraic elimination: solve linear defining equations for one unknown and substitute.

After alias elimination a bond graph still keeps, as algebraic unknowns,
the port variables that a component's law defines explicitly: a resistor's
effort ``e = R f``, a capacitor's ``e = q / C``, a junction's balance solved
for one flow. Each such *pivot* equation is homogeneous and linear with
coefficients that depend on parameters only (``Kernel.linear``; junction
balances always are), so the unknown it defines is a fixed linear
combination of others. Taking pivots in rounds (an equation whose other
unknowns are all known or defined in earlier rounds defines the last one),
every eliminated variable becomes a sparse linear combination of the kept
ones, ``y_full = E z``, and the pivot equations drop out: what is left is
the same DAE in fewer unknowns, F_kept(t, E z, z') = 0, with Jacobian
(dF_kept/dy) E on a fixed pattern.

Not eliminated: differential and index-2 variables, variables in constraint
equations (index 2) and every local unknown of a component with events
(its event functions and ``on_event`` read and reset them). A row of E
with more than ``MAX_FILL`` entries keeps its variable instead (a long chain
of substitutions would fill E in). Parameters enter E's values, not its
pattern: :meth:`ReducedDAE.set_param` recomputes them.

The eliminated variables stay readable: :meth:`ReducedDAE.value` /
:meth:`ReducedDAE.expand` compute them from the kept ones, and
``Results[name]`` does so through :meth:`ReducedDAE.derive`. A solver's
error test then covers the kept unknowns only: ``atol`` must suit them (an
RC circuit keeps the charges, in C; with 1 uF capacitors an atol meant for
volts is six orders of magnitude too loose).
"""

from __future__ import annotations

from typing import Any
from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from ..components import ModelError, did_you_mean
from ..dae import ALGEBRAIC, CONSTRAINT, FastPaths
from .structure import StructuralError, analyse
from .system import CompiledDAE, Pattern

#: an eliminated variable may depend on at most this many kept ones
MAX_FILL = 32
#: rounds of pivoting (each resolves every equation left with one unknown)
MAX_ROUNDS = 200
#: a pivot below this fraction of its row's largest coefficient is not used
PIVOT_TOL = 1e-10
#: The rule of ``eliminate="auto"`` (:func:`choose_elimination`), measured on the example scenes, the rotating
#: beams, the four-bars and RC ladders of 10 to 10,000 cells (benchmarks/reports/elimination.md):
#:
#: 1. A model of at most AUTO_MIN_N unknowns keeps every unknown. The solver factors it with a dense LU
#:    (bondflow.solver.linear.DENSE_MAX_N = 150) and the compiled model evaluates it by generated
#:    straight-line code on floats (its residual, dense matrix and events: :mod:`.flat`), which a reduced
#:    model has not: reduced, the example scenes (5 to 73 unknowns) solved 1.2 to 3 times slower, but for
#:    two whose error control the reduction loosens (fewer steps: the 1 uF ladder scene, the transistor).
#: 2. Above, the reduced model is taken when it keeps at most AUTO_KEEP_FRACTION of the unknowns and its
#:    iteration matrix has no more entries (:func:`pattern_entries`). There a step costs about a fixed
#:    amount per unknown (the solver's vector operations, the banded or sparse LU's solves), while the
#:    reduced model adds a few microseconds per component type and residual (each type's local unknowns
#:    are its rows of E times z). The ladders (5N + 1 to N + 1 unknowns, or 2N + 1 where a 1 uF capacitor
#:    keeps its voltage) solved 1.3 to 9 times faster reduced; the rotating beams (305 to 296 unknowns)
#:    1.3 times and the flexible four-bar (334 to 315) 1.2 times slower, so they keep every unknown.
#: 3. A variable whose substitution would loosen the error control is kept: the solver's error test
#:    covers the kept unknowns only, so an eliminated x = sum_j E_ij z_j is held to about
#:    sum_j |E_ij| atol instead of atol; where that sum exceeds GAIN_MAX (a capacitor's voltage q / C at
#:    C = 1 uF: 1e6) the variable stays an unknown, with its error test (eliminate=True has no such cap:
#:    examples/rc_ladder.toml's voltages came out 7e-3 V off with it, 4e-7 V without).
AUTO_MIN_N = 150
AUTO_KEEP_FRACTION = 0.75
GAIN_MAX = 10.0


class PivotError(ModelError):
    """A parameter value that makes the coefficient of an eliminated variable in its pivot equation (nearly)
    zero: the pivots were chosen from the values at compile time, and the model must be compiled again at
    this value (a sweep does so for the members that need it)."""


def _linear_rows(dae: CompiledDAE) -> np.ndarray:
    rows = []
    for g in dae.groups:
        lin = getattr(g.kernel, "linear", ())
        for i, ok in enumerate(lin):
            if ok:
                rows.append(g.row0 + i * g.N + np.arange(g.N))
    rows.append(np.arange(dae.jrow0, dae.n))
    return np.concatenate(rows).astype(np.int64)


def _event_vars(dae: CompiledDAE) -> np.ndarray:
    out = [g.L.ravel() for g in dae.groups if g.kernel.n_events]
    return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenated aranges start[i] .. start[i] + count[i]."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    offs = np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(starts, counts) + np.arange(total) - offs


def choose_pivots(jy: sp.csr_matrix, lin_rows: np.ndarray, candidate: np.ndarray, other_rows_vars: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pivot rows, pivot variables, round of each) in rounds.

    ``jy``: dF/dy (CSR, n x n, its values exact on the linear rows);
    ``lin_rows``: rows that may serve as pivots; ``candidate``: bool (n,)
    variables that may be eliminated; ``other_rows_vars``: bool (n,)
    variables that appear in some row that cannot be a pivot (kept first
    when the rounds stall: such a row stays an equation and needs them).
    """
    n = jy.shape[0]
    B = jy[lin_rows]
    B.sum_duplicates()
    indptr, indices, data = B.indptr, B.indices.astype(np.int64), B.data
    m = len(lin_rows)
    entry_row = np.repeat(np.arange(m), np.diff(indptr))
    rowmax = np.zeros(m)
    np.maximum.at(rowmax, entry_row, np.abs(data))
    ones = sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(m, n))
    unresolved = candidate.copy()
    pending = np.ones(m, dtype=bool)
    piv_r, piv_v, piv_k = [], [], []
    tore_other = False
    for k in range(MAX_ROUNDS):
        cnt = ones @ unresolved.astype(float)
        pending &= cnt > 0  # a row whose unknowns are all known stays an equation
        if not pending.any():
            break
        ready = pending & (cnt == 1)
        if ready.any():
            sel = ready[entry_row] & unresolved[indices]
            r, v, c = entry_row[sel], indices[sel], data[sel]
            ok = np.abs(c) > PIVOT_TOL * rowmax[r]
            pending[r[~ok]] = False  # numerically no pivot: the row stays, its variable may be pivoted elsewhere
            r, v = r[ok], v[ok]
            # one row per variable, its first; the others stay pending (np.unique without its sort)
            first_at = np.full(n, len(v), dtype=np.int64)
            np.minimum.at(first_at, v, np.arange(len(v)))
            v = np.flatnonzero(first_at < len(v))
            r = r[first_at[v]]
            unresolved[v] = False
            pending[r] = False
            piv_r.append(lin_rows[r])
            piv_v.append(v)
            piv_k.append(np.full(len(v), k))
            continue
        # stalled: every pending row has two or more unresolved unknowns; keep some (tearing)
        if not tore_other:
            tore_other = True
            keep = unresolved & other_rows_vars
            if keep.any():
                unresolved &= ~keep
                continue
        per_var = ones[np.flatnonzero(pending)].T @ np.ones(int(pending.sum()))
        per_var[~unresolved] = 0
        if per_var.max() <= 0:
            break
        unresolved[per_var == per_var.max()] = False
    cat = lambda xs: np.concatenate(xs).astype(np.int64) if xs else np.zeros(0, dtype=np.int64)  # noqa: E731
    return cat(piv_r), cat(piv_v), cat(piv_k)


class _Plan:
    """The substitution y_full = E z: pivots, E's fixed pattern and how to compute its values.

    The pivot rows give x = T_ee x + T_ek y_kept for the eliminated x, with T_ee nilpotent (a pivot
    uses only variables of earlier rounds), so E's rows of the eliminated variables are
    (I - T_ee)^-1 T_ek = sum over k of T_ee^k T_ek: one sparse product per round. The pattern is taken
    from the same sum on |T| (no cancellation), the values from T.
    """

    def __init__(self, n: int, jy: sp.csr_matrix, piv_r: np.ndarray, piv_v: np.ndarray, piv_k: np.ndarray,
                 gain_max: float | None = None):
        self.n = n
        # a row of E over MAX_FILL entries, or (with gain_max) whose magnitudes sum above gain_max, keeps
        # its variable (its pivot row stays an equation): the earliest round's first, as later rows may be
        # over only through it. The pattern is that of the sums of T's patterns (whatever the values); the
        # sums of |T| bound the magnitudes of E's rows (no cancellation).
        for it in range(MAX_ROUNDS + 1):
            T_ee, T_ek = self._terms(jy, piv_r, piv_v)
            acc = self._sum(_ones(T_ee), _ones(T_ek))
            over = np.diff(acc.indptr) > MAX_FILL
            if gain_max is not None:
                over |= np.asarray(self._sum(abs(T_ee), abs(T_ek)).sum(axis=1)).ravel() > gain_max
            if not over.any() or it == MAX_ROUNDS:
                break
            drop = over if it == MAX_ROUNDS - 1 else over & (piv_k == piv_k[over].min())
            piv_r, piv_v, piv_k = piv_r[~drop], piv_v[~drop], piv_k[~drop]
        self.piv_r, self.piv_v = piv_r, piv_v
        # the terms at this jy, for its values (asked for next, by the reduced model)
        self._terms_at: tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix] | None = (jy, T_ee, T_ek)
        is_elim = np.zeros(n, dtype=bool)
        is_elim[piv_v] = True
        self.kept = np.flatnonzero(~is_elim)  # full index of each reduced unknown
        self.red_of = -np.ones(n, dtype=np.int64)
        self.red_of[self.kept] = np.arange(len(self.kept))
        E_pat = self._assemble(acc)
        self.E_indptr, self.E_full_indices = E_pat.indptr, E_pat.indices.astype(np.int64)

    @property
    def E_keys(self) -> np.ndarray:
        """row * n + column of each entry of E's pattern, ascending (made when asked for: by :meth:`values`
        after a parameter change)."""
        rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(self.E_indptr))
        return rows * self.n + self.E_full_indices

    def _terms(self, jy: sp.csr_matrix, piv_r: np.ndarray, piv_v: np.ndarray, check: bool = False
               ) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """T_ee (m, m) and T_ek (m, n): the pivot rows solved for their variables, x = T_ee x + T_ek y
        (T_ek in full-column space); ``check``: refuse a pivot that a parameter made (nearly) zero."""
        n, m = self.n, len(piv_v)
        sub = jy[piv_r]
        sub.sum_duplicates()
        er = np.repeat(np.arange(m), np.diff(sub.indptr))
        ec = sub.indices.astype(np.int64)
        is_piv = ec == piv_v[er]
        a = np.zeros(m)
        a[er[is_piv]] = sub.data[is_piv]
        if check:
            rowmax = np.zeros(m)
            np.maximum.at(rowmax, er, np.abs(sub.data))
            tiny = np.abs(a) <= PIVOT_TOL * rowmax
            if tiny.any():
                raise PivotError(f"{int(tiny.sum())} eliminated variable(s) lost their pivot (a parameter made "
                                 f"the coefficient zero); compile again (Model.compile(eliminate=True)) or with "
                                 f"eliminate=False")
        vals = -sub.data[~is_piv] / a[er[~is_piv]]
        r, c = er[~is_piv], ec[~is_piv]
        pos = -np.ones(n, dtype=np.int64)
        pos[piv_v] = np.arange(m)
        e = pos[c] >= 0
        T_ee = sp.csr_matrix((vals[e], (r[e], pos[c[e]])), shape=(m, m))
        T_ek = sp.csr_matrix((vals[~e], (r[~e], c[~e])), shape=(m, n))
        return T_ee, T_ek

    @staticmethod
    def _sum(T_ee: sp.csr_matrix, T_ek: sp.csr_matrix) -> sp.csr_matrix:
        """Rows (m, n) of E for the eliminated variables, in full-column space: sum of T_ee^k T_ek."""
        X = acc = T_ek
        for _ in range(MAX_ROUNDS):
            if not T_ee.nnz:
                break
            X = T_ee @ X
            if not X.nnz:
                break
            acc = acc + X
        acc = acc.tocsr()
        acc.sum_duplicates()
        return acc

    def _assemble(self, acc: sp.csr_matrix) -> sp.csr_matrix:
        """E (n, n) in full-column space: identity rows for the kept, ``acc``'s rows for the eliminated."""
        n, kept = self.n, self.kept
        # made as CSR directly (the rows of kept and eliminated variables are disjoint, acc's rows are
        # sorted and without duplicates): each row's entries gathered from [identity entries, acc's entries]
        counts = np.ones(n, dtype=np.int64)
        counts[self.piv_v] = np.diff(acc.indptr)
        start = np.empty(n, dtype=np.int64)
        start[kept] = np.arange(len(kept))
        start[self.piv_v] = len(kept) + acc.indptr[:-1]
        at = _ranges(start, counts)
        indices = np.concatenate([kept, acc.indices])[at]
        data = np.concatenate([np.ones(len(kept)), acc.data])[at]
        E = sp.csr_matrix((data, indices, np.concatenate([[0], np.cumsum(counts)])), shape=(n, n))
        E.has_sorted_indices = True
        return E

    def values(self, jy: sp.csr_matrix) -> np.ndarray:
        """E's values on its fixed pattern from the (exact) coefficients of the pivot rows in ``jy``."""
        n = self.n
        made, self._terms_at = self._terms_at, None
        if made is not None and made[0] is jy:  # the jy the pivots were chosen at: checked then
            T_ee, T_ek = made[1], made[2]
        else:
            T_ee, T_ek = self._terms(jy, self.piv_r, self.piv_v, check=True)
        E = self._assemble(self._sum(T_ee, T_ek))
        if np.array_equal(E.indptr, self.E_indptr) and np.array_equal(E.indices, self.E_full_indices):
            return E.data  # on the pattern itself (no coefficient cancelled): nothing to place
        keys = np.repeat(np.arange(n), np.diff(E.indptr)).astype(np.int64) * n + E.indices
        E_keys = self.E_keys
        out = np.zeros(len(E_keys))
        pos = np.searchsorted(E_keys, keys)
        if len(keys) and not (E_keys[np.minimum(pos, len(E_keys) - 1)] == keys).all():
            raise AssertionError("internal: a substitution coefficient falls outside its fixed pattern")
        out[pos] = E.data
        return out


def _ones(M: sp.csr_matrix) -> sp.csr_matrix:
    """M's pattern with every stored value 1 (no cancellation in sums of products)."""
    return sp.csr_matrix((np.ones(M.nnz), M.indices, M.indptr), shape=M.shape)


class ReducedDAE:
    """A :class:`CompiledDAE` with its explicitly defined algebraic variables substituted out.

    The DAE protocol holds in the reduced unknowns z (``n``, ``names``,
    ``kinds``, ``residual``, ``jacobians``, ...); the full model's variables
    are ``expand(z)`` (``E z``). ``full`` is the unreduced CompiledDAE.
    ``lookup(name)`` gives (index, sign) of a kept variable and raises
    KeyError for an eliminated one, which :meth:`value` reads instead.
    """

    def __init__(self, full: CompiledDAE, plan: _Plan, jy: sp.csr_matrix):
        self.full = full
        self.plan = plan
        n_full = full.n
        kept = plan.kept
        self.n = len(kept)
        self.n_eliminated = n_full - self.n
        keep_row = np.ones(n_full, dtype=bool)
        keep_row[plan.piv_r] = False
        self.rows = np.flatnonzero(keep_row)  # full equation of each reduced row
        new_row = -np.ones(n_full, dtype=np.int64)
        new_row[self.rows] = np.arange(self.n)
        self.names, self.units = full.names_of(kept)
        self.y0 = full.y0[kept].copy()
        self.yp0 = np.zeros(self.n)
        self.t0 = full.t0
        self._expanded_patterns(keep_row, new_row)
        self._evaluation_plan(keep_row, new_row)
        self._set_values(jy)
        # the full model's caches of its patterns and its gather, made for the elimination, are made again
        # if it is evaluated itself (a diagnosis, an analysis): 25 MiB at 100,000 RC cells
        for cache in ("_coo", "_gather"):
            full.__dict__.pop(cache, None)
        # events and modes are the full model's (their variables are never eliminated)
        self.n_events = full.n_events
        self.event_directions = full.event_directions
        self.event_owners = full.event_owners
        self.event_names = full.event_names
        self.max_order = full.max_order
        self.error_filter = full.error_filter
        self.error_test = None if full.error_test is None else full.error_test[kept]
        self.constant_jacobian = full.constant_jacobian  # E is fixed by the parameters too
        self.leaves, self.paths, self.groups = full.leaves, full.paths, full.groups
        self.kinds = np.zeros(self.n, dtype=np.int8)
        self.eq_kinds = np.zeros(self.n, dtype=np.int8)
        self.index = 0
        self._alias: dict[str, tuple[int, int]] | None = None
        #: the compile's statistics (:attr:`CompiledDAE.stats`), the elimination's choice among them
        self.stats: dict[str, Any] = dict(full.stats)

    def _expanded_patterns(self, keep_row: np.ndarray, new_row: np.ndarray) -> None:
        """The reduced Jacobians' patterns: each dF/dy entry p of a kept row times row col_p of E (entry
        ``_p_idx[k]`` of the full model's values, weight E entry ``_e_pos[k]``), and the dF/dy' entries of
        kept rows (their variables are never eliminated)."""
        full, plan = self.full, self.plan
        (ry, cy), (rp, cp) = full.coo_patterns()
        sel = np.flatnonzero(keep_row[ry])
        counts = np.diff(plan.E_indptr)[cy[sel]]
        self._p_idx = np.repeat(sel, counts)
        self._e_pos = _ranges(plan.E_indptr[cy[sel]], counts)
        out_r = new_row[ry[self._p_idx]]
        out_c = plan.red_of[plan.E_full_indices[self._e_pos]]
        selp = np.flatnonzero(keep_row[rp])
        if (plan.red_of[cp[selp]] < 0).any() or (~keep_row[rp]).any():
            raise ModelError("internal: an eliminated variable or pivot row carries a derivative")
        self._pp_idx = selp
        pr, pc = new_row[rp[selp]], plan.red_of[cp[selp]]
        # (the two patterns of jacobians() are made when it is first called: the solver asks for the
        # iteration matrix only)
        self._pat_y: Pattern | None = None
        self._pat_yp: Pattern | None = None
        self._pat_iter = Pattern(self.n, np.concatenate([out_r, pr]), np.concatenate([out_c, pc]))
        self._coo = ((out_r, out_c), (pr, pc))

    def _evaluation_plan(self, keep_row: np.ndarray, new_row: np.ndarray) -> None:
        """Which groups are evaluated and where their values go. Only the groups (component types) with a
        kept equation are evaluated; a group whose every equation was a pivot (the resistors of an RC
        ladder) is not, nor the pivoted junction balances."""
        full, plan = self.full, self.plan
        self._need, self._off_y, self._off_yp = [], [], []
        oy = op = 0
        for g in full.groups:
            k = g.kernel
            lo, hi = g.row0, g.row0 + k.n_eq * g.N
            self._need.append(bool(keep_row[lo:hi].any()))
            self._off_y.append(oy)
            self._off_yp.append(op)
            oy += len(k.jac_y) * g.N
            op += len(k.jac_yp) * g.N
        self._n_vy, self._n_vp = oy + len(full._A_data), op
        self._vy = np.zeros(self._n_vy)
        self._vy[oy:] = full._A_data
        self._vp = np.zeros(op)
        jk = self.rows[self.rows >= full.jrow0]
        self._j_out = new_row[jk]
        self._A_kept = full.A[jk - full.jrow0].tocsr()
        # per evaluated group: its kept rows (positions in its residual block, reduced rows) and its
        # states' derivatives as positions in z' (an eliminated variable has none)
        self._evaluated: list[tuple[Any, np.ndarray | None, np.ndarray, np.ndarray, np.ndarray | None]] = []
        for g, need in zip(full.groups, self._need):
            if not need:
                continue
            block = keep_row[g.row0:g.row0 + g.kernel.n_eq * g.N]
            take = None if block.all() else np.flatnonzero(block)
            out = new_row[g.row0:g.row0 + g.kernel.n_eq * g.N][block]
            dz = plan.red_of[g.Ld]
            sd = None if (g.Sd == 1).all() else g.Sd.astype(float)
            self._evaluated.append((g, take, out, dz, sd))

    def _set_values(self, jy: sp.csr_matrix) -> None:
        self._E_data = self.plan.values(jy)
        cols = self.plan.red_of[self.plan.E_full_indices]  # (E keeps them, as its indices)
        self.E = sp.csr_matrix((self._E_data, cols, self.plan.E_indptr), shape=(self.full.n, self.n))
        self._w = self._E_data[self._e_pos]
        # each evaluated group's local unknowns straight from z: its rows of E, signed (S E[L] z is
        # S y[L] without forming y), and the kept junction rows as A E
        self._G = []
        for g, *_ in self._evaluated:
            rows = self.E[g.L.ravel()]
            rows.data *= np.repeat(g.S.ravel(), np.diff(rows.indptr))
            self._G.append(rows)
        self._AE = (self._A_kept @ self.E).tocsr()

    def _locals(self, z: np.ndarray, zp: np.ndarray) -> Iterator[tuple[Any, Any, np.ndarray, np.ndarray, np.ndarray]]:
        """(group, kept rows, reduced rows, V, D) of each evaluated group: its local unknowns and
        states' derivatives."""
        for (g, take, out, dz, sd), G in zip(self._evaluated, self._G):
            yield g, take, out, (G @ z).reshape(g.L.shape), zp[dz] if sd is None else zp[dz] * sd

    # ----- the protocol in the reduced unknowns ------------------------------------------------
    def expand(self, z: np.ndarray) -> np.ndarray:
        """The full model's variables from reduced ones: (n,) -> (n_full,), or (m, n) -> (m, n_full)."""
        z = np.asarray(z, dtype=float)
        return self.E @ z if z.ndim == 1 else (self.E @ z.T).T

    def _full_yp(self, zp: np.ndarray) -> np.ndarray:
        # eliminated variables are algebraic: their derivatives appear nowhere and stay 0 in the buffer;
        # callers copy what they keep (the kernels read it within the call)
        yp = self.__dict__.get("_yp_buf")
        if yp is None:
            yp = self._yp_buf = np.zeros(self.full.n)
        yp[self.plan.kept] = zp
        return yp

    def residual(self, t: float, z: np.ndarray, zp: np.ndarray) -> np.ndarray:
        """F of the kept equations at (E z, z'), shape (n,)."""
        F = np.empty(self.n)
        for g, take, out, V, D in self._locals(z, zp):
            Fg = g.evaluate("residual", t, V, D).ravel()
            F[out] = Fg if take is None else Fg[take]
        if len(self._j_out):
            F[self._j_out] = self._AE @ z
        return F

    def _jac_values(self, t: float, z: np.ndarray, zp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vy, vp = self._vy, self._vp
        offsets = [(oy, op) for need, oy, op in zip(self._need, self._off_y, self._off_yp) if need]
        for (g, _, _, V, D), (oy, op) in zip(self._locals(z, zp), offsets):
            J = g.evaluate("jacobian", t, V, D)
            ny = len(g.kernel.jac_y)
            vy[oy:oy + ny * g.N] = (J[:ny] * g.sign_y).ravel()
            vp[op:op + (len(J) - ny) * g.N] = (J[ny:] * g.sign_yp).ravel()
        return vy[self._p_idx] * self._w, vp[self._pp_idx]

    def jacobians(self, t: float, z: np.ndarray, zp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """((dF/dy) E, dF/dy'), CSC (n, n), fixed patterns."""
        vy, vp = self._jac_values(t, z, zp)
        if self._pat_y is None:
            (out_r, out_c), (pr, pc) = self._coo
            self._pat_y, self._pat_yp = Pattern(self.n, out_r, out_c), Pattern(self.n, pr, pc)
        return self._pat_y.matrix(vy), self._pat_yp.matrix(vp)

    def jacobian(self, t: float, z: np.ndarray, zp: np.ndarray, c: float) -> sp.csc_matrix:
        vy, vp = self._jac_values(t, z, zp)
        return self._pat_iter.matrix(np.concatenate([vy, c * vp]))

    def iteration_matrix_dense(self, t: float, z: np.ndarray, zp: np.ndarray, c: float) -> np.ndarray:
        """dF/dy + c dF/dy' as a dense (n, n) Fortran-ordered array (for a dense LU of a small system);
        equal to ``jacobian(t, z, zp, c).toarray()``."""
        vy, vp = self._jac_values(t, z, zp)
        n = self.n
        flat = self.__dict__.get("_dense_flat")
        if flat is None:
            (ry, cy), (rp, cp) = self._coo
            flat = self._dense_flat = np.concatenate([cy * n + ry, cp * n + rp])
        return np.bincount(flat, weights=np.concatenate([vy, c * vp]), minlength=n * n).reshape((n, n), order="F")

    def coo_patterns(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        return self._coo

    @property
    def fast(self) -> FastPaths:
        """The solver's fast paths (:class:`bondflow.dae.FastPaths`): the dense matrix and the patterns."""
        return FastPaths(iteration_matrix_dense=self.iteration_matrix_dense, coo_patterns=self.coo_patterns)

    def events(self, t: float, z: np.ndarray, zp: np.ndarray) -> np.ndarray:
        return self.full.events(t, self.E @ z, self._full_yp(zp))

    def on_event(self, t: float, z: np.ndarray, zp: np.ndarray, fired: np.ndarray):
        action = self.full.on_event(t, self.E @ z, self._full_yp(zp), fired)
        if action.y is not None:
            action.y = action.y[self.plan.kept]
        if action.yp is not None:
            action.yp = action.yp[self.plan.kept]
        return action

    def stop_times(self, t0: float, t_end: float) -> list[float]:
        """The components' stop times in (t0, t_end] (the full model's)."""
        return self.full.stop_times(t0, t_end)

    def mode_state(self) -> list[np.ndarray]:
        return self.full.mode_state()

    def set_mode_state(self, state: list[np.ndarray]) -> None:
        self.full.set_mode_state(state)

    # ----- names, values, parameters -----------------------------------------------------------
    @property
    def alias(self) -> dict[str, tuple[int, int]]:
        """Every name of a kept variable -> (index, sign) in the reduced unknowns."""
        if self._alias is None:
            red = self.plan.red_of
            self._alias = {nm: (int(red[i]), s) for nm, (i, s) in self.full.alias.items() if red[i] >= 0}
        return self._alias

    def lookup(self, name: str) -> tuple[int, int]:
        i, s = self.full.lookup(name)
        r = int(self.plan.red_of[i])
        if r < 0:
            raise KeyError(f"{name!r} was eliminated by the compiler (it is a linear combination of kept "
                           f"unknowns): read it with dae.value({name!r}, y) or Results[{name!r}]")
        return r, s

    def combination(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Variable ``name`` (any alias, kept or eliminated) as a combination of reduced unknowns: (cols
        (k,), weights (k,)) with value = weights @ z[cols], at the current parameters."""
        i, s = self.full.lookup(name)
        lo, hi = self.plan.E_indptr[i], self.plan.E_indptr[i + 1]
        return self.E.indices[lo:hi], s * self._E_data[lo:hi]

    def value(self, name: str, z: np.ndarray) -> np.ndarray | float:
        """Variable ``name`` (any alias, kept or eliminated) from reduced values z (n,) or (m, n)."""
        i, s = self.full.lookup(name)
        lo, hi = self.plan.E_indptr[i], self.plan.E_indptr[i + 1]
        cols, w = self.E.indices[lo:hi], self._E_data[lo:hi]
        z = np.asarray(z, dtype=float)
        out = z[..., cols] @ w
        return s * (float(out) if z.ndim == 1 else out)

    def derive(self, name: str, Y: np.ndarray) -> np.ndarray:
        """Results hook: column (m,) of ``name`` from the solution rows Y (m, n)."""
        try:
            return self.value(name, Y)
        except KeyError:
            raise KeyError(f"no variable {name!r}{did_you_mean(name, self.full.alias)}") from None

    def unit_of(self, name: str) -> str:
        # (the unit of this one unknown: the full system's names and units of all 5N + 1 would be made for it)
        return self.full.names_of(np.array([self.full.lookup(name)[0]]))[1][0]

    def param(self, path: str) -> float:
        return self.full.param(path)

    def set_param(self, path: str, value: Any) -> None:
        """Change a parameter without a rebuild; the substitution's coefficients follow. Raises
        :class:`PivotError` (and keeps the value it had) for a value that takes away a pivot."""
        old = self.full.param(path)
        self.full.set_param(path, value)
        try:
            self._set_values(_jy(self.full))
        except PivotError:
            self.full.set_param(path, old)
            self._set_values(_jy(self.full))
            raise

    def equation_owner(self, row: int) -> str:
        return self.full.equation_owner(int(self.rows[row]))

    def describe(self) -> str:
        """As :meth:`CompiledDAE.describe`, in the reduced unknowns, with how many were eliminated."""
        head = (f"({self.n_eliminated} more variables of the model were eliminated by substitution: "
                f"defined explicitly and linearly by one equation each)")
        return CompiledDAE.describe(self) + "\n" + head  # type: ignore[arg-type]

    # the full model's, which read only t0, n, y0, yp0 and stats: the same checks and solve, in the reduced
    # unknowns
    initial_values = CompiledDAE.initial_values
    simulate = CompiledDAE.simulate


def _jy(dae: CompiledDAE) -> sp.csr_matrix:
    """dF/dy at the start values, CSR, duplicates summed (by scipy's conversion: the model's own CSC
    pattern is not needed for it)."""
    with np.errstate(all="ignore"):  # (values that are not finite are the start check's to report)
        vy, _ = dae._jac_values(dae.t0, dae.y0, dae.yp0)
    (ry, cy), _ = dae.coo_patterns()
    return sp.csr_matrix((vy, (ry, cy)), shape=(dae.n, dae.n))


def eliminate_explicit(dae: CompiledDAE, gain_max: float | None = None) -> CompiledDAE | ReducedDAE:
    """``dae`` with its explicitly and linearly defined algebraic variables substituted out
    (a :class:`ReducedDAE`), or ``dae`` itself when nothing can be eliminated safely. ``gain_max``: keep
    a variable whose row of E has magnitudes summing above it (see :data:`GAIN_MAX`)."""
    plan, jy = _plan(dae, gain_max)
    return dae if plan is None else _reduce(dae, plan, jy)


def _reduce(dae: CompiledDAE, plan: _Plan, jy: sp.csr_matrix) -> CompiledDAE | ReducedDAE:
    """The :class:`ReducedDAE` of ``plan``, classified, or ``dae`` where the substitution would change the
    structure (the index, the number of differential variables or of constraints)."""
    red = ReducedDAE(dae, plan, jy)
    try:
        st = analyse(red.n, red.n, *red.coo_patterns())
    except StructuralError:
        return dae  # the substitution must not change the structure; keep the full system
    same = (st.index == dae.index and int((st.kinds != ALGEBRAIC).sum()) == int((dae.kinds != ALGEBRAIC).sum())
            and int((st.eq_kinds == CONSTRAINT).sum()) == int((dae.eq_kinds == CONSTRAINT).sum()))
    if not same:
        return dae
    red.kinds, red.eq_kinds, red.index = st.kinds, st.eq_kinds, st.index
    return red


def _plan(dae: CompiledDAE, gain_max: float | None) -> tuple[_Plan | None, sp.csr_matrix | None]:
    """The substitution of ``dae`` (its pivots and E's pattern) and dF/dy at the start, or (None, None)
    when there is nothing to eliminate: candidates are the algebraic variables outside constraints,
    derivatives and components with events; pivots the linear rows that are not constraints."""
    n = dae.n
    jy = _jy(dae)
    lin = np.zeros(n, dtype=bool)
    lin[_linear_rows(dae)] = True
    lin &= dae.eq_kinds != CONSTRAINT
    candidate = dae.kinds == ALGEBRAIC
    candidate[_event_vars(dae)] = False
    jcoo = jy.tocoo()
    con_rows = dae.eq_kinds == CONSTRAINT
    candidate[jcoo.col[con_rows[jcoo.row]]] = False
    (_, _), (rp, cp) = dae.coo_patterns()
    candidate[cp] = False
    # variables of the algebraic equations that stay (not linear): each such equation needs one of them
    has_yp = np.zeros(n, dtype=bool)
    has_yp[rp] = True
    stays = ~lin[jcoo.row] & ~has_yp[jcoo.row]
    other = np.zeros(n, dtype=bool)
    other[jcoo.col[stays]] = True
    lin_rows = np.flatnonzero(lin)
    if not len(lin_rows) or not candidate.any():
        return None, None
    if not np.isfinite(jy.data).all() and not np.isfinite(jy[lin_rows].data).all():  # (all finite: no slice)
        return None, None  # (coefficients that are not finite at these parameters: nothing to solve for)
    piv_r, piv_v, piv_k = choose_pivots(jy, lin_rows, candidate, other)
    if not len(piv_v):
        return None, None
    plan = _Plan(n, jy, piv_r, piv_v, piv_k, gain_max)
    return (plan, jy) if len(plan.piv_v) else (None, None)


def pattern_entries(dae: CompiledDAE | ReducedDAE) -> int:
    """The entries of the iteration matrix's pattern, dF/dy and dF/dy' (duplicates counted: a bound on
    its nonzeros, and what its assembly touches at every Jacobian)."""
    (ry, _), (rp, _) = dae.coo_patterns()
    return int(len(ry) + len(rp))


def choose_elimination(dae: CompiledDAE, eliminate: bool | str = "auto") -> CompiledDAE | ReducedDAE:
    """Pass 6, elimination: a classified :class:`CompiledDAE` as it is, or reduced (:class:`ReducedDAE`).

    ``eliminate=False`` keeps it; ``True`` substitutes out every variable it can
    (:func:`eliminate_explicit`); ``"auto"`` (the compiler's default) substitutes where that reduces the
    work, by the rule of :data:`AUTO_MIN_N`, :data:`AUTO_KEEP_FRACTION` and :data:`GAIN_MAX`. What was
    chosen and why is ``stats["elimination"]`` of the result (and a line of its ``describe()``)."""
    if eliminate not in (True, False, "auto"):
        raise ValueError(f"eliminate must be True, False or 'auto', got {eliminate!r}")
    n_full = dae.n
    info: dict[str, Any] = {"mode": eliminate, "chosen": False, "unknowns_full": n_full, "unknowns": n_full,
                            "eliminated": 0}
    if eliminate is False:
        return _with_choice(dae, info, "off (eliminate=False)")
    if eliminate == "auto" and n_full <= AUTO_MIN_N:
        return _with_choice(dae, info, f"none: {n_full} unknowns, at most {AUTO_MIN_N}, where the full model's "
                                       f"generated float code and the dense LU are faster")
    e_full = pattern_entries(dae)  # (before the reduction, which drops the full model's cached patterns)
    if eliminate == "auto" and n_full - _at_most(dae) > AUTO_KEEP_FRACTION * n_full:
        # (decided from the patterns alone: the rotating beam's compile stays as it was)
        return _with_choice(dae, info, f"none: at most {_at_most(dae):,} of {n_full:,} unknowns could be "
                                       f"eliminated, which would not pay (the rule: keep at most "
                                       f"{AUTO_KEEP_FRACTION:.0%} of the unknowns)")
    plan, jy = _plan(dae, GAIN_MAX if eliminate == "auto" else None)
    n_red = n_full - (0 if plan is None else len(plan.piv_v))
    if eliminate == "auto" and plan is not None and n_red > AUTO_KEEP_FRACTION * n_full:
        # (rejected before the reduced model is made: the rotating beam's compile stays as it was)
        return _with_choice(dae, info, f"none: eliminating {n_full - n_red:,} of {n_full:,} unknowns would not "
                                       f"pay (the rule: keep at most {AUTO_KEEP_FRACTION:.0%} of the unknowns, "
                                       f"this keeps {n_red / n_full:.0%})")
    red = dae if plan is None else _reduce(dae, plan, jy)
    if red is dae:
        return _with_choice(dae, info, "nothing to eliminate")
    e_red = pattern_entries(red)
    info.update(entries_full=e_full, entries=e_red)
    what = (f"{red.n_eliminated:,} of {n_full:,} unknowns (keeping {red.n / n_full:.0%}), "
            f"iteration matrix {e_red:,} entries against {e_full:,}")
    if eliminate is True:
        return _with_choice(red, info | {"chosen": True, "unknowns": red.n, "eliminated": red.n_eliminated},
                            f"on (eliminate=True): {what}")
    if red.n <= AUTO_KEEP_FRACTION * n_full and e_red <= e_full:
        return _with_choice(red, info | {"chosen": True, "unknowns": red.n, "eliminated": red.n_eliminated},
                            f"eliminated {what}")
    return _with_choice(dae, info, f"none: eliminating {what} would not pay (the rule: keep at most "
                                   f"{AUTO_KEEP_FRACTION:.0%} of the unknowns and no more entries)")


def _at_most(dae: CompiledDAE) -> int:
    """An upper bound of the variables :func:`_plan` can eliminate, from the patterns and the kernels'
    linear rows: each pivot takes one candidate variable and one linear row that is no constraint."""
    n = dae.n
    lin = np.zeros(n, dtype=bool)
    lin[_linear_rows(dae)] = True
    lin &= dae.eq_kinds != CONSTRAINT
    candidate = dae.kinds == ALGEBRAIC
    candidate[_event_vars(dae)] = False
    (ry, cy), (_, cp) = dae.coo_patterns()
    candidate[cy[(dae.eq_kinds == CONSTRAINT)[ry]]] = False
    candidate[cp] = False
    return int(min(lin.sum(), candidate.sum()))


def _with_choice(dae: Any, info: dict[str, Any], reason: str) -> Any:
    dae.stats["elimination"] = {**info, "reason": reason}
    return dae
