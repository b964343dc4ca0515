"""Modes of a linearised model: eigenvalues, natural frequencies, damping ratios and shapes by name.

The modes of ``E x' = A x`` are the finite eigenvalues lambda of the pencil
(A, E) with their eigenvectors: x(t) = z exp(lambda t). A mode is reported
once per complex-conjugate pair (the member with Im lambda >= 0), with

* natural frequency f_n = |lambda| / (2 pi) [Hz],
* damped frequency f_d = Im lambda / (2 pi) [Hz],
* damping ratio zeta = -Re lambda / |lambda| (1 for a real negative eigenvalue,
  negative for an unstable mode),
* shape: the eigenvector over every unknown of the model, by name, scaled so
  that its largest differential component is 1 (real and positive).

Two ways to get them (``method``):

* ``"dense"``: every eigenvalue of the reduced state space
  (:meth:`DescriptorSystem.state_space`, LAPACK's ``geev`` through
  :func:`scipy.linalg.eig`), then the lowest ``count``;
* ``"sparse"``: the ``count`` eigenvalues nearest to a shift sigma (default 0)
  by shift-invert Arnoldi on the descriptor pencil, never forming a dense matrix:
  ARPACK (:func:`scipy.sparse.linalg.eigs`) on OP = (A - sigma E)^{-1} E, whose
  eigenvalues nu = 1 / (lambda - sigma) are largest for the lambda nearest sigma;
  infinite eigenvalues (the algebraic and index-2 part) map to nu = 0 and never
  come first (Ericsson & Ruhe, Math. Comp. 35, 1980; Saad, *Numerical Methods for
  Large Eigenvalue Problems*, 2011, ch. 8).

``"auto"`` takes the dense way up to :data:`DENSE_MODES_MAX` differential variables.

Zero modes: positions that no equation depends on (a body's x and y, a motor's
angle, a work integral: :func:`~bondflow.analysis.operating.cyclic_positions`)
have an exactly zero eigenvalue each; they are removed exactly before the
eigenvalue problem (their row and column of the pencil: the determinant loses
a factor lambda and nothing else). Other zero eigenvalues (a rigid-body
rotation, the duplicated node coordinates of beam elements in the velocity
formulation) are numerically near zero; modes with f_n below ``zero_hz``
are counted in ``n_zero`` and not reported among the ``count`` lowest.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..dae import DIFFERENTIAL
from .linearize import DescriptorSystem, LinearizationError, StateSpaceSystem, linearize
from .operating import OperatingPoint, cyclic_positions

#: up to this many differential variables ``method="auto"`` computes every eigenvalue densely
DENSE_MODES_MAX = 1500
#: modes below this natural frequency [Hz] count as zero modes (rigid-body motions, integrators,
#: duplicated positions), unless ``zero_hz`` says otherwise
ZERO_HZ = 1e-6
#: ARPACK's relative tolerance on the Ritz values nu of the shift-invert operator: a mode k times above the
#: lowest is then good to about ARPACK_TOL k^2 (10 times above: 1e-12); 1e-12 left the 4th mode of the
#: locked cantilever 3e-8 off and varying with the start vector, 0 (machine precision) took 3.3 times longer
#: on the RC ladder of N = 10,000
ARPACK_TOL = 1e-14
#: the dense way's rank decisions for the zero modes: singular values of the balanced A below this
#: fraction of the largest are zero (:func:`zero_multiplicity`)
NULL_REL = 1e-10
#: the sparse way counts modes below this fraction of the largest it found as zero modes
SPARSE_ZERO_REL = 1e-6


@dataclass
class Modes:
    """The lowest modes of a linearised model, ordered by natural frequency.

    ``eigenvalues`` complex (k,) [1/s] (Im >= 0: one per conjugate pair); ``frequency_hz`` (k,) natural
    frequencies |lambda| / 2 pi [Hz]; ``damped_hz`` (k,) Im lambda / 2 pi [Hz]; ``damping`` (k,) ratios
    -Re lambda / |lambda|; ``shapes`` complex (k, n) over ``names`` (n,) with ``units``; ``n_zero``: zero
    modes left out (eigenvalues, counted with multiplicity, of which ``n_cyclic`` are exact: positions
    nothing depends on; the sparse way counts those it met near its shift, at most the true number: a
    Krylov method finds the copies of a many-fold eigenvalue one by one, and stops when it has the
    modes asked for); ``method`` "dense" or "sparse"; ``point`` where the model was linearised.
    """

    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    damped_hz: np.ndarray
    damping: np.ndarray
    shapes: np.ndarray
    names: list[str]
    units: list[str]
    n_zero: int
    n_cyclic: int
    method: str
    point: OperatingPoint | None = None
    kinds: np.ndarray | None = field(default=None, repr=False)
    #: the full compiled model the modes are of (for drawing shapes: :mod:`.shapes`)
    dae: Any = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.eigenvalues)

    def shape(self, mode: int, names: Sequence[str] | None = None) -> dict[str, complex]:
        """Mode ``mode`` (0 = lowest) as name -> complex amplitude, for ``names`` (default: the differential
        variables)."""
        if not 0 <= mode < len(self):
            raise IndexError(f"mode {mode}: there are {len(self)} modes (0 .. {len(self) - 1})")
        if names is None:
            idx = np.flatnonzero(np.asarray(self.kinds) == DIFFERENTIAL) if self.kinds is not None \
                else np.arange(len(self.names))
        else:
            pos = {n: i for i, n in enumerate(self.names)}
            missing = [n for n in names if n not in pos]
            if missing:
                raise KeyError(f"mode shape: no variable {missing[0]!r} among the model's unknowns")
            idx = [pos[n] for n in names]
        return {self.names[i]: complex(self.shapes[mode, i]) for i in idx}

    def table(self) -> str:
        """A text table: mode, eigenvalue, natural and damped frequency, damping ratio, largest components."""
        rows = [f"{'mode':>4}  {'eigenvalue [1/s]':>27}  {'f_n [Hz]':>11}  {'f_d [Hz]':>11}  {'zeta':>8}  "
                f"largest components"]
        diff = np.flatnonzero(np.asarray(self.kinds) == DIFFERENTIAL) if self.kinds is not None \
            else np.arange(len(self.names))
        for k, lam in enumerate(self.eigenvalues):
            amp = np.abs(self.shapes[k, diff])
            top = diff[np.argsort(-amp)[:3]]
            comps = ", ".join(f"{self.names[i]} {abs(self.shapes[k, i]):.2g}" for i in top)
            rows.append(f"{k + 1:>4}  {lam.real:>12.6g} {lam.imag:+13.6g}j  {self.frequency_hz[k]:>11.6g}  "
                        f"{self.damped_hz[k]:>11.6g}  {_tidy(self.damping[k]):>8.4f}  {comps}")
        return "\n".join(rows)

    def __repr__(self) -> str:
        return (f"Modes({len(self)} modes, f_n = {np.array2string(self.frequency_hz, precision=5)} Hz, "
                f"{self.n_zero} zero modes left out, {self.method})")


def _tidy(x: float, tol: float = 1e-9) -> float:
    """x, or 0.0 where it is roundoff (a damping ratio of 1e-12 of an undamped mode; no '-0.0000')."""
    return 0.0 if abs(x) < tol else float(x)


def modes(model: Any, count: int = 6, at: Any = "initial", *, method: str = "auto", zero_hz: float = ZERO_HZ,
          sigma: float | None = None, **point_options: Any) -> Modes:
    """The ``count`` lowest modes (by natural frequency) of a model linearised at ``at``.

    ``model``: a compiled DAE or a Scene (linearised with :func:`~bondflow.analysis.linearize.linearize`
    at ``at``: "initial", "steady", a time [s] or an OperatingPoint), or a :class:`DescriptorSystem` /
    :class:`StateSpaceSystem` already made. ``method``: "auto", "dense" or "sparse" (module docstring);
    ``zero_hz`` [Hz]: modes below it count as zero modes (0 keeps every mode); ``sigma`` [1/s]: the shift
    of the sparse way (default 0, or just below zero where the model has zero modes).
    """
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    if isinstance(model, StateSpaceSystem):
        ss, ds = model, model.descriptor
    else:
        ds = model if isinstance(model, DescriptorSystem) else linearize(model, at=at, **point_options)
        ss = None
    if method == "auto":
        n_diff = int((np.asarray(ds.kinds) == DIFFERENTIAL).sum()) if ds is not None else len(ss.states)
        method = "dense" if ss is not None or n_diff <= DENSE_MODES_MAX else "sparse"
    if method == "dense":
        ss = ss or ds.state_space()
        lam, vec, n_cyc, n_null = _dense_modes(ss, zero_hz > 0)
        zero = _smallest(lam, n_null)
        names = ds.states if ds is not None else ss.states
        shapes = ss.full_x @ vec if ds is not None else vec
        units = ds.state_units if ds is not None else ss.state_units
        kinds = ds.kinds if ds is not None else np.zeros(len(ss.states), dtype=np.int8)
    else:
        if ds is None:
            raise LinearizationError("the sparse way needs the descriptor system (pass the model or its "
                                     "DescriptorSystem)")
        lam, shapes, n_cyc, zero = _sparse_modes(ds, count, zero_hz, sigma)
        names, units, kinds = ds.states, ds.state_units, ds.kinds
    out = _select(lam, shapes, names, units, kinds, count, zero_hz, n_cyc, method,
                  ds.point if ds is not None else None, zero)
    out.dae = ds.dae if ds is not None else None
    return out


def _smallest(lam: np.ndarray, k: int) -> np.ndarray:
    """A mask of the k eigenvalues of least magnitude."""
    mask = np.zeros(len(lam), dtype=bool)
    if k > 0:
        mask[np.argsort(np.abs(lam), kind="stable")[:k]] = True
    return mask


def zero_multiplicity(A: np.ndarray, rel: float = NULL_REL) -> int:
    """The algebraic multiplicity of the eigenvalue 0 of a dense A (k, k): the dimension of its generalized
    null space, grown chain by chain (null(A), then the x with A x in it, ...), each null space from the
    SVD of the balanced matrix (scipy.linalg.matrix_balance: a similarity, so the multiplicity is the
    same; it brings the stiffness and kinematic rows of a mechanical model to comparable size), singular
    values below ``rel`` times the largest counting as zero.

    A Jordan block of zero eigenvalues (a free body's rotation: its angle and speed) has eigenvalues that
    LAPACK computes as about sqrt(eps) ||A|| (7e-5 rad/s for the free rotating beam), too large for any
    threshold on eigenvalues; its rank deficiency is sharp (5e-17 of the largest singular value there,
    against 8e-6 for the smallest nonzero one after balancing)."""
    k = A.shape[0]
    if k == 0:
        return 0
    Ab, _ = sla.matrix_balance(A, permute=False)
    smax = sla.svdvals(Ab)[0]
    if smax == 0:
        return k
    Z = np.zeros((k, 0))
    while Z.shape[1] < k:
        M = Ab - Z @ (Z.T @ Ab) if Z.shape[1] else Ab
        _, S, Vt = sla.svd(M)
        N = Vt[int(np.sum(S > rel * smax)):].T
        if N.shape[1] <= Z.shape[1]:
            break
        Z = N
    return Z.shape[1]


def _dense_modes(ss: StateSpaceSystem, find_zeros: bool = True) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Every eigenvalue of the state space's A and its eigenvectors over the states, the cyclic states
    deflated exactly (their columns of A are zero); and the multiplicity of 0 among the rest
    (:func:`zero_multiplicity`; 0 when not ``find_zeros``)."""
    A = ss.A
    k = A.shape[0]
    cyc = np.asarray(ss.cyclic, dtype=np.int64)
    keep = np.setdiff1d(np.arange(k), cyc)
    if len(keep) == 0:
        return np.zeros(0, dtype=complex), np.zeros((k, 0), dtype=complex), len(cyc), 0
    Ak = A[np.ix_(keep, keep)]
    lam, v = sla.eig(Ak)
    n_null = zero_multiplicity(Ak) if find_zeros else 0
    vec = np.zeros((k, len(lam)), dtype=complex)
    vec[keep] = v
    if len(cyc):
        # the cyclic states follow: lambda x_c = A[c, keep] v
        with np.errstate(divide="ignore", invalid="ignore"):
            vec[cyc] = np.where(lam != 0, (A[np.ix_(cyc, keep)] @ v) / np.where(lam != 0, lam, 1.0), 0.0)
    return lam, vec, len(cyc), n_null


def _deflated_pencil(ds: DescriptorSystem) -> tuple[Any, ...]:
    """(A', E', kept columns, kept rows, cyclic columns, their rows): the pencil without the cyclic positions and the
    equation that integrates each (its only derivative entry), which removes one zero eigenvalue each."""
    A, E = sp.csc_matrix(ds.A), sp.csc_matrix(ds.E)
    n = A.shape[0]
    cand = cyclic_positions(ds, A)
    Ecsr_rows = sp.csr_matrix(E)
    cyc, rows = [], []
    taken = set()
    for c in cand:
        col = E[:, c]
        if col.nnz != 1:
            continue
        r = int(col.indices[0])
        if r in taken or Ecsr_rows[r].nnz != 1:
            continue  # (the row must hold no other derivative, so that removing it removes only lambda)
        taken.add(r)
        cyc.append(int(c))
        rows.append(r)
    keep_c = np.setdiff1d(np.arange(n), cyc)
    keep_r = np.setdiff1d(np.arange(n), rows)
    return (A[keep_r][:, keep_c].tocsc(), E[keep_r][:, keep_c].tocsc(), keep_c, keep_r,
            np.array(cyc, dtype=np.int64), np.array(rows, dtype=np.int64))


def _factor(A: sp.csc_matrix, E: sp.csc_matrix, s: float) -> Any:
    """SuperLU of A - s E, or None where it fails or its backward error is not small (near a zero
    eigenvalue the matrix is nearly singular by the choice of the shift: the forward error of a solve may
    be large, the backward error of a sound LU is not)."""
    M = (A - s * E).tocsc()
    try:
        f = spla.splu(M)
    except RuntimeError:
        return None
    b = np.random.default_rng(0).standard_normal(M.shape[0])
    x = f.solve(b)
    if not np.all(np.isfinite(x)):
        return None
    back = np.linalg.norm(M @ x - b, np.inf) / (spla.norm(M, np.inf) * np.linalg.norm(x, np.inf)
                                                + np.linalg.norm(b, np.inf))
    return f if back <= 1e-12 else None


def _zero_mask(lam: np.ndarray, zero_hz: float) -> np.ndarray:
    # zero modes: below zero_hz, or a millionth of the largest found (a defective zero, a free body's
    # rotation, comes out near sqrt(eps) times the pencil's scale; the dense way counts them exactly)
    if zero_hz <= 0:
        return np.zeros(len(lam), dtype=bool)
    return np.abs(lam) < max(2 * np.pi * zero_hz, SPARSE_ZERO_REL * np.abs(lam).max(initial=0.0))


def _arnoldi(A: sp.csc_matrix, E: sp.csc_matrix, lu: Any, sig: float, count: int, zero_hz: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of the pencil nearest sig, by ARPACK on (A - sig E)^{-1} E, until ``count`` nonzero
    modes (one per conjugate pair) are among them or the whole space is."""
    m = A.shape[0]
    op = spla.LinearOperator((m, m), matvec=lambda v: lu.solve(np.asarray(E @ v, dtype=float)) if not np.iscomplexobj(v)
                             else lu.solve(np.real(E @ v)) + 1j * lu.solve(np.imag(E @ v)), dtype=float)
    nev = min(m - 2, 2 * count + 4)
    # a fixed start (ARPACK's default is random): the same modes to the last digits on every call
    v0 = np.random.default_rng(12345).standard_normal(m)
    while True:
        nu, v = spla.eigs(op, k=nev, which="LM", tol=ARPACK_TOL, maxiter=max(1000, 20 * m), v0=v0)
        # nu ~ 0 are the infinite eigenvalues (the algebraic and index-2 part; a defective nu = 0 of an
        # index-2 block is computed as ~sqrt(eps) ||OP||): none is a mode
        ok = np.abs(nu) > 1e-8 * np.abs(nu).max(initial=0.0)
        lam = sig + 1.0 / nu[ok]
        v = v[:, ok]
        reps = np.sum(~_zero_mask(lam, zero_hz) & (lam.imag >= -1e-9 * np.abs(lam)))
        if reps >= count + 1 or nev >= m - 2:
            return lam, v
        nev = min(m - 2, 2 * nev)


def _sparse_modes(ds: DescriptorSystem, count: int, zero_hz: float, sigma: float | None
                  ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Eigenvalues nearest sigma of the deflated pencil by shift-invert ARPACK, with full eigenvectors;
    the number of cyclic positions deflated, and which eigenvalues are zero modes."""
    A, E, keep_c, keep_r, cyc, rows = _deflated_pencil(ds)
    n = ds.n
    tries = [sigma] if sigma is not None else [0.0, -2 * np.pi * max(zero_hz, 1e-9) * 10.0]
    lu, sig = None, None
    for s in tries:
        lu = _factor(A, E, s)
        if lu is not None:
            sig = s
            break
    if lu is None:
        raise LinearizationError(f"modes: A - sigma E is singular at every shift tried ({tries}); give another sigma")
    lam, v = _arnoldi(A, E, lu, sig, count, zero_hz)
    if sigma is None and sig != 0.0:
        # A is singular: the model has zero modes, and a shift just below zero makes the shift-invert
        # operator far from normal where they are defective (a free body's rotation), which spoils the
        # other Ritz values (1e-3 on the free rotating beam's 7th mode). Again with the shift halfway to
        # the lowest nonzero mode found: the zero modes are still nearest, but no longer dominate.
        nonzero = np.abs(lam[~_zero_mask(lam, zero_hz)])
        if len(nonzero):
            s2 = -0.5 * float(nonzero.min())
            lu2 = _factor(A, E, s2)
            if lu2 is not None:
                lam, v = _arnoldi(A, E, lu2, s2, count, zero_hz)
    zero = _zero_mask(lam, zero_hz)
    # the modes to report, refined by inverse iteration and the two-sided Rayleigh quotient
    cand = np.flatnonzero(~zero & (lam.imag >= -1e-9 * np.abs(lam)))
    cand = cand[np.argsort(np.abs(lam[cand]), kind="stable")][:count]
    for i in cand:
        lam[i], v[:, i] = _refine(A, E, lam[i], v[:, i])
    vec = np.zeros((n, len(lam)), dtype=complex)
    vec[keep_c] = v
    if len(cyc):
        # row r of the pencil holds the cyclic column c only through -lambda E[r, c] x_c
        Afull, Efull = sp.csr_matrix(ds.A), sp.csr_matrix(ds.E)
        for c, r in zip(cyc, rows):
            other = Afull[r][:, keep_c] @ v  # A[r, :] x without x_c (A's column c is empty)
            e_rc = Efull[r, c]
            vec[c] = np.where(lam != 0, other / np.where(lam != 0, lam * e_rc, 1.0), 0.0)
    return lam, vec, len(cyc), zero


def _refine(A: sp.csc_matrix, E: sp.csc_matrix, lam: complex, x: np.ndarray, iters: int = 3
            ) -> tuple[complex, np.ndarray]:
    """(lambda, x) improved by inverse iteration with the fixed shift lambda, on the right and the left,
    and the two-sided Rayleigh quotient y^H A x / y^H E x (Parlett, *The Symmetric Eigenvalue Problem*,
    ch. 4; Saad 2011, ch. 4): one LU, ``iters`` solves a side. Unchanged where the shifted matrix cannot
    be factored or the iteration leaves for another eigenvalue."""
    real = abs(lam.imag) <= 1e-12 * abs(lam)
    shift = lam.real if real else lam
    M = (A - shift * E).tocsc()
    try:
        lu = spla.splu(M if real else M.astype(complex))
    except RuntimeError:
        return lam, x  # (the shift is an eigenvalue to the last bit: nothing to improve)

    def solve(b: np.ndarray, trans: str) -> np.ndarray:
        if real and np.iscomplexobj(b):
            return lu.solve(np.ascontiguousarray(b.real), trans=trans) + \
                1j * lu.solve(np.ascontiguousarray(b.imag), trans=trans)
        return lu.solve(b, trans=trans)

    xr = np.asarray(x, dtype=complex)
    y = np.conj(E @ xr)
    new = lam
    for _ in range(iters):
        xr = solve(E @ xr, "N")
        # the left side: (A - shift E)^H y = E^H-ish start; for real factors "T" on conjugated data
        y = np.conj(solve(np.conj(E.T @ y), "T")) if real else solve(E.conj().T @ y, "H")
        if not (np.all(np.isfinite(xr)) and np.all(np.isfinite(y))):
            return lam, x
        xr = xr / np.linalg.norm(xr)
        y = y / np.linalg.norm(y)
        den = np.vdot(y, E @ xr)
        if den == 0:
            return lam, x
        new = np.vdot(y, A @ xr) / den
    if not np.isfinite(new) or abs(new - lam) > 0.05 * abs(lam):
        return lam, x  # (inverse iteration went to another eigenvalue: keep ARPACK's)
    return complex(new), xr


def _select(lam: np.ndarray, vec: np.ndarray, names: list[str], units: list[str], kinds: Any, count: int,
            zero_hz: float, n_cyc: int, method: str, point: Any, zero: np.ndarray | None = None) -> Modes:
    lam = np.asarray(lam, dtype=complex)
    finite = np.isfinite(lam)
    lam, vec = lam[finite], vec[:, finite]
    mag = np.abs(lam)
    zero = (mag < 2 * np.pi * zero_hz) | (np.zeros(len(lam), dtype=bool) if zero is None else zero[finite])
    n_zero = int(zero.sum()) + n_cyc
    # one of each conjugate pair (Im >= 0); eigenvalues within 1e-9 of the real axis are real
    keep = (~zero) & (lam.imag >= -1e-9 * mag)
    lam, vec, mag = lam[keep], vec[:, keep], mag[keep]
    lam = np.where(np.abs(lam.imag) <= 1e-9 * mag, lam.real + 0j, lam)
    chosen = np.argsort(mag, kind="stable")[:count]
    lam = lam[chosen]
    shapes = vec[:, chosen].T.copy()
    diff = np.flatnonzero(np.asarray(kinds) == DIFFERENTIAL)
    diff = diff if len(diff) else np.arange(shapes.shape[1])
    for k in range(len(lam)):
        s = shapes[k]
        j = diff[np.argmax(np.abs(s[diff]))] if len(diff) else 0
        if abs(s[j]) > 0:
            shapes[k] = s / s[j]
    mag = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(mag > 0, -lam.real / mag, 0.0)
    return Modes(eigenvalues=lam, frequency_hz=mag / (2 * np.pi), damped_hz=lam.imag / (2 * np.pi), damping=zeta,
                 shapes=shapes, names=list(names), units=list(units), n_zero=n_zero, n_cyclic=n_cyc,
                 method=method, point=point, kinds=np.asarray(kinds))
