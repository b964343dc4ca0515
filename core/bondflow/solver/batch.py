"""Many members of one small model in one solver run: the BDF rules on stacked (M, n) arrays.

A sweep over parameters of a small model (a DC motor: 11 unknowns) spends almost all of a
member's time in per-call overhead: ~300 steps, each some tens of numpy calls and a residual
through Python, for a few hundred floating-point operations of real work. Integrated together,
M members make one block-diagonal system of M n unknowns whose every vector operation is one
numpy call on an (M, n) array, whose residual is one kernel call per component type over all
members' instances, and whose iteration matrix is M dense (n, n) blocks.

The rules are :mod:`bondflow.solver.bdf`'s, unchanged and not copied: :class:`BatchBDF` is
``BDF`` with :class:`BatchVectors` in place of :class:`~bondflow.solver.vectors.ArrayVectors`,
the same ``_v_*`` operations on stacked arrays. The members share one sequence of steps and
orders; every weighted norm the rules ask for (the prediction, each Newton correction, the error
estimates of orders k-2 .. k+1) is the maximum over the members of that member's own weighted
RMS norm, so a step passes the error test and the Newton test only where it passes them for
every member, and the order follows the largest of the members' estimates at each order. Each
member's local errors are therefore within its own tolerances at every step, as in a run of its
own, on steps that are often shorter (those of whichever member needs the smallest at each time).

The linear algebra: the M iteration matrices (M, n, n) are inverted in one call of
:func:`numpy.linalg.inv`, numpy's generalised ufunc that runs LAPACK's ``dgesv`` (an LU with
partial pivoting, then the solve against the identity) for each matrix of the stack in one C
loop; a Newton solve is then one stacked matrix-vector product (:func:`numpy.matmul`). (scipy's
``lu_factor`` also takes a stack, but loops over it in Python: ~4.5 us a member at n = 11, against
~1.7 us for the whole factorisation and inverse here, and 0.05 us for a solve.) A matrix
that LAPACK finds exactly singular makes the factorisation fail as a singular matrix does in a
single run.

What a batched DAE gives (:class:`BatchDAE`): ``M`` members of ``n`` unknowns with one set of
``names``, ``units``, ``kinds`` and ``eq_kinds``; ``residual(t, Y, Yp)`` -> (M, n) and
``iteration_matrices(t, Y, Yp, c)`` -> (M, n, n) (dense); ``subset(idx)``, the same batch with only
the members ``idx``. :class:`bondflow.compile.batch.StackedMembers` makes one from a compiled model
and the members' parameter values. Models with events, stop times or the error filter are not
batched (the members would have to share their event times; the filter needs dF/dy'), nor models
above ``DENSE_MAX_N`` unknowns (their iteration matrices are sparse): :func:`batchable` says why.

:func:`consistent_batch` makes the members' initial values consistent together (index 1: the
stacked Newton iteration of :mod:`bondflow.solver.initial`); :func:`solve_batch` takes the steps,
writes output at the requested times from the shared interpolant, and takes out (and reports) a
member whose trouble stops the common step (it dominates a failing error test or Newton iteration,
its residual is not finite, its matrix singular), the others going on from the last accepted step.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol
from collections.abc import Sequence

import numpy as np

from . import bdf as _bdf
from .bdf import BDF
from .linear import DENSE_MAX_N
from .options import per_variable, seconds
from .threads import single_threaded_blas
from .vectors import HISTORY_ROWS, dominant_entries, interpolation_coefficients

__all__ = ["BatchDAE", "BatchVectors", "BatchBDF", "BatchResults", "batchable", "consistent_batch", "solve_batch"]

#: Newton iterations of the batched consistent initialisation (as bondflow.solver.initial's phase B)
INIT_ITERS = 30
#: ... converged when every member's weighted RMS update is below this (bondflow.solver.initial.UPDATE_TOL)
INIT_TOL = 1e-9


class BatchDAE(Protocol):
    """M members of one DAE with n unknowns each (see the module docstring)."""

    M: int
    n: int
    names: Sequence[str]
    units: Sequence[str]
    kinds: np.ndarray
    eq_kinds: np.ndarray
    t0: float

    def residual(self, t: float, Y: np.ndarray, Yp: np.ndarray) -> np.ndarray: ...

    def iteration_matrices(self, t: float, Y: np.ndarray, Yp: np.ndarray, c: float) -> np.ndarray: ...

    def jacobian_matrices(self, t: float, Y: np.ndarray, Yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def subset(self, idx: np.ndarray) -> BatchDAE: ...


def batchable(dae: Any, t_end: float | None = None) -> str:
    """Why the members of ``dae`` (one compiled model) cannot be batched to ``t_end`` [s], or "" when they can."""
    if int(getattr(dae, "n_events", 0)):
        return "it has event functions (members would have to share their event times)"
    if int(dae.n) > DENSE_MAX_N:
        return f"it has {dae.n} unknowns, above the dense LU's {DENSE_MAX_N}"
    if getattr(dae, "error_filter", False):
        return "its components ask for the filtered error estimate"
    stops = getattr(dae, "stop_times", None)
    if stops is not None and t_end is not None and len(list(stops(dae.t0, t_end))):
        return "it has stop times (corners of piecewise inputs)"
    if not hasattr(dae, "groups") or hasattr(dae, "full"):
        return "it is not a compiled model without elimination (compile(eliminate=False))"
    return ""


class _StackedInverse:
    """The M iteration matrices' inverses, from one :func:`numpy.linalg.inv` call (LAPACK dgesv on each
    matrix of the stack: an LU with partial pivoting and its solve against the identity)."""

    kind = "dense"
    method = "batched"

    def __init__(self) -> None:
        self._inv: np.ndarray | None = None
        #: members whose matrix was singular at the last failed factorisation
        self.singular: list[int] = []

    def factor(self, mats: np.ndarray) -> bool:
        """Factor the stack (M, n, n); False when a matrix is singular or the inverse is not finite."""
        try:
            inv = np.linalg.inv(mats)
        except np.linalg.LinAlgError:
            self.singular = [m for m in range(mats.shape[0]) if _singular(mats[m])]
            return False
        bad = ~np.isfinite(inv).all(axis=(1, 2))
        if bad.any():
            self.singular = np.flatnonzero(bad).tolist()
            return False
        self._inv = inv
        return True

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """x (M, n) with A_m x_m = rhs_m for every member."""
        return np.matmul(self._inv, rhs[:, :, None])[:, :, 0]


def _singular(a: np.ndarray) -> bool:
    try:
        np.linalg.inv(a)
    except np.linalg.LinAlgError:
        return True
    return False


class BatchVectors:
    """The vectors of a BDF stepper for M members as (M, n) arrays (the history as (rows, M, n)), and
    the ``_v_*`` operations of :mod:`bondflow.solver.vectors` on them; every norm is the largest of the
    members' weighted RMS norms (the module docstring says why)."""

    n: int
    names: list[str]
    dae: Any
    rtol: np.ndarray
    atol: np.ndarray
    i2: np.ndarray
    error_filter: bool
    _exclude_i2: bool
    beta: list[float]
    gamma: list[float]

    #: what ``stats["stepper"]`` says
    kind = "batch"
    holds_floats = False

    # --- set-up -------------------------------------------------------------------------
    def _v_setup(self, linear_solver: str) -> None:
        if self.error_filter or getattr(self, "_filter_auto", False):
            raise ValueError("the batched stepper does not filter its error estimate (error_filter=False)")
        M, n = int(self.dae.M), self.n
        self.M = M
        self.lin = _StackedInverse()
        self.phi = np.zeros((HISTORY_ROWS, M, n))
        self.e = np.zeros((M, n))
        self.iw = np.zeros((M, n))
        self._iw_err_cur = self.iw
        self._iw_newton = self.iw
        self._gam = np.zeros(HISTORY_ROWS - 1)
        self._dom: tuple[np.ndarray, np.ndarray] | None = None
        self._dominant_names: list[tuple[str, float]] = []
        #: the member (its row) that dominated the last failure, or None
        self.dominant_member: int | None = None

    def _v_restart(self, y: np.ndarray, yp: np.ndarray) -> float:
        self.y = np.array(y, dtype=float).reshape(self.M, self.n)
        self.yp = np.array(yp, dtype=float).reshape(self.M, self.n)
        self._set_weights(self.y)
        self.phi[:] = 0.0
        self.phi[0] = self.y
        return self._wrms(self.yp, self.iw)

    def _v_set_history(self, rows: np.ndarray) -> None:
        rows = np.asarray(rows, dtype=float)
        self.phi[: len(rows)] = rows.reshape(len(rows), -1, self.n)

    def _v_history(self, k: int) -> np.ndarray:
        return self.phi[: k + 1]

    def _set_weights(self, y: np.ndarray) -> None:
        self.iw = 1.0 / (np.abs(y) * self.rtol + self.atol)
        self._iw_err_cur = self.iw * self._keep if self._masked else self.iw
        self._iw_newton = self.iw

    def _norms(self, v: np.ndarray, iw: np.ndarray) -> np.ndarray:
        """Each member's weighted RMS norm (M,)."""
        w = v * iw
        return np.sqrt(np.einsum("mi,mi->m", w, w) / self.n)

    def _wrms(self, v: np.ndarray, iw: np.ndarray) -> float:
        """The largest of the members' weighted RMS norms (NaN if any is NaN, as the rules expect)."""
        norms = self._norms(v, iw)
        return float(norms.max()) if norms.size else 0.0

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(Y, Y') (M, n) at the last accepted step (not to be modified)."""
        return self.y, self.yp

    # --- what a failure names -----------------------------------------------------------
    @property
    def dominant(self) -> list[tuple[str, float]]:
        """(name, weighted value) of the variables of the member that dominated the last failure
        (``dominant_member``)."""
        if self._dom is not None:
            v, iw = self._dom
            self._dom = None
            norms = self._norms(np.where(np.isfinite(v), v, np.inf), iw)
            m = int(np.argmax(np.where(np.isnan(norms), np.inf, norms)))
            self.dominant_member = m
            self._dominant_names = dominant_entries(self.names, v[m], iw[m])
        return self._dominant_names

    @dominant.setter
    def dominant(self, value: list[tuple[str, float]]) -> None:
        self._dominant_names = value
        self._dom = None

    def limiting(self, count: int = 3) -> list[tuple[str, float]]:
        """(name, weighted value) of the largest corrections of the last accepted step, of the member whose
        error is largest (it holds the step)."""
        iw = self._iw_err_cur
        m = int(np.argmax(self._norms(self.e, iw)))
        self.dominant_member = m
        return dominant_entries(self.names, self.e[m], iw[m], count)

    # --- dense output -------------------------------------------------------------------
    def _v_interpolate(self, ts: np.ndarray, t: float, k: int, psi: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """Y(ts), Y'(ts) (m, M, n)."""
        m = ts.shape[0]
        c, d = interpolation_coefficients(ts - t, np.ones(m), np.zeros(m), k, psi)
        ph = self.phi[: k + 1]
        return np.tensordot(np.column_stack(c), ph, axes=1), np.tensordot(np.column_stack(d), ph, axes=1)

    # --- the operations of a step -------------------------------------------------------
    def _v_first(self, h: float) -> None:
        np.multiply(self.yp, h, out=self.phi[1])

    def _v_new_coefficients(self, k: int) -> None:
        self._gam[: k + 1] = self.gamma[: k + 1]

    def _v_scale(self, lo: int, hi: int) -> None:
        for i in range(lo, hi):
            self.phi[i] *= self.beta[i]

    def _v_unscale(self, lo: int, hi: int) -> None:
        for i in range(lo, hi):
            self.phi[i] /= self.beta[i]

    def _v_i2_weights(self, h: float, relax: bool) -> None:
        i2 = self.i2
        if not self._exclude_i2:
            iw_err = self.iw * self._keep if self._masked else self.iw.copy()
            iw_err[:, i2] = self.iw[:, i2] * abs(h)
            self._iw_err_cur = iw_err
        if relax:
            iw_n = self.iw.copy()
            iw_n[:, i2] *= min(abs(h), 1.0)
            self._iw_newton = iw_n
        else:
            self._iw_newton = self.iw

    def _v_predict(self, k: int) -> float:
        z = self._z = np.empty((3, self.M, self.n))
        ph = self.phi[: k + 1]
        np.sum(ph, axis=0, out=z[0])
        z[1] = np.tensordot(self._gam[: k + 1], ph, axes=1)  # (gamma_0 = 0)
        z[2] = 0.0
        self._zy, self._zyp, self.e = z[0], z[1], z[2]
        return self._wrms(self._zy, self.iw)

    def _v_residual(self, t: float) -> None:
        self._res = np.asarray(self.dae.residual(t, self._zy, self._zyp), dtype=float)

    def _v_not_finite(self) -> list[str]:
        bad = ~np.isfinite(self._res)
        if not bad.any():
            return []
        m = int(np.flatnonzero(bad.any(axis=1))[0])
        self.dominant_member = m
        return [self.names[i] for i in np.flatnonzero(bad[m])[:3]]

    def _v_new_matrix(self, t: float, cj: float) -> bool:
        ok = self.lin.factor(self.dae.iteration_matrices(t, self._zy, self._zyp, cj))
        if not ok and self.lin.singular:
            self.dominant_member = self.lin.singular[0]
        return ok

    def _v_newton(self, scale: float, cj: float) -> float:
        delta = self.lin.solve(self._res)
        if scale != 1.0:
            delta *= scale
        self._delta = delta
        self._zy -= delta
        self._zyp -= cj * delta
        self.e -= delta
        return self._wrms(delta, self._iw_newton)

    def _v_note_correction(self) -> None:
        self._dom = (self._delta.copy(), np.array(self._iw_newton))

    def _v_error_norms(self, k: int) -> tuple[float, float]:
        iw = self._iw_err_cur
        enorm = self._wrms(self.e, iw)
        if k <= 1:
            return enorm, 0.0
        self._d = self.phi[k] + self.e
        return enorm, self._wrms(self._d, iw)

    def _v_error_norm2(self, k: int) -> float:
        self._d += self.phi[k - 1]
        return self._wrms(self._d, self._iw_err_cur)

    def _v_error_norm_up(self, kp1: int) -> float:
        return self._wrms(self.e - self.phi[kp1], self._iw_err_cur)

    def _v_note_error(self) -> None:
        self._dom = (self.e.copy(), np.array(self._iw_err_cur))

    def _v_accept(self, k: int) -> None:
        phi = self.phi
        phi[k + 1] = self.e
        for j in range(k, -1, -1):
            phi[j] += phi[j + 1]
        self.y = self._zy
        self.yp = self._zyp
        self._set_weights(self.y)


class BatchBDF(BatchVectors, BDF):
    """:class:`~bondflow.solver.bdf.BDF` (its rules, contract and counters) for the M members of a
    :class:`BatchDAE`: y, y' are (M, n), ``interpolate`` gives (m, M, n), ``dominant`` and ``limiting``
    name the variables of ``dominant_member``. Always without the error filter."""

    def __init__(self, dae: BatchDAE, t: float, y: np.ndarray, yp: np.ndarray, t_stop: float, **options: Any) -> None:
        options["error_filter"] = False
        options.pop("linear_solver", None)
        super().__init__(dae, t, y, yp, t_stop, linear_solver="dense", **options)


@dataclass
class BatchResults:
    """What :func:`solve_batch` returns: the shared output times ``t`` (k,) [s] and every member's
    ``y`` (k, M, c) there (NaN after a member's end) of the kept variables ``columns`` (c,) (named
    ``names``), ``yp`` the same or (k, M, 0), each member's ``status`` and ``message``
    (a member taken out of the batch says so and ends "failed" where it was taken out; ``ejected``
    lists them), the shared ``stats`` and ``ended`` (k,) the last output index of each member."""

    t: np.ndarray
    y: np.ndarray
    yp: np.ndarray
    names: list[str]
    units: list[str]
    status: list[str]
    message: list[str]
    stats: dict[str, Any]
    ejected: list[int] = field(default_factory=list)
    initial: list[Any] = field(default_factory=list)
    #: the model's index of each kept variable (the last axis of y)
    columns: np.ndarray | None = None

    @property
    def M(self) -> int:
        return self.y.shape[1]

    def rows(self, m: int) -> np.ndarray:
        """The output indices member m reached (bool (k,))."""
        return ~np.isnan(self.y[:, m, 0]) if self.y.shape[2] else np.ones(len(self.t), dtype=bool)


def consistent_batch(dae: BatchDAE, t: float, Y: np.ndarray, Yp: np.ndarray, rtol: np.ndarray, atol: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Consistent values of every member of an index-1 batch at t: the differential y kept, F = 0 solved for
    the differential variables' y' and the algebraic variables' y by Newton's method on the stacked
    (M, n, n) matrices (the index-1 problem of :mod:`bondflow.solver.initial`, IDA's ``IDA_YA_YDP_INIT``).
    Returns (Y, Y', converged (M,) bool); a member that did not converge is for
    :func:`~bondflow.solver.initial.consistent_values` to do alone. Raises ValueError for a batch with
    index-2 variables (the per-member initialisation handles them)."""
    from bondflow.dae import DIFFERENTIAL, INDEX2

    kinds = np.asarray(dae.kinds)
    if (kinds == INDEX2).any():
        raise ValueError("consistent_batch: index-2 variables; initialise member by member")
    Y, Yp = np.array(Y, dtype=float), np.array(Yp, dtype=float)
    diff = kinds == DIFFERENTIAL
    M = Y.shape[0]
    done = np.zeros(M, dtype=bool)
    ok = np.ones(M, dtype=bool)
    for _ in range(INIT_ITERS):
        F = dae.residual(t, Y, Yp)
        jy, jyp = dae.jacobian_matrices(t, Y, Yp)
        J = np.where(diff[None, None, :], jyp, jy)  # d F / d (y' of the differential, y of the others)
        try:
            du = np.linalg.solve(J, F[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            ok[:] = False
            break
        du[done] = 0.0
        Yp[:, diff] -= du[:, diff]
        Y[:, ~diff] -= du[:, ~diff]
        w = du / (np.abs(np.where(diff[None, :], Yp, Y)) * rtol + atol)
        norms = np.sqrt(np.einsum("mi,mi->m", w, w) / max(len(w[0]), 1))
        done |= norms <= INIT_TOL
        if done.all():
            break
    ok &= done & np.isfinite(Y).all(axis=1) & np.isfinite(Yp).all(axis=1)
    return Y, Yp, ok


class _BatchRun:
    """What one :func:`solve_batch` keeps while its stepper runs: the members still running, how each ended,
    the outputs at the times of ``te`` and the counters of the steppers it used."""

    def __init__(self, M: int, te: np.ndarray, cols: np.ndarray, keep_yp: bool):
        self.te, self.cols, self.keep_yp = te, cols, keep_yp
        self.Y = np.full((len(te), M, len(cols)), np.nan)
        self.Yp = np.full((len(te), M, len(cols)), np.nan) if keep_yp else np.zeros((len(te), M, 0))
        self.status, self.message = ["running"] * M, [""] * M
        self.counts = dict.fromkeys(("steps", "failed_steps", "error_test_failures", "convergence_failures", "nre",
                                     "nje", "nlu", "newton_iters"), 0)
        self.active = np.arange(M)
        self.ejected: list[int] = []
        self.j = 0  # the next output time

    def start(self, t0: float, y0: np.ndarray, yp0: np.ndarray) -> None:
        self.j = int(np.searchsorted(self.te, t0, side="right"))
        if self.te[0] == t0:
            self.Y[0] = y0[:, self.cols]
            if self.keep_yp:
                self.Yp[0] = yp0[:, self.cols]

    def next_time(self, t_end: float) -> float:
        return float(self.te[self.j]) if self.j < len(self.te) else t_end

    def end(self, members: Any, status: str, why: str) -> None:
        for m in members:
            self.status[m], self.message[m] = status, why

    def stop_all(self, status: str, why: str) -> None:
        self.end(self.active, status, why)
        self.active = self.active[:0]

    def add(self, stepper: BatchBDF) -> None:
        for key, attr in (("steps", "nst"), ("error_test_failures", "netf"), ("convergence_failures", "ncfn"),
                          ("nre", "nre"), ("nje", "nje"), ("nlu", "nlu"), ("newton_iters", "nni")):
            self.counts[key] += getattr(stepper, attr)

    def eject(self, s: BatchBDF) -> tuple[float, np.ndarray, np.ndarray]:
        """Take out the member that stopped the shared step (all, if the stepper cannot tell which); returns
        where the others go on from."""
        dom = s.dominant or s.limiting()
        who = s.dominant_member
        out = [int(self.active[who])] if who is not None and len(self.active) > 1 else self.active.tolist()
        names = ", ".join(f"{nm} ({w:.3g})" for nm, w in dom)
        self.end(out, "failed", f"at t = {s.t:.10g} with step h = {s.h:.3g} of the batch: {s.message}"
                                + (f"; dominant variables (weighted): {names}" if names else ""))
        self.ejected += out
        keep = np.isin(self.active, out, invert=True)
        self.add(s)
        self.active = self.active[keep]
        return s.t, s.y[keep], s.yp[keep]

    def record(self, s: BatchBDF) -> None:
        """The outputs at the times the last step passed."""
        j0 = self.j
        while self.j < len(self.te) and self.te[self.j] <= s.t:
            self.j += 1
        if self.j > j0:
            yy, yyp = s.interpolate(self.te[j0:self.j])
            self.Y[j0:self.j][:, self.active] = yy[:, :, self.cols]
            if self.keep_yp:
                self.Yp[j0:self.j][:, self.active] = yyp[:, :, self.cols]

    def results(self, dae: BatchDAE, t_end: float, max_order: int, seconds_taken: float,
                initial: list[Any] | None) -> BatchResults:
        self.end([m for m, st in enumerate(self.status) if st == "running"], "success",
                 f"reached t_end = {t_end:.10g}")
        counts = self.counts
        counts["failed_steps"] = counts["error_test_failures"] + counts["convergence_failures"]
        stats = {**counts, "events": 0, "stops": 0, "init_nre": 0, "init_nje": 0, "time_s": seconds_taken,
                 "linear_solver": "dense", "lu": "batched", "stepper": "batch", "batch_size": len(self.status),
                 "jacobian": "analytic", "nre_jacobian": 0, "max_order": max_order, "error_filter": False,
                 "error_filter_from": None}
        names, units = list(dae.names), list(dae.units)
        return BatchResults(self.te, self.Y, self.Yp, [names[i] for i in self.cols], [units[i] for i in self.cols],
                            self.status, self.message, stats, self.ejected,
                            list(initial) if initial is not None else [], self.cols)


def solve_batch(dae: BatchDAE, t_end: float, y0: np.ndarray, yp0: np.ndarray, *, t_eval: Sequence[float],
                rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8, max_order: int = 5,
                max_step: float = math.inf, h0: float | None = None, index2: str = "exclude",
                max_steps: int = 500_000, deadline: float | None = None, initial: list[Any] | None = None,
                keep: np.ndarray | None = None, keep_yp: bool = False) -> BatchResults:
    """Integrate the M members of ``dae`` from ``dae.t0`` to ``t_end`` [s] together.

    ``y0``, ``yp0`` (M, n): *consistent* initial values of each member (e.g. from
    :func:`bondflow.solver.initial.consistent_values` with the member's parameters); ``t_eval``: output
    times (ascending, within [t0, t_end]; a batch always has them); options as :func:`~bondflow.solver.solve`
    (``max_steps`` counts the shared steps); ``deadline``: a ``time.perf_counter()`` value after which the
    members still running end "failed" (a sweep's timeout). Never raises for a failing integration: a member
    that stops the shared step is taken out (its status "failed", its message why and when) and the rest
    go on; KeyboardInterrupt passes through. ``keep``: the indices of the variables whose values are kept
    at the output times (all when None: k M n floats each for y and, with ``keep_yp``, y').
    """
    M, n = int(dae.M), int(dae.n)
    t0, t_end = float(dae.t0), seconds(t_end, "t_end")
    te = np.asarray(t_eval, dtype=float).ravel()
    if not len(te) or te[0] < t0 or te[-1] > t_end or (np.diff(te) < 0).any():
        raise ValueError(f"t_eval must be ascending within [t0, t_end] = [{t0}, {t_end}]")
    rtol_a, atol_a = per_variable(rtol, n, "rtol"), per_variable(atol, n, "atol")
    run = _BatchRun(M, te, np.arange(n) if keep is None else np.asarray(keep, dtype=np.int64), keep_yp)
    clock = time.perf_counter()
    cap = getattr(dae, "max_order", None)
    opts = dict(max_order=min(max_order, cap) if cap else max_order, max_step=max_step, h0=h0, index2=index2)
    s: BatchBDF | None = None
    t_at, y_at, yp_at = t0, np.asarray(y0, dtype=float), np.asarray(yp0, dtype=float)
    run.start(t0, y_at, yp_at)
    with single_threaded_blas(), np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        try:
            while len(run.active):
                if s is None:
                    s = BatchBDF(dae.subset(run.active), t_at, y_at, yp_at, t_end, rtol=rtol_a, atol=atol_a, **opts)
                if s.t >= t_end:
                    break
                steps_left = max_steps - run.counts["steps"] - s.nst
                if steps_left <= 0:
                    run.stop_all("failed", f"too many steps: {max_steps} shared steps of the batch reached at "
                                           f"t = {s.t:.10g}")
                    break
                if s.advance(run.next_time(t_end), steps_left) != _bdf.OK:
                    t_at, y_at, yp_at = run.eject(s)
                    s = None
                    continue
                run.record(s)
                if deadline is not None and time.perf_counter() > deadline and s.t < t_end:
                    run.stop_all("failed", f"timeout: the batch's time ran out at t = {s.t:.10g}")
        except KeyboardInterrupt:
            run.stop_all("interrupted", f"interrupted (KeyboardInterrupt) at t = "
                                        f"{s.t if s is not None else t_at:.10g}")
            raise
        finally:
            if s is not None:
                run.add(s)
    return run.results(dae, t_end, opts["max_order"], time.perf_counter() - clock, initial)
