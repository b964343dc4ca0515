"""Pass 5 of the compiler, structure and index: F(t, y, y') = 0 classified from its incidence (the
Jacobian patterns): :func:`classify` on a compiled model, :func:`analyse` on patterns.

1. Structural regularity: a maximum transversal of equations against
   unknowns (y and y' of a variable count as one). A deficient one means the
   system is over- or under-determined somewhere; the Dulmage-Mendelsohn
   reachability sets name those equations and unknowns.
2. Index one: a perfect matching of equations against the highest
   derivatives (y' of differential variables, y of algebraic ones).
3. Otherwise, within the algebraic equations and algebraic variables, the
   Dulmage-Mendelsohn over-determined part gives the *constraints* (to be
   differentiated once) and the under-determined part the *index-2* variables
   (fixed only through differentiated constraints, like a Lagrange
   multiplier). Index two is confirmed by a perfect matching of the system
   with the constraints differentiated once (Pantelides 1988 stops after one
   differentiation); failing that, the index exceeds two: Pryce's Sigma-method
   (:mod:`bondflow.structural_index`) gives it (3 for a position-level constraint
   on a mechanism's positions) and the equations that must be differentiated
   twice, which are reported.

A square system whose highest derivatives match perfectly passes 1 and 2 at
once (that matching is one of the whole incidence), so it is tried first.
Matchings are :mod:`.matching`'s, not scipy's (exponential on chain-like
patterns, scipy issue #26147).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2
from ..structural_index import structural_index
from bondflow.matching import maximum_matching


class StructuralError(ValueError):
    """A structurally singular system or one of index above two; carries equation and variable indices,
    and for index above two the structural ``index`` (Pryce's, :mod:`bondflow.structural_index`) where
    it is known (else None)."""

    def __init__(self, message: str, rows: list[int], cols: list[int], kind: str, index: int | None = None):
        super().__init__(message)
        self.rows, self.cols, self.kind, self.index = rows, cols, kind, index


@dataclass
class Structure:
    kinds: np.ndarray  # (n,) variable classes
    eq_kinds: np.ndarray  # (n,) equation classes
    index: int  # structural differentiation index: 0, 1 or 2


def _graph(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> sp.csr_matrix:
    g = sp.csr_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=shape)
    g.sum_duplicates()
    g.data[:] = 1
    return g


def _match(g: sp.csr_matrix) -> np.ndarray:
    """For each row the matched column, or -1: a maximum matching (:mod:`.matching`; not scipy's, which
    takes exponential time on chain-like patterns, scipy issue #26147)."""
    if g.shape[0] == 0 or g.shape[1] == 0:
        return -np.ones(g.shape[0], dtype=np.int64)
    return maximum_matching(g.indptr, g.indices, g.shape[1])


def _alternating(g: sp.spmatrix, back: np.ndarray, start: np.ndarray) -> tuple[set, set]:
    """Nodes reachable by alternating paths from the unmatched ``start`` nodes of one side.

    ``g`` is CSR with the start side as rows (CSC to start from columns); ``back`` maps a node of the
    other side to its matched node on this side (-1: unmatched). Returns (this side's, the other side's).
    """
    near, far = {int(x) for x in start}, set()
    stack = list(near)
    while stack:
        x = stack.pop()
        for y in g.indices[g.indptr[x]:g.indptr[x + 1]]:
            if y not in far:
                far.add(int(y))
                x2 = back[y]
                if x2 >= 0 and x2 not in near:
                    near.add(int(x2))
                    stack.append(int(x2))
    return near, far


def dulmage_mendelsohn(g: sp.csr_matrix, row_match: np.ndarray) -> tuple[list[int], list[int], list[int], list[int]]:
    """(over rows, over cols, under rows, under cols) of the bipartite graph g.

    Over-determined part: everything reachable by alternating paths from an
    unmatched row; under-determined: from an unmatched column.
    """
    nr, nc = g.shape
    col_match = -np.ones(nc, dtype=np.int64)
    for r, c in enumerate(row_match):
        if c >= 0:
            col_match[c] = r
    over_rows, over_cols = _alternating(g, col_match, np.flatnonzero(row_match < 0))
    under_cols, under_rows = _alternating(g.tocsc(), row_match, np.flatnonzero(col_match < 0))
    return sorted(over_rows), sorted(over_cols), sorted(under_rows), sorted(under_cols)


def analyse(n_eq: int, n_var: int, jy: tuple[np.ndarray, np.ndarray], jyp: tuple[np.ndarray, np.ndarray]) -> Structure:
    """Classify the variables and equations of a DAE from the (row, col) patterns of dF/dy and dF/dy'."""
    ry, cy = jy
    rp, cp = jyp
    n = n_var
    if n_eq == n_var:
        is_diff = np.zeros(n, dtype=bool)
        is_diff[cp] = True
        diff_eq = np.zeros(n, dtype=bool)
        diff_eq[rp] = True
        kinds = np.where(is_diff, DIFFERENTIAL, ALGEBRAIC).astype(np.int8)
        eq_kinds = np.where(diff_eq, DIFFERENTIAL, ALGEBRAIC).astype(np.int8)
        alg_y = ~is_diff[cy]
        g1 = _graph(np.concatenate([rp, ry[alg_y]]), np.concatenate([cp, cy[alg_y]]), (n, n))
        if (_match(g1) >= 0).all():
            # (a perfect matching of the highest derivatives is one of the whole incidence, which holds them)
            return Structure(kinds, eq_kinds, 1 if (~is_diff).any() else 0)
    both = _graph(np.concatenate([ry, rp]), np.concatenate([cy, cp]), (n_eq, n_var))
    m = _match(both)
    if n_eq != n_var or (m < 0).any():
        o_r, o_c, u_r, u_c = dulmage_mendelsohn(both, m)
        raise StructuralError(
            f"structurally singular: {n_eq} equations for {n_var} unknowns", o_r + u_r, o_c + u_c,
            "singular")

    # algebraic subsystem: algebraic equations x algebraic variables
    a_rows = np.flatnonzero(~diff_eq)
    a_cols = np.flatnonzero(~is_diff)
    row_pos = -np.ones(n, dtype=np.int64)
    row_pos[a_rows] = np.arange(len(a_rows))
    col_pos = -np.ones(n, dtype=np.int64)
    col_pos[a_cols] = np.arange(len(a_cols))
    sel = (row_pos[ry] >= 0) & (col_pos[cy] >= 0)
    ga = _graph(row_pos[ry[sel]], col_pos[cy[sel]], (len(a_rows), len(a_cols)))
    ma = _match(ga)
    o_r, o_c, _, u_c = dulmage_mendelsohn(ga, ma)
    constraint_rows = a_rows[o_r]
    block_cols = a_cols[o_c]
    kinds[a_cols[u_c]] = INDEX2
    eq_kinds[constraint_rows] = CONSTRAINT

    # the system with the constraints differentiated once: one column per variable
    # (y' for differential and constraint-block variables, y for the other algebraic ones)
    in_block = np.zeros(n, dtype=bool)
    in_block[block_cols] = True
    is_con = eq_kinds == CONSTRAINT
    unknown_y = ~is_diff & ~in_block
    keep_y = (unknown_y[cy] & ~is_con[ry]) | is_con[ry]
    g2 = _graph(np.concatenate([rp[~is_con[rp]], ry[keep_y]]), np.concatenate([cp[~is_con[rp]], cy[keep_y]]), (n, n))
    m2 = _match(g2)
    if (m2 < 0).any():
        o_r2, _, _, u_c2 = dulmage_mendelsohn(g2, m2)
        bad = sorted(set(o_r2) & set(constraint_rows.tolist())) or o_r2
        # how far above two, and which equations cause it: those that must be differentiated twice or more
        # (a position-level constraint on the positions of a mechanism: index 3)
        sigma = structural_index(n, jy, jyp)
        if sigma is not None and sigma.index > 2:
            twice = sigma.equations_differentiated(sigma.index - 1).tolist()
            raise StructuralError(f"index {sigma.index}: differentiating the constraints once does not fix every "
                                  f"unknown", twice or bad, u_c2, "index", sigma.index)
        raise StructuralError("index above two: differentiating the constraints once does not fix every "
                              "unknown", bad, u_c2, "index")
    return Structure(kinds, eq_kinds, 2)


def classify(dae: Any) -> Any:
    """Pass 5, structure and index: classify the unknowns and equations of an assembled
    :class:`~bondflow.compile.system.CompiledDAE` from its Jacobian patterns (:func:`analyse`) and set its
    ``kinds``, ``eq_kinds`` and ``index``; returns it.

    Raises :class:`StructuralError` for a structurally singular model or one of index above two, its
    message naming the components, equations and unknowns involved."""
    n_eq, n_var = dae.n_eq, dae.n_var
    try:
        st = analyse(n_eq, n_var, *dae.coo_patterns())
    except StructuralError as exc:
        raise explain(exc, dae, n_eq, n_var) from None
    dae.kinds, dae.eq_kinds, dae.index = st.kinds, st.eq_kinds, st.index
    return dae


def explain(exc: StructuralError, dae: Any, n_eq: int, n_var: int) -> StructuralError:
    """``exc`` in the words of the model: the components, equations (by component) and unknowns (by name)
    involved, and what typically causes it."""
    rows = [r for r in exc.rows if r < n_eq]
    cols = [c for c in exc.cols if c < n_var]
    owners = sorted({dae.equation_owner(r).split(" (")[0] for r in rows})
    eqs = [dae.equation_owner(r) for r in rows[:8]]
    var_names = [dae.names[c] for c in cols[:8]]
    if exc.kind == "singular":
        msg = (f"the model is structurally singular ({n_eq} equations, {n_var} unknowns): "
               f"over- or under-determined around {', '.join(owners) or 'nothing identifiable'}.\n"
               f"  equations involved: {'; '.join(eqs)}\n"
               f"  unknowns involved: {', '.join(var_names)}\n"
               f"  typical causes: two effort sources on one 0-junction, two flow sources on one 1-junction, "
               f"or a loop of junctions with no component to set its effort or flow")
    elif exc.index is not None:
        # Pryce's structural index: these equations must be differentiated twice or more, i.e. they
        # constrain positions (or charges, fluxes) that are integrals of the model's other unknowns
        times = "twice" if exc.index == 3 else f"{exc.index - 1} times"
        msg = (f"index {exc.index}: write the constraint at velocity level: the equations of {', '.join(owners)} "
               f"must be differentiated {times} to fix every unknown (Pryce's structural index), and bondflow's "
               f"solver takes index two at most. In the velocity formulation a joint relates the velocities "
               f"of its points, not their positions (docs/own-dae.md, 'The index boundary').\n"
               f"  equations to write at velocity level: {'; '.join(eqs)}\n"
               f"  unknowns they leave undetermined: {', '.join(var_names)}")
    else:
        msg = (f"the model has index above two: the constraints from {', '.join(owners)} do not fix every "
               f"unknown after one differentiation.\n  constraints: {'; '.join(eqs)}\n"
               f"  unknowns left: {', '.join(var_names)}\n"
               f"  a position-level constraint between bodies or storages needs a velocity formulation "
               f"(docs/own-dae.md, 'The index boundary')")
    return StructuralError(msg, rows, cols, exc.kind, exc.index)
