"""What makes a compiled model's start impossible to integrate, found before the solver takes a step.

The compiler's structural analysis (:mod:`.structure`, Dulmage-Mendelsohn on the sparsity pattern) finds
equations that cannot determine the unknowns whatever their values. Two faults it cannot see are found
here, numerically, at the start (t0, y0, y0'):

1. **Values that are not finite**: a residual (a law dividing by an unknown that starts at zero, the
   logarithm of one) or an entry of the iteration matrix (a square root's slope at zero). Each is reported
   with the component, its equation in the component's own names and the values it was evaluated at.
2. **A numerically singular iteration matrix** G = dF/dy + c dF/dy' of a structurally regular system:
   every equation has an unknown of its own, but some equations are dependent (a source driven by a
   sensor of its own port: ``e = u`` and ``u = e``). G is put in block triangular form by a maximum
   matching and its strongly connected components (det G is the product of the blocks' determinants),
   scaled so that every row and column has largest entry 1, and each block's rank is found by a QR
   factorisation with column pivoting (LAPACK geqp3; blocks over :data:`DENSE_MAX` by a sparse LU and
   inverse iteration). The null vectors of a rank-deficient block, mapped back to equations and unknowns,
   name the components involved.

G is singular for every step size only if it is singular for every c (det G(c) is a polynomial in c), so
a start is reported singular only if G is at two values of c and also at a point near the start: a law
whose slope vanishes exactly at the start values (``e = a f**3`` at f = 0) is no fault of the model, and
the solver's consistent initialisation steps off it. The check costs one LU of G where G is clearly
regular (the usual case).

``bondflow check`` and ``bondflow run`` call :func:`check_start` before integrating, and so does
:meth:`bondflow.CompiledDAE.simulate`.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from ..components import ModelError
from ..matching import maximum_matching

#: The two leading coefficients c of G = dF/dy + c dF/dy' at which singularity is tested (1/s: steps of
#: ~1 ms and ~1 us), far apart so that neither is near a generalised eigenvalue of the pencil by chance.
C_VALUES = (997.0, 1.003e6)
#: Blocks up to this size are factored dense (QR with column pivoting); larger ones by a sparse LU.
DENSE_MAX = 400
#: A pivot (of LU or QR) of the equilibrated matrix below this times its largest one counts as zero; an
#: LU with every pivot above QUICK_ACCEPT of the largest is taken as regular without the QR.
RANK_RTOL = 1e-12
QUICK_ACCEPT = 1e-7
#: An unknown or equation takes part in a null vector where its entry exceeds this share of the largest.
INVOLVED = 1e-3
#: How far the nearby point lies from the start, relative to (1 + |y0|), per unknown.
NEARBY = 1e-3
#: How many equations and unknowns a message lists.
SHOWN = 8


class StartError(ModelError):
    """The start of a compiled model cannot be integrated. ``kind``: ``"not finite"`` or ``"singular"``;
    ``rows`` and ``cols``: the equations and unknowns involved (indices of F and y); ``components``: the
    paths of the components whose equations are involved."""

    def __init__(self, message: str, kind: str, rows: list[int], cols: list[int], components: list[str]):
        super().__init__(message)
        self.kind, self.rows, self.cols, self.components = kind, rows, cols, components


# ----- naming ------------------------------------------------------------------------------------
def _full(dae: Any, y: np.ndarray, yp: np.ndarray) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """(the unreduced CompiledDAE of a ReducedDAE, a map of its rows to the full model's, y and y' in the full
    model's unknowns: eliminated variables are algebraic, their derivatives zero)."""
    full = dae.full
    yp_full = np.zeros(full.n)
    yp_full[dae.plan.kept] = yp
    return full, (lambda r: int(dae.rows[r])), dae.expand(y), yp_full


def _values(full: Any, row: int, y: np.ndarray, yp: np.ndarray) -> str:
    """``"p = 0, I = 0"``: the values the equation ``row`` of the full model reads at (y, y'), by the names
    its text uses (parameters, the instance's unknowns, their derivatives)."""
    if not hasattr(full, "groups") or row >= full.jrow0:
        return ""
    for g in full.groups:
        k = g.kernel
        if not g.row0 <= row < g.row0 + k.n_eq * g.N:
            continue
        i, j = divmod(row - g.row0, g.N)
        tokens = set(re.findall(r"[A-Za-z_]\w*", k.equations[i]))
        shown = []
        for m, lv in enumerate(k.local):
            sym = (f"{lv.port}_{'e' if lv.kind == 'effort' else 'f'}{lv.index}" if lv.kind in ("effort", "flow")
                   else lv.name)
            if sym in tokens:
                shown.append(f"{lv.name} = {float(g.S[m, j] * y[g.L[m, j]]):.6g}")
        for s_i, m in enumerate(k.state_local):
            if f"der_{k.local[m].name}" in tokens:
                shown.append(f"{k.local[m].name}' = {float(g.Sd[s_i, j] * yp[g.Ld[s_i, j]]):.6g}")
        for r, pname in enumerate(k.params):
            if pname in tokens:
                shown.append(f"{pname} = {float(g.P[r, j]):.6g}")
        return ", ".join(shown)
    return ""


def _pretty(full: Any, row: int, text: str) -> str:
    """An owner text in the component's own names: ``port_f0`` -> ``port.f``, ``der_q`` -> ``q'``."""
    if not hasattr(full, "groups") or row >= full.jrow0:
        return text
    for g in full.groups:
        k = g.kernel
        if g.row0 <= row < g.row0 + k.n_eq * g.N:
            for lv in k.local:
                if lv.kind in ("effort", "flow"):
                    sym = f"{lv.port}_{'e' if lv.kind == 'effort' else 'f'}{lv.index}"
                    text = re.sub(rf"\b{re.escape(sym)}\b", lv.name, text)
            return re.sub(r"\bder_(\w+)", r"\1'", text)
    return text


def _owners(dae: Any, rows: list[int]) -> tuple[list[str], list[str]]:
    """(each row's "path (Type: equation = 0)" in the component's names, the component paths in order of
    first appearance)."""
    texts = [_pretty(dae, int(r), dae.equation_owner(int(r))) for r in rows]
    comps = list(dict.fromkeys(t.split(" (")[0] for t in texts))
    return texts, comps


def _unknowns(dae: Any, cols: list[int]) -> list[str]:
    units = list(getattr(dae, "units", [""] * dae.n))
    return [f"{dae.names[c]} [{units[c]}]" if units[c] else dae.names[c] for c in cols]


# ----- 1. values that are not finite ------------------------------------------------------------
def _not_finite(dae: Any, t: float, y: np.ndarray, yp: np.ndarray) -> StartError | None:
    with np.errstate(all="ignore"):
        F = np.asarray(dae.residual(t, y, yp), dtype=float)
    bad = np.flatnonzero(~np.isfinite(F))
    if len(bad):
        texts, comps = _owners(dae, bad[:SHOWN].tolist())
        parts = []
        for r, text in zip(bad[:SHOWN].tolist(), texts):
            vals = _values(dae, r, y, yp)
            parts.append(f"{text} is {F[r]:g}" + (f" at {vals}" if vals else ""))
        more = f" (and {len(bad) - SHOWN} more)" if len(bad) > SHOWN else ""
        msg = (f"the equations are not finite at the start (t = {t:g} s, at the initial values): "
               f"{'; '.join(parts)}{more}. A law divides by, or takes the logarithm or root of, a value that is "
               f"zero or negative there: give the state another initial value, or a parameter another value")
        return StartError(msg, "not finite", bad.tolist(), [], comps)
    with np.errstate(all="ignore"):
        G = dae.jacobian(t, y, yp, C_VALUES[0]).tocoo()
    bad_e = ~np.isfinite(G.data)
    if bad_e.any():
        rows, cols = G.row[bad_e], G.col[bad_e]
        texts, comps = _owners(dae, rows[:SHOWN].tolist())
        names = _unknowns(dae, cols[:SHOWN].tolist())
        parts = [f"d({text})/d({name})" for text, name in zip(texts, names)]
        msg = (f"the iteration matrix is not finite at the start (t = {t:g} s, at the initial values): "
               f"{'; '.join(parts)}. A law's slope is infinite there (a square root or a power below one of a "
               f"value that starts at zero): give the state another initial value, or smooth the law")
        return StartError(msg, "not finite", sorted(set(rows.tolist())), sorted(set(cols.tolist())), comps)
    return None


# ----- 2. a numerically singular iteration matrix -----------------------------------------------
def _equilibrate(A: sp.csr_matrix) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """D_r A D_c with every row's and then every column's largest |entry| 1 (zero rows and columns kept)."""
    absA = abs(A)
    rmax = np.asarray(absA.max(axis=1).todense()).ravel()
    dr = np.where(rmax > 0, 1.0 / np.where(rmax > 0, rmax, 1.0), 1.0)
    B = sp.diags(dr) @ A
    cmax = np.asarray(abs(B).max(axis=0).todense()).ravel()
    dc = np.where(cmax > 0, 1.0 / np.where(cmax > 0, cmax, 1.0), 1.0)
    return (B @ sp.diags(dc)).tocsr(), dr, dc


def _quick_regular(B: sp.csr_matrix) -> bool:
    """An LU of the equilibrated matrix whose every pivot is well above zero: regular, no more to do."""
    # (SuperLU at every size: one thread, where a threaded dense LAPACK call wakes its thread pool, which
    # on a loaded machine costs far more than the factorisation)
    try:
        d = np.abs(spla.splu(B.tocsc()).U.diagonal())
    except (RuntimeError, ValueError):  # "Factor is exactly singular"
        return False
    return bool(len(d) == 0 or (np.isfinite(d).all() and d.min() > QUICK_ACCEPT * max(d.max(), 1.0)))


def _blocks(pattern: sp.csr_matrix) -> list[tuple[np.ndarray, np.ndarray]]:
    """The diagonal blocks (rows, cols) of the block triangular form of a square pattern with a perfect
    matching: a column depends on the columns of its matched row's entries; the strongly connected
    components of that graph are the blocks."""
    n = pattern.shape[0]
    col_of_row = maximum_matching(pattern.indptr, pattern.indices, n)
    if (col_of_row < 0).any():  # (not structurally regular: the compiler reports that case itself)
        return [(np.arange(n), np.arange(n))]
    row_of_col = np.empty(n, dtype=np.int64)
    row_of_col[col_of_row] = np.arange(n)
    # column j -> the columns of the row matched to j
    P = pattern[row_of_col]
    graph = sp.csr_matrix((np.ones(P.nnz), P.indices, P.indptr), shape=(n, n))
    count, label = connected_components(graph, directed=True, connection="strong")
    order = np.argsort(label, kind="stable")
    cuts = np.flatnonzero(np.diff(label[order])) + 1
    return [(row_of_col[cols], cols) for cols in np.split(order, cuts)]


def _null_dense(M: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(right, left) null vectors (columns) of a dense square M by QR with column pivoting, or None if M
    has full numerical rank."""
    k = M.shape[0]
    Q, R, perm = sla.qr(M, pivoting=True, check_finite=False)
    d = np.abs(np.diag(R))
    top = d[0] if len(d) else 0.0
    rank = int(np.sum(d > RANK_RTOL * max(top, 1e-300) * max(k, 1))) if top > 0 else 0
    if rank == k:
        return None
    # M P = Q R, R = [R11 R12; 0 ~0]: right null vectors P [-R11^-1 R12; I], left ones Q[:, rank:]
    R11, R12 = R[:rank, :rank], R[:rank, rank:]
    X = np.vstack([-sla.solve_triangular(R11, R12, check_finite=False) if rank else np.zeros((0, k - rank)),
                   np.eye(k - rank)])
    right = np.empty_like(X)
    right[perm] = X
    return right, Q[:, rank:]


def _null_sparse(M: sp.csc_matrix) -> tuple[np.ndarray, np.ndarray] | None:
    """As :func:`_null_dense` for a large block: a sparse LU whose pivots are all well above zero means full
    rank; else one step of inverse iteration with a shifted LU gives a right and a left null vector."""
    k = M.shape[0]
    try:
        d = np.abs(spla.splu(M).U.diagonal())
        if np.isfinite(d).all() and d.min() > QUICK_ACCEPT * max(d.max(), 1.0):
            return None
    except RuntimeError:
        pass
    shift = 1e-10
    try:
        lu = spla.splu((M + shift * sp.eye(k, format="csc")).tocsc())
    except RuntimeError:
        return None  # (cannot tell: not reported)
    b = np.random.default_rng(0).standard_normal(k)
    x, z = lu.solve(b), lu.solve(b, trans="T")
    if not (np.isfinite(x).all() and np.isfinite(z).all()):
        return None
    x, z = x / np.abs(x).max(), z / np.abs(z).max()
    if np.abs(M @ x).max() > 1e3 * shift:  # (x is no null vector: the block is merely ill-conditioned)
        return None
    return x[:, None], z[:, None]


def _involved(B: sp.csr_matrix, k: int) -> tuple[list[int], list[int]]:
    """(rows, cols) with a share above INVOLVED in the k-dimensional left and right null spaces of the
    equilibrated B: by an SVD up to DENSE_MAX unknowns, else by two steps of inverse iteration with a
    shifted sparse LU. (A block's own null vectors can miss equations of other blocks that the dependency
    runs through: an effort source and an ideal short across it, e = E and e = 0 f.)"""
    n = B.shape[0]
    if n <= DENSE_MAX:
        U, _, Vt = sla.svd(B.toarray(), check_finite=False)
        right, left = Vt[n - k:].T, U[:, n - k:]
    else:
        shift = 1e-8
        lu = spla.splu((B + shift * sp.eye(n, format="csr")).tocsc())
        right = np.random.default_rng(0).standard_normal((n, k))
        left = right.copy()
        for _ in range(2):
            right = lu.solve(right)
            left = lu.solve(left, trans="T")
            right /= np.abs(right).max(axis=0)
            left /= np.abs(left).max(axis=0)
    r_w, l_w = np.abs(right).max(axis=1), np.abs(left).max(axis=1)
    return (np.flatnonzero(l_w > INVOLVED * l_w.max()).tolist(), np.flatnonzero(r_w > INVOLVED * r_w.max()).tolist())


def _singular_blocks(G: sp.spmatrix, blocks: list[tuple[np.ndarray, np.ndarray]] | None
                     ) -> tuple[tuple[list[int], list[int]] | None, list[tuple[np.ndarray, np.ndarray]] | None]:
    """((rows, cols) involved in G's numerical singularity, or None if G is regular; the blocks used). The
    verdict is each diagonal block's rank (det G is their product); the rows and columns are those of G's
    null vectors."""
    A = sp.csr_matrix(G)
    A.sum_duplicates()
    B, _, _ = _equilibrate(A)
    if _quick_regular(B):
        return None, blocks
    if blocks is None:
        blocks = _blocks(sp.csr_matrix((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape))
    deficiency = 0
    Bc = B.tocsc()
    for rows, cols in blocks:
        M = Bc[:, cols].tocsr()[rows]
        found = _null_dense(M.toarray()) if len(rows) <= DENSE_MAX else _null_sparse(M.tocsc())
        if found is not None:
            deficiency += found[0].shape[1]
    if not deficiency:
        return None, blocks
    return _involved(B, deficiency), blocks


def _singular(dae: Any, t: float, y: np.ndarray, yp: np.ndarray, nearby: bool = True) -> StartError | None:
    with np.errstate(all="ignore"):
        found, blocks = _singular_blocks(dae.jacobian(t, y, yp, C_VALUES[0]), None)
        if found is None:
            return None
        again, blocks = _singular_blocks(dae.jacobian(t, y, yp, C_VALUES[1]), blocks)
        if again is None:
            return None
        if not nearby:
            return _singular_error(dae, found, t, nearby=False)
        rng = np.random.default_rng(12345)
        y1 = y + NEARBY * (1.0 + np.abs(y)) * rng.standard_normal(len(y))
        yp1 = yp + NEARBY * (1.0 + np.abs(yp)) * rng.standard_normal(len(yp))
        G1 = dae.jacobian(t, y1, yp1, C_VALUES[0])
        if not np.isfinite(G1.data).all():
            return None  # (the laws leave their domain nearby: no verdict)
        near, _ = _singular_blocks(G1, blocks)
        if near is None:
            return None  # singular at the start values only: the solver's initialisation may step off it
    return _singular_error(dae, found, t)


def _singular_error(dae: Any, found: tuple[list[int], list[int]], t: float, nearby: bool = True) -> StartError:
    rows, cols = found
    texts, comps = _owners(dae, rows[:SHOWN])
    more_r = f" (and {len(rows) - SHOWN} more)" if len(rows) > SHOWN else ""
    more_c = f" (and {len(cols) - SHOWN} more)" if len(cols) > SHOWN else ""
    why = ("so the iteration matrix dF/dy + c dF/dy' is singular for every step size" if nearby else
           f"at the initial values (t = {t:g} s), where the iteration matrix dF/dy + c dF/dy' is singular for "
           f"every step size (a law whose slope is zero there, e.g. a cube at zero)")
    msg = (f"the model is singular at the start: its equations are structurally sound (each has an unknown of "
           f"its own), but {'some of them are' if len(rows) > 1 else 'one is'} numerically dependent, {why}; the "
           f"components involved: {', '.join(comps)}.\n"
           f"  equations involved: {'; '.join(texts)}{more_r}\n"
           f"  unknowns they leave undetermined: {', '.join(_unknowns(dae, cols[:SHOWN]))}{more_c}\n"
           f"  typical causes: a source driven by a sensor of its own port (a signal loop with nothing between), "
           f"a transformer or gyrator of modulus zero, an ideal short (R = 0) across an effort source")
    return StartError(msg, "singular", rows, cols, comps)


def _clearly_sound(dae: Any, t: float, y: np.ndarray, yp: np.ndarray) -> bool:
    """Whether ``dae``'s residual and iteration matrix at (t, y, y') are finite and the matrix's LU, at
    the first of :data:`C_VALUES`, is clearly regular (no more to check: what :func:`_singular` finds
    at once for a regular start)."""
    with np.errstate(all="ignore"):
        if not np.isfinite(np.asarray(dae.residual(t, y, yp), dtype=float)).all():
            return False
        A = sp.csr_matrix(dae.jacobian(t, y, yp, C_VALUES[0]))
        if not np.isfinite(A.data).all():
            return False
        A.sum_duplicates()
        return _quick_regular(_equilibrate(A)[0])


def explain_singular_start(dae: Any) -> str | None:
    """Which components make the iteration matrix singular at the very start values (t0, y0, y0'), even where
    it is regular nearby (which :func:`check_start` lets pass, for the solver's initialisation to step off):
    the text of the :class:`StartError`, or None. For the message of a run that failed there."""
    full, _, y, yp = _full(dae, dae.y0, dae.yp0) if getattr(dae, "full", None) is not None else \
        (dae, None, np.asarray(dae.y0, dtype=float), np.asarray(dae.yp0, dtype=float))
    try:
        problem = _singular(full, float(full.t0), y, yp, nearby=False)
    except Exception:  # noqa: BLE001 - an explanation must not turn a failed run into a crash
        return None
    return None if problem is None else str(problem)


def check_start(dae: Any, t: float | None = None, y: np.ndarray | None = None, yp: np.ndarray | None = None) -> None:
    """Raise :class:`StartError` if the compiled ``dae`` (a CompiledDAE or ReducedDAE) cannot start at
    (t, y, y') (default: its t0, y0, y0'): a residual or iteration-matrix entry that is not finite, or an
    iteration matrix that is singular for every step size. See the module docstring."""
    t = float(dae.t0 if t is None else t)
    y = np.asarray(dae.y0 if y is None else y, dtype=float)
    yp = np.asarray(dae.yp0 if yp is None else yp, dtype=float)
    if getattr(dae, "full", None) is not None:
        # a ReducedDAE: its substitutions are exact (y = E z, each pivot nonzero), so its iteration matrix is
        # singular exactly when the full model's is (a Schur complement: det G_full = det P det G_reduced, P
        # the pivots' triangular block), and its values are finite where the full model's are (the pivot
        # rows are linear with finite coefficients, the kept rows' entries reach it through E). A reduced
        # model that passes is passed (its LU is five times smaller than the full model's at the RC
        # ladder); one that does not is diagnosed on the full model, which names every equation involved,
        # also those substituted away
        if _clearly_sound(dae, t, y, yp):
            return
        full, _, y, yp = _full(dae, y, yp)
        dae = full
    if dae.n == 0:
        return
    problem = _not_finite(dae, t, y, yp) or _singular(dae, t, y, yp)
    if problem is not None:
        raise problem


__all__ = ["StartError", "check_start", "explain_singular_start", "C_VALUES", "DENSE_MAX", "RANK_RTOL"]
