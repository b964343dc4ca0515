"""Jacobians by column-grouped difference quotients, for a DAE that gives only ``residual``.

A hand-written DAE need not give ``jacobians``: :func:`complete` checks the attributes the solver
needs (:func:`check_dae`) and wraps a DAE without Jacobians so that dF/dy and dF/dy' come from
differences of its residual, as DASSL and IDA do when no Jacobian routine is given.

1. **The patterns** of dF/dy and dF/dy' are fixed for the run (the DAE protocol, item 6). They are
   the DAE's own ``jacobian_patterns`` when it declares them (no residual evaluations), else they
   are *detected*: at the initial point (t0, y0, y0') and at a second point moved randomly away
   from it (so that an entry that happens to vanish at one point, such as Robertson's
   dF1/dy2 = -1e4 y3 at y3 = 0, is not lost), each column of y and of y' is perturbed alone and
   every row whose residual changes by any bit joins the pattern; the union of the two points is
   taken. Rows that do not depend on a variable are computed from the same numbers and do not
   change, so the test needs no threshold. One at a time because two columns perturbed together
   cannot be told apart before the pattern is known. Cost, once per run: 2 (2n + 1) = 4n + 2
   residual evaluations (n columns of y and n of y' at each of the two points, and each point's
   own residual). Detection runs at every size: at n = 150, the bound of the dense LU, a dense
   pattern would cost 2n = 300 evaluations per Jacobian, and a detected one usually a few.
2. **Column groups**: columns that share no row are perturbed together, and each one's entries
   are read from the rows it owns (Curtis, Powell & Reid, "On the estimation of sparse Jacobian
   matrices", J. Inst. Maths Applics 13, 1974). Finding few groups is colouring the column
   intersection graph (Coleman & More, SIAM J. Numer. Anal. 20, 1983); here greedily, columns
   in largest-first order (Welsh & Powell, Computer J. 10, 1967): a banded or block pattern needs
   about its bandwidth of groups, whatever n.
3. **The increments**, after DASSL (Brenan, Campbell & Petzold, *Numerical Solution of
   Initial-Value Problems in DAEs*, SIAM 1996, ch. 5, and DASSL's DDAJAC: del = sqrt(uround)
   max(|y_j|, |h y'_j|, wt_j), signed as h y'_j, y_j and y'_j moved together by del and c del)
   and IDA (Hindmarsh et al., "SUNDIALS: suite of nonlinear and differential/algebraic equation
   solvers", ACM TOMS 31, 2005; IDA's idaLsDenseDQJac likewise, with the floor 1/ewt_j).
   ``jacobians`` has no step: del = sqrt(uround) max(|v_j|, floor_j), v being y or y', signed
   as y'_j (forward in time). ``jacobian(t, y, y', c)`` and ``iteration_matrix_dense``, the
   iteration matrix the stepper factors, know c = alpha_s / h and move y_j by del and y'_j by
   c del together as DASSL does, with del = sqrt(uround) max(|y_j|, |y'_j| / c, floor_j): one
   set of groups on the union pattern. ``floor_j`` is atol_j / rtol_j, the threshold of MATLAB's
   numjac in ode15s (Shampine & Reichelt, "The MATLAB ODE suite", SIAM J. Sci. Comput. 18,
   1997): the size under which the variable is judged by atol. Not DASSL's wt_j ~ atol_j: with
   Robertson's atol(y3) = 1e-12 and y3 = 0 at the start, sqrt(uround) 1e-12 = 1.5e-20 vanishes
   in F3 = y1 + y2 + y3 - 1 next to y1 = 1, the entry dF3/dy3 comes out 0 and the first
   iteration matrix is singular. del is then rounded to (v_j + del) - v_j, a step exactly
   representable at v_j (DASSL).
4. **Cost** per Jacobian: 1 + (groups of dF/dy) + (groups of dF/dy') residual evaluations for
   ``jacobians`` (the consistent initialisation and the error filter read it), 1 + (groups of
   the union) for the iteration matrix. :attr:`DifferenceJacobians.nre` counts them all.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any
from collections.abc import Callable

import numpy as np
import scipy.sparse as sp

from bondflow.dae import EventAction, FastPaths, _union_pattern, fast_paths

UROUND = float(np.finfo(float).eps)
#: The relative increment of a difference quotient: sqrt(uround) balances truncation and rounding
#: for a residual computed to full precision (DASSL's and IDA's SQUR / srur).
SRUR = math.sqrt(UROUND)
#: Detection perturbs column j by DETECT_REL max(|v_j|, DETECT_FLOOR), away from zero. Large next
#: to a difference quotient's increment, so that a dependence changes the residual by far more than
#: its last bit (any change counts, there is no accuracy to lose); the absolute floor is in the
#: variable's SI unit (RADAU5's difference Jacobian also floors |y| at an absolute 1e-5).
DETECT_REL = 1e-3
DETECT_FLOOR = 1e-3
#: The second detection point lies OFFSET_REL max(|v_j|, DETECT_FLOOR) U(0.5, 1) from the first in
#: every variable, every derivative and t, away from zero: generic, and on each variable's side
#: of zero (a concentration stays positive).
OFFSET_REL = 0.1
#: Smaller offsets tried when the residual fails (raises or is not finite) at the second point.
OFFSET_RETRIES = (1.0, 1e-2, 1e-4)

#: What every DAE must give: attribute -> what is expected (in the error messages).
REQUIRED = {
    "n": "the number of unknowns, an int >= 1",
    "names": "one name per variable, n strings",
    "units": "one SI unit string per variable ('' for dimensionless), n strings",
    "kinds": "the class of each variable, n ints: 0 DIFFERENTIAL, 1 ALGEBRAIC, 2 INDEX2",
    "eq_kinds": "the class of each equation, n ints: 0 DIFFERENTIAL, 1 ALGEBRAIC, 2 CONSTRAINT",
    "t0": "the initial time [s], a float",
    "y0": "the initial values, an array (n,)",
    "yp0": "a guess of y' at t0, an array (n,)",
    "residual": "residual(t, y, yp) -> F, an array (n,)",
}
GUIDE = "see docs/own-dae.md"


class ResidualShapeError(ValueError):
    """The residual returned an array of the wrong shape."""


def _name(dae: Any) -> str:
    return type(dae).__name__


def _shape_error(dae: Any, attr: str, got: Any, n: int) -> ValueError:
    return ValueError(f"{_name(dae)}.{attr} has shape {np.shape(got)}, expected ({n},): {REQUIRED[attr]}; {GUIDE}")


def check_dae(dae: Any) -> None:
    """Check that ``dae`` gives what the solver reads: the attributes of :data:`REQUIRED` with the
    right shapes and classes, and consistent optional event attributes.

    Raises TypeError for a missing attribute or one of the wrong type, ValueError for a wrong
    shape or value; the message names the attribute and what was expected. Evaluates nothing.
    """
    missing = [a for a in REQUIRED if not hasattr(dae, a)]
    if missing:
        what = "; ".join(f"{a}: {REQUIRED[a]}" for a in missing)
        raise TypeError(f"{_name(dae)} is not a complete DAE: missing {', '.join(map(repr, missing))} "
                        f"({what}); {GUIDE}")
    n = dae.n
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise TypeError(f"{_name(dae)}.n is {n!r}, expected {REQUIRED['n']}; {GUIDE}")
    n = int(n)
    for attr in ("names", "units"):
        seq = getattr(dae, attr)
        if isinstance(seq, str) or not hasattr(seq, "__len__"):
            raise TypeError(f"{_name(dae)}.{attr} is {type(seq).__name__}, expected {REQUIRED[attr]}; {GUIDE}")
        if len(seq) != n:
            raise ValueError(f"{_name(dae)}.{attr} has {len(seq)} entries, expected n = {n}: {REQUIRED[attr]}; {GUIDE}")
        bad = [i for i, s in enumerate(seq) if not isinstance(s, str)]
        if bad:
            raise TypeError(f"{_name(dae)}.{attr}[{bad[0]}] is {seq[bad[0]]!r}, expected a string: "
                            f"{REQUIRED[attr]}; {GUIDE}")
    for attr in ("kinds", "eq_kinds"):
        k = np.asarray(getattr(dae, attr))
        if k.shape != (n,):
            raise _shape_error(dae, attr, k, n)
        if k.dtype.kind not in "iub" or not (0 <= int(k.min()) and int(k.max()) <= 2):
            raise ValueError(f"{_name(dae)}.{attr} holds {sorted(set(k.ravel().tolist()))[:6]}, expected "
                             f"{REQUIRED[attr]}; {GUIDE}")
    try:
        t0 = float(dae.t0)
    except (TypeError, ValueError):
        raise TypeError(f"{_name(dae)}.t0 is {dae.t0!r}, expected {REQUIRED['t0']}; {GUIDE}") from None
    if not math.isfinite(t0):
        raise ValueError(f"{_name(dae)}.t0 is {t0}, expected a finite time [s]; {GUIDE}")
    for attr in ("y0", "yp0"):
        try:
            v = np.asarray(getattr(dae, attr), dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{_name(dae)}.{attr} is not numeric, expected {REQUIRED[attr]}; {GUIDE}") from None
        if v.shape != (n,):
            raise _shape_error(dae, attr, v, n)
        if not np.isfinite(v).all():
            bad = np.flatnonzero(~np.isfinite(v))[:5].tolist()
            raise ValueError(f"{_name(dae)}.{attr} is not finite at {bad}; {GUIDE}")
    if not callable(dae.residual):
        raise TypeError(f"{_name(dae)}.residual is not callable, expected {REQUIRED['residual']}; {GUIDE}")
    for attr in ("jacobians", "jacobian", "events", "on_event", "mode_state", "set_mode_state"):
        if hasattr(dae, attr) and not callable(getattr(dae, attr)):
            raise TypeError(f"{_name(dae)}.{attr} is not callable; {GUIDE}")
    n_ev = getattr(dae, "n_events", 0)
    if isinstance(n_ev, bool) or not isinstance(n_ev, numbers.Integral) or n_ev < 0:
        raise TypeError(f"{_name(dae)}.n_events is {n_ev!r}, expected the number of event functions, "
                        f"an int >= 0; {GUIDE}")
    if n_ev:
        if not hasattr(dae, "events"):
            raise TypeError(f"{_name(dae)} has n_events = {n_ev} but no events(t, y, yp) -> array ({n_ev},); {GUIDE}")
        if hasattr(dae, "event_directions"):
            d = np.asarray(dae.event_directions)
            if d.shape != (n_ev,) or d.dtype.kind not in "iub" or not (-1 <= int(d.min()) and int(d.max()) <= 1):
                raise ValueError(f"{_name(dae)}.event_directions is {d.tolist()!r}, expected n_events = {n_ev} "
                                 f"values of -1 (falling), 0 (both) or +1 (rising); {GUIDE}")


# --- patterns and column groups --------------------------------------------------------------------

def as_pattern(p: Any, n: int, what: str = "pattern") -> sp.csc_matrix:
    """A sparsity pattern as a CSC matrix (n, n) of ones with sorted indices and no duplicates.

    ``p``: (rows, cols), two int sequences of equal length; or a dense (n, n) array (its nonzero
    entries); or a scipy.sparse matrix (its stored entries; of a boolean one, the True ones).
    """
    if sp.issparse(p):
        m = sp.coo_matrix(p)
        keep = m.data.astype(bool) if m.dtype == bool else np.ones(m.nnz, dtype=bool)
        rows, cols, shape = m.row[keep], m.col[keep], m.shape
    elif isinstance(p, np.ndarray):
        if p.ndim != 2:
            raise ValueError(f"{what}: a dense pattern must be an (n, n) array, got shape {p.shape}")
        rows, cols = np.nonzero(p)
        shape = p.shape
    else:
        try:
            rows, cols = (np.asarray(a) for a in p)
        except (TypeError, ValueError):
            raise TypeError(f"{what}: expected (rows, cols), an (n, n) array or a scipy.sparse matrix, "
                            f"got {type(p).__name__}") from None
        if rows.shape != cols.shape or rows.ndim != 1:
            raise ValueError(f"{what}: rows and cols must be 1-d of one length, "
                             f"got shapes {rows.shape} and {cols.shape}")
        if len(rows) and (rows.dtype.kind not in "iu" or cols.dtype.kind not in "iu"):
            raise TypeError(f"{what}: rows and cols must be integer arrays")
        shape = (n, n)
    if tuple(shape) != (n, n):
        raise ValueError(f"{what}: shape {tuple(shape)}, expected ({n}, {n})")
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    if len(rows) and (rows.min() < 0 or cols.min() < 0 or rows.max() >= n or cols.max() >= n):
        raise ValueError(f"{what}: an index outside 0..{n - 1}")
    keys = np.unique(cols * n + rows)  # (column-major, rows ascending within a column; duplicates merged)
    indptr = np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int32)
    return sp.csc_matrix((np.ones(len(keys)), (keys % n).astype(np.int32), indptr), shape=(n, n))


def column_groups(pattern: sp.spmatrix) -> np.ndarray:
    """Groups of structurally orthogonal columns (no two in a group share a row): the group of
    each column, an int array (n,), -1 for a column without entries (never perturbed).

    A greedy colouring of the column intersection graph in largest-first order (Curtis, Powell &
    Reid 1974; Coleman & More 1983): each column, most-connected first, takes the lowest group
    that none of the columns it shares a row with holds. Groups are numbered 0, 1, ...
    """
    p = sp.csc_matrix(pattern, dtype=float)
    p.data[:] = 1.0
    n = p.shape[1]
    g = (p.T @ p).tocsr()  # g[j, k] > 0: columns j and k share a row
    g.sort_indices()
    nonempty = np.diff(p.indptr) > 0
    degree = np.diff(g.indptr)
    order = np.argsort(-degree, kind="stable")
    group = np.full(n, -1, dtype=np.int64)
    seen = np.full(n + 1, -1, dtype=np.int64)  # seen[c] == j: group c is taken by a neighbour of j
    indptr, indices = g.indptr.tolist(), g.indices
    for j in order.tolist():
        if not nonempty[j]:
            continue
        taken = group[indices[indptr[j]:indptr[j + 1]]]
        seen[taken[taken >= 0]] = j
        c = 0
        while seen[c] == j:
            c += 1
        group[j] = c
    return group


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Entries that differ in any bit (NaN equal to NaN: a row already not finite is not a change)."""
    return ~((a == b) | (np.isnan(a) & np.isnan(b)))


def _away_from_zero(v: np.ndarray) -> np.ndarray:
    """+1 where v >= 0, -1 where v < 0."""
    return np.where(v < 0, -1.0, 1.0)


# --- the difference Jacobians --------------------------------------------------------------------

def _per_variable(v: Any, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.ndim and a.shape != (n,):
        raise ValueError(f"{what} has shape {a.shape}, expected a scalar or ({n},)")
    return np.broadcast_to(a, (n,)).copy()


class DifferenceJacobians:
    """dF/dy and dF/dy' of ``dae`` by column-grouped difference quotients (see the module docstring).

    ``dae``: anything with ``n``, ``t0``, ``y0``, ``yp0`` and ``residual(t, y, yp)`` (a list or
    any numeric array of n entries). ``atol``, ``rtol``: the run's tolerances (scalars or (n,));
    they set ``floor``, the size below which a variable counts as small (default atol / rtol, in
    each variable's unit; for the y' columns the same number per second). ``pattern``: the
    patterns of (dF/dy, dF/dy'), each in a form :func:`as_pattern` takes; default the DAE's
    ``jacobian_patterns``, else detected at construction (4n + 2 residual evaluations).
    ``seed``: of the second detection point.

    ``nre``: residual evaluations made so far (detection included); ``nre_detect``: those of the
    detection. ``pattern_y``, ``pattern_yp``, ``pattern``: the fixed patterns of dF/dy, dF/dy' and
    their union (CSC of ones); ``groups_y``, ``groups_yp``, ``groups``: each column's group (-1:
    never perturbed); ``n_groups_y``, ``n_groups_yp``, ``n_groups``: their numbers.
    """

    def __init__(self, dae: Any, atol: float | np.ndarray = 1e-8, pattern: Any = None, *,
                 rtol: float | np.ndarray = 1e-6, floor: float | np.ndarray | None = None, seed: int = 0) -> None:
        self.dae = dae
        n = self.n = int(dae.n)
        if floor is None:
            # MATLAB's numjac threshold in ode15s, atol/rtol: below it a variable's error is judged by atol;
            # above it the increment is relative (rtol below sqrt(uround) would make it absurd: capped)
            floor = _per_variable(atol, n, "atol") / np.maximum(_per_variable(rtol, n, "rtol"), SRUR)
        self.floor = _per_variable(floor, n, "floor")
        if not (np.isfinite(self.floor).all() and (self.floor >= 0).all()):
            raise ValueError("the increment floor (atol / rtol) must be finite and >= 0")
        self._residual = dae.residual
        self.nre = 0
        self.nre_detect = 0
        self.detect_note = ""
        if pattern is None:
            pattern = getattr(dae, "jacobian_patterns", None)
        if pattern is not None:
            try:
                py, pyp = pattern
            except (TypeError, ValueError):
                raise TypeError(f"{_name(dae)}.jacobian_patterns: expected a pair (pattern of dF/dy, pattern of "
                                "dF/dy'), each (rows, cols), an (n, n) array or a scipy.sparse matrix") from None
            self.pattern_y = as_pattern(py, n, f"{_name(dae)}.jacobian_patterns[0] (dF/dy)")
            self.pattern_yp = as_pattern(pyp, n, f"{_name(dae)}.jacobian_patterns[1] (dF/dy')")
            self.source = "declared"
        else:
            self.pattern_y, self.pattern_yp = self._detect(float(dae.t0), np.asarray(dae.y0, dtype=float),
                                                           np.asarray(dae.yp0, dtype=float), seed)
            self.source = "detected"
        self.pattern = as_pattern(self.pattern_y + self.pattern_yp, n)
        self.groups_y = column_groups(self.pattern_y)
        self.groups_yp = column_groups(self.pattern_yp)
        self.groups = column_groups(self.pattern)
        self._plan_y = self._plan(self.pattern_y, self.groups_y)
        self._plan_yp = self._plan(self.pattern_yp, self.groups_yp)
        self._plan_c = self._plan(self.pattern, self.groups)
        self._union: tuple | None = None

    # -- bookkeeping ---------------------------------------------------------------------------
    @property
    def n_groups_y(self) -> int:
        """Residual evaluations for dF/dy per :meth:`jacobians` call (its column groups)."""
        return int(self.groups_y.max(initial=-1)) + 1

    @property
    def n_groups_yp(self) -> int:
        """Residual evaluations for dF/dy' per :meth:`jacobians` call."""
        return int(self.groups_yp.max(initial=-1)) + 1

    @property
    def n_groups(self) -> int:
        """Residual evaluations for dF/dy + c dF/dy' per :meth:`jacobian` call (groups of the union)."""
        return int(self.groups.max(initial=-1)) + 1

    def describe(self) -> str:
        """One line for the solver's ``stats["jacobian"]``."""
        return (f"difference quotients: {self.n_groups_y} + {self.n_groups_yp} column groups on a {self.source} "
                f"pattern of {self.pattern_y.nnz} + {self.pattern_yp.nnz} entries ({self.n_groups} for "
                f"dF/dy + c dF/dy')" + self.detect_note)

    def __repr__(self) -> str:
        return f"DifferenceJacobians(n={self.n}: {self.describe()})"

    def coo_patterns(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """((rows, cols) of dF/dy, (rows, cols) of dF/dy'), the fixed patterns."""
        def rc(m: sp.csc_matrix) -> tuple[np.ndarray, np.ndarray]:
            return m.indices.astype(np.int64), np.repeat(np.arange(self.n), np.diff(m.indptr))
        return rc(self.pattern_y), rc(self.pattern_yp)

    def _res(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        self.nre += 1
        f = np.asarray(self._residual(t, y, yp), dtype=float)
        if f.shape != (self.n,):
            raise ResidualShapeError(f"{_name(self.dae)}.residual returned shape {f.shape}, expected ({self.n},): "
                                     f"{REQUIRED['residual']}; {GUIDE}")
        return f

    # -- detection -----------------------------------------------------------------------------
    def _columns_changed(self, t: float, y: np.ndarray, yp: np.ndarray, f: np.ndarray,
                         rows: list, cols: list, which: int) -> None:
        """Append (rows, cols) of every column of y (which = 0) or y' (1) that changes F at (t, y, yp)."""
        v = (y, yp)[which]
        d = _away_from_zero(v) * DETECT_REL * np.maximum(np.abs(v), DETECT_FLOOR)
        for j in range(self.n):
            w = v.copy()
            w[j] += d[j]
            fj = self._res(t, w, yp) if which == 0 else self._res(t, y, w)
            hit = np.flatnonzero(_changed(fj, f))
            rows.append(hit)
            cols.append(np.full(len(hit), j))

    def _detect(self, t0: float, y0: np.ndarray, yp0: np.ndarray, seed: int) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        n = self.n
        before = self.nre
        found: list[tuple[list, list]] = [([], []), ([], [])]
        f0 = self._res(t0, y0, yp0)
        for which in (0, 1):
            self._columns_changed(t0, y0, yp0, f0, *found[which], which)
        # the second point: every variable, derivative and t moved, so that entries that vanish at the first
        # (a product with a variable that starts at zero) show; if the residual fails there, nearer
        rng = np.random.default_rng(seed)
        u = rng.uniform(0.5, 1.0, size=2 * n + 1)
        for scale in OFFSET_RETRIES:
            def moved(v: np.ndarray, uu: np.ndarray, scale: float = scale) -> np.ndarray:
                return v + _away_from_zero(v) * scale * OFFSET_REL * np.maximum(np.abs(v), DETECT_FLOOR) * uu
            t1 = float(moved(np.array([t0]), u[-1:])[0])
            y1, yp1 = moved(y0, u[:n]), moved(yp0, u[n:2 * n])
            try:
                f1 = self._res(t1, y1, yp1)
                ok = bool(np.isfinite(f1).all())
                if ok:
                    for which in (0, 1):
                        self._columns_changed(t1, y1, yp1, f1, *found[which], which)
            except ResidualShapeError:
                raise
            except Exception:  # noqa: BLE001 - a residual that fails away from y0: try nearer, else skip the point
                ok = False
            if ok:
                break
        else:
            self.detect_note = "; the residual failed at the second detection point: detected at y0 only"
        self.nre_detect = self.nre - before
        pats = []
        for rows, cols in found:
            pats.append(as_pattern((np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64)), n))
        return pats[0], pats[1]

    # -- the Jacobians -------------------------------------------------------------------------
    def _plan(self, pattern: sp.csc_matrix, groups: np.ndarray
              ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Per group: its columns, and for each entry of the pattern in them its position in
        ``pattern.data``, its row and its column."""
        cols_of_entry = np.repeat(np.arange(self.n), np.diff(pattern.indptr))
        g_of_entry = groups[cols_of_entry]
        plan = []
        for g in range(int(groups.max(initial=-1)) + 1):
            pos = np.flatnonzero(g_of_entry == g)
            plan.append((np.flatnonzero(groups == g), pos, pattern.indices[pos].astype(np.int64), cols_of_entry[pos]))
        return plan

    def _increments(self, scale: np.ndarray, v: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """sqrt(uround) max(scale, floor), signed as y' (as h y' forward in time), made exact for v."""
        s = np.maximum(scale, self.floor)
        s[s == 0.0] = 1.0  # (the variable and the floor both 0: any finite step)
        d = SRUR * s * _away_from_zero(yp)
        d = (v + d) - v
        d[d == 0.0] = SRUR  # (unreachable for finite v: d >= sqrt(uround) |v|)
        return d

    def _quotients(self, t: float, y: np.ndarray, yp: np.ndarray, f0: np.ndarray, plan: list, nnz: int,
                   dy: np.ndarray | None, dyp: np.ndarray | None, div: np.ndarray) -> np.ndarray:
        """The entries of one matrix: per group, y += dy and y' += dyp in its columns (either may be
        None), (F - f0) / div per entry."""
        data = np.zeros(nnz)
        for cols, pos, rows, entry_cols in plan:
            w, wp = y, yp
            if dy is not None:
                w = y.copy()
                w[cols] += dy[cols]
            if dyp is not None:
                wp = yp.copy()
                wp[cols] += dyp[cols]
            fg = self._res(t, w, wp)
            data[pos] = (fg[rows] - f0[rows]) / div[entry_cols]
        return data

    def _csc(self, pattern: sp.csc_matrix, data: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((data, pattern.indices.copy(), pattern.indptr.copy()), shape=(self.n, self.n))

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(dF/dy, dF/dy') at (t [s], y (n,), y' (n,)): CSC (n, n) on the fixed patterns;
        1 + n_groups_y + n_groups_yp residual evaluations. Increments sqrt(uround) max(|y_j|,
        floor_j) and sqrt(uround) max(|y'_j|, floor_j)."""
        y = np.array(y, dtype=float)
        yp = np.array(yp, dtype=float)
        f0 = self._res(t, y, yp)
        dy = self._increments(np.abs(y), y, yp)
        dyp = self._increments(np.abs(yp), yp, yp)
        jy = self._quotients(t, y, yp, f0, self._plan_y, self.pattern_y.nnz, dy, None, dy)
        jyp = self._quotients(t, y, yp, f0, self._plan_yp, self.pattern_yp.nnz, None, dyp, dyp)
        return self._csc(self.pattern_y, jy), self._csc(self.pattern_yp, jyp)

    def _combined(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> np.ndarray:
        """The entries of dF/dy + c dF/dy' on ``pattern``, as DASSL's DDAJAC makes them: y_j += del,
        y'_j += c del together, del = sqrt(uround) max(|y_j|, |y'_j| / c, floor_j) (1/c stands for
        h: c = alpha_s / h); 1 + n_groups residual evaluations."""
        y = np.array(y, dtype=float)
        yp = np.array(yp, dtype=float)
        f0 = self._res(t, y, yp)
        c = float(c)
        scale = np.abs(y) if c <= 0.0 else np.maximum(np.abs(y), np.abs(yp) / c)
        d = self._increments(scale, y, yp)
        return self._quotients(t, y, yp, f0, self._plan_c, self.pattern.nnz, d, c * d, d)

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix:
        """dF/dy + c dF/dy', CSC (n, n) on the union of the two fixed patterns (entries that
        cancel stay stored, as :meth:`bondflow.dae.DAEBase.jacobian` keeps them), by DASSL's
        combined differences (:meth:`_combined`)."""
        return self._csc(self.pattern, self._combined(t, y, yp, c))

    def iteration_matrix_dense(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> np.ndarray:
        """The same matrix as a fresh dense Fortran-ordered (n, n) array (a fast path, bondflow.dae.FastPaths:
        the solver's dense LU of small systems reads it)."""
        a = np.zeros((self.n, self.n), order="F")
        cols = np.repeat(np.arange(self.n), np.diff(self.pattern.indptr))
        a[self.pattern.indices, cols] = self._combined(t, y, yp, c)
        return a


def _iteration_matrix(owner: Any, jy: sp.csc_matrix, jyp: sp.csc_matrix, c: float) -> sp.csc_matrix:
    """jy + c jyp on the union of their patterns; the maps are kept on ``owner._union``."""
    n = jy.shape[0]
    maps = owner._union
    if maps is None or maps[0] != (jy.nnz, jyp.nnz):
        maps = owner._union = ((jy.nnz, jyp.nnz), *_union_pattern(n, jy, jyp))
    _, indices, indptr, pos_y, pos_yp = maps
    data = np.zeros(len(indices))
    np.add.at(data, pos_y, jy.data)
    np.add.at(data, pos_yp, c * jyp.data)
    return sp.csc_matrix((data, indices, indptr), shape=(n, n))


# --- the completed DAE --------------------------------------------------------------------------

def _no_events(t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
    return np.zeros(0)


def _no_action(t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray) -> EventAction:
    return EventAction()


def _no_modes() -> Any:
    return None


def _set_no_modes(state: Any) -> None:
    return None


class CompletedDAE:
    """A DAE with what the solver reads made complete: ``jacobians`` (difference quotients, or the
    DAE's own), ``jacobian`` on the union pattern, and the defaults of the optional parts where
    the DAE has none (``n_events = 0``, ``event_directions`` all 0, ``events`` (none),
    ``on_event`` (changes nothing), ``mode_state`` (None), ``set_mode_state`` (does nothing)).
    Every other attribute, read or set, is the wrapped DAE's (``dae``).

    ``differences``: the :class:`DifferenceJacobians`, or None when the DAE gives ``jacobians``.
    """

    _OWN = frozenset({"dae", "differences", "_union"})

    def __init__(self, dae: Any, differences: DifferenceJacobians | None) -> None:
        object.__setattr__(self, "dae", dae)
        object.__setattr__(self, "differences", differences)
        object.__setattr__(self, "_union", None)

    def __getattr__(self, name: str) -> Any:
        # (called only for names the wrapper lacks; dunders and its own fields are never forwarded, so
        # that copy and pickle, which look them up before __init__ has run, do not recurse)
        if name.startswith("__") or name in CompletedDAE._OWN:
            raise AttributeError(name)
        dae = self.__dict__["dae"]
        try:
            return getattr(dae, name)
        except AttributeError:
            pass
        if name == "n_events":
            return 0
        if name == "event_directions":
            return np.zeros(int(getattr(dae, "n_events", 0)), dtype=np.int8)
        defaults: dict[str, Callable[..., Any]] = {"events": _no_events, "on_event": _no_action,
                                                   "mode_state": _no_modes, "set_mode_state": _set_no_modes}
        if name in defaults:
            return defaults[name]
        raise AttributeError(f"{_name(dae)} has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if name in CompletedDAE._OWN:
            object.__setattr__(self, name, value)
        else:
            setattr(self.dae, name, value)

    def __repr__(self) -> str:
        return f"CompletedDAE({self.dae!r}, jacobian: {self.describe_jacobian()})"

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """F (n,) as a float array (the DAE's residual may return a list or another dtype)."""
        return np.asarray(self.dae.residual(t, y, yp), dtype=float)

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(dF/dy, dF/dy'), CSC (n, n), fixed patterns."""
        if self.differences is not None:
            return self.differences.jacobians(t, y, yp)
        jy, jyp = self.dae.jacobians(t, y, yp)
        return sp.csc_matrix(jy), sp.csc_matrix(jyp)

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix:
        """dF/dy + c dF/dy', CSC (n, n), on the union of the two fixed patterns."""
        if self.differences is not None:
            return self.differences.jacobian(t, y, yp, c)
        jy, jyp = self.jacobians(t, y, yp)
        return _iteration_matrix(self, jy, jyp, c)

    @property
    def fast(self) -> FastPaths:
        """The DAE's own fast paths, with the difference quotients' dense iteration matrix and fixed
        patterns where it has none (:class:`bondflow.dae.FastPaths`)."""
        own = fast_paths(self.dae)
        if self.differences is None:
            return own
        return dataclasses.replace(own, iteration_matrix_dense=own.iteration_matrix_dense
                                   or self.differences.iteration_matrix_dense,
                                   coo_patterns=own.coo_patterns or self.differences.coo_patterns)

    def describe_jacobian(self) -> str:
        """What gives the Jacobians, in one line: "analytic" or :meth:`DifferenceJacobians.describe`."""
        return "analytic" if self.differences is None else self.differences.describe()


def complete(dae: Any, atol: float | np.ndarray = 1e-8, rtol: float | np.ndarray = 1e-6) -> Any:
    """``dae`` checked (:func:`check_dae`) and made complete for the solver.

    A DAE that gives ``jacobians`` and ``jacobian`` comes back as it is. Otherwise a
    :class:`CompletedDAE` wraps it: with difference-quotient Jacobians (:class:`DifferenceJacobians`,
    their pattern detected now unless the DAE declares ``jacobian_patterns``; the run's ``atol``
    and ``rtol``, scalars or (n,), floor their increments at atol / rtol) when it has no
    ``jacobians``, and the defaults of the optional
    parts it lacks. Raises TypeError / ValueError for a DAE that lacks or misshapes what the solver
    needs, and ValueError for a residual of the wrong shape.
    """
    if isinstance(dae, CompletedDAE):
        return dae
    check_dae(dae)
    has_jacobians = hasattr(dae, "jacobians")
    if has_jacobians and hasattr(dae, "jacobian"):
        return dae
    return CompletedDAE(dae, None if has_jacobians else DifferenceJacobians(dae, atol=atol, rtol=rtol))


def jacobian_stats(dae: Any) -> tuple[str, int]:
    """(what gives the Jacobians of ``dae``, residual evaluations spent on difference quotients)."""
    if isinstance(dae, CompletedDAE):
        dq = dae.differences
        return dae.describe_jacobian(), (dq.nre if dq is not None else 0)
    return "analytic", 0
