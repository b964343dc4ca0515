"""The vector operations of the BDF rules (:mod:`bondflow.solver.bdf`) on numpy arrays.

Each ``_v_*`` method is one operation a step makes on vectors of n; the rules call nothing else
that touches y, y', phi, the correction or the weights. They take what they need of the method's
state as arguments (never from the rules' state attributes), so that the stepper specialised to a
system's size (:mod:`bondflow.solver.specialise`), which holds that state in local variables, can
use the same rules. At small n numpy's per-call overhead (about 1 us) dominates, so the
operations keep the number of array calls low: y, y' and the correction are rows of one array
that one subtraction moves by a Newton correction, rows of phi are updated through kept views,
and dot products of small vectors are single BLAS calls.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.sparse as sp

from .linear import DenseIterationMatrix, LinearSolver

#: phi has rows 0 .. MAX_ORDER + 1 (phi_{k+1} holds the correction of the last step)
HISTORY_ROWS = 7
#: Dense output at up to this many times per call computes its coefficients on Python floats (a
#: point at a time is the usual call, from output times or root finding)
INTERPOLATE_FLOATS_MAX = 8
#: At and above this size a dot product is not one BLAS call: a threaded BLAS dot is slow on a
#: loaded machine, einsum runs in this thread
LARGE_N = 2000


def interpolation_coefficients(dt: Any, c: Any, d: Any, k: int, psi: list[float]) -> tuple[list[Any], list[Any]]:
    """DASSL's DDATRP coefficients of phi_0 .. phi_k in y(t) and y'(t) at dt = t - t_n (a float, or an
    array with c = ones and d = zeros of its shape)."""
    cs, ds = [c], [d]
    if k > 0:
        gam = dt / psi[0]
        for j in range(1, k + 1):
            d = d * gam + c / psi[j - 1]
            c = c * gam
            gam = (dt + psi[j - 1]) / psi[j]
            cs.append(c)
            ds.append(d)
    return cs, ds


def filtered_rows(k: int, max_order: int) -> list[int]:
    """The rows of phi that the order selection reads filtered at order k (k-1, k, and k+1 unless k is
    the highest order allowed: the order cannot rise, and each filtered row costs a solve per pass)."""
    return [j for j in (k - 1, k, k + 1) if 1 <= j < HISTORY_ROWS and j <= max_order]


def dominant_entries(names: list[str], v: np.ndarray, iw: np.ndarray, count: int = 3) -> list[tuple[str, float]]:
    """(name, |v_i iw_i|) of the ``count`` largest weighted entries (non-finite ones first)."""
    w = np.abs(np.asarray(v, dtype=float) * np.asarray(iw, dtype=float))
    w[~np.isfinite(w)] = np.inf
    order = np.argsort(-w)[:count]
    return [(names[i], float(w[i])) for i in order if w[i] > 0]


class ArrayVectors:
    """The vectors of a BDF stepper as numpy arrays, and their operations."""

    n: int
    names: list[str]
    dae: Any
    rtol: np.ndarray
    atol: np.ndarray
    i2: np.ndarray
    error_filter: bool
    _exclude_i2: bool
    _masked: bool
    _keep: np.ndarray

    # --- set-up -------------------------------------------------------------------
    def _setup_linear(self, linear_solver: str) -> None:
        """The linear solver and what every stepper keeps beside its vectors."""
        n = self.n
        self.lin = LinearSolver(n, linear_solver)
        self._dense = DenseIterationMatrix(self.dae) if self.lin.kind == "dense" else None
        self._residual = self.dae.residual
        self._small = n < LARGE_N
        #: dF/dy' of the last matrix (for the error filter) and the cj it was made with
        self._jyp: Any = None
        self._matrix_cj = 1.0
        #: (vector, weights) of the last failure whose dominant variables are not named yet
        self._dom: tuple[Any, Any] | None = None
        self._dominant_names: list[tuple[str, float]] = []

    def _v_setup(self, linear_solver: str) -> None:
        """The linear solver and the work arrays, allocated once."""
        self._setup_linear(linear_solver)
        n = self.n
        self.phi = np.zeros((HISTORY_ROWS, n))
        #: the rows of phi as views, so that a row update is one ufunc call
        self._rows = list(self.phi)
        #: phi_j .. phi_0 (reversed views) for the suffix sums of _v_accept: one accumulate over them
        #: is cheaper than a call per row up to n ~ 64, and slower above (it walks column by column)
        self._rev_views = [self.phi[j::-1] for j in range(HISTORY_ROWS)]
        self._accumulate = n <= 64
        self.e = np.zeros(n)
        self.iw = np.zeros(n)
        self._iw_err = np.zeros(n)
        self._iw_err_cur = self.iw
        self._iw_n = np.zeros(n)
        self._iw_newton = self.iw
        self._buf = np.zeros(n)
        self._w = np.zeros(n)
        self._d = np.zeros(n)
        self._tmp3 = np.zeros((3, n))
        #: per order k, the predictor (2, k+1): y = sum_j phi_j (row 0, ones) and y' = sum_j gamma_j
        #: phi_j (row 1, gamma_0 = 0), one matrix product with phi_0..phi_k
        self._cpred = [np.vstack([np.ones(k + 1), np.zeros(k + 1)]) for k in range(HISTORY_ROWS - 1)]
        self._pred_views = [self.phi[:k + 1] for k in range(HISTORY_ROWS - 1)]
        #: 0-d scratch scalars: at small n a ufunc with a 0-d array operand costs less than with a
        #: Python float, which it converts on every call
        self._sc = np.zeros(())
        self._cjs = np.zeros(())

    def _v_restart(self, y: np.ndarray, yp: np.ndarray) -> float:
        """The state (y, y') (n,), its weights and phi_0 = y (phi_j = 0 above); returns ||y'||."""
        self.y = np.array(y, dtype=float)
        self.yp = np.array(yp, dtype=float)
        self._set_weights(self.y)
        self.phi[:] = 0.0
        self.phi[0] = self.y
        return self._wrms(self.yp, self.iw)

    def _v_set_history(self, rows: np.ndarray) -> None:
        """phi_j = rows[j] for j < len(rows)."""
        self.phi[: len(rows)] = rows

    def _v_history(self, k: int) -> np.ndarray:
        """phi_0 .. phi_k, (k + 1, n)."""
        return self.phi[: k + 1]

    def _set_weights(self, y: np.ndarray) -> None:
        """Error weights 1 / (rtol |y| + atol) (n,); those of the error test with the unknowns it leaves
        out (excluded INDEX2 ones, derived ones) at 0."""
        b = np.abs(y, out=self._buf)
        b *= self.rtol
        b += self.atol
        np.reciprocal(b, out=self.iw)
        if self._masked:
            np.multiply(self.iw, self._keep, out=self._iw_err)
            self._iw_err_cur = self._iw_err
        else:
            self._iw_err_cur = self.iw
        self._iw_newton = self.iw

    def _wrms(self, v: np.ndarray, iw: np.ndarray) -> float:
        b = np.multiply(v, iw, out=self._buf)
        return math.sqrt(self._sumsq(b) / self.n)

    def _sumsq(self, b: np.ndarray) -> float:
        return float(b.dot(b)) if self._small else float(np.einsum("i,i->", b, b))

    #: what ``stats["stepper"]`` says; the state is held as numpy arrays
    kind = "numpy"
    holds_floats = False

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(y, y') at the last accepted step: the stepper's own arrays (n,) (not to be modified)."""
        return self.y, self.yp

    # --- what a failure names ---------------------------------------------------------
    @property
    def dominant(self) -> list[tuple[str, float]]:
        """(name, weighted value) of the variables that dominated the last failing Newton correction
        or error estimate (named when first read: a run that recovers never needs them)."""
        if self._dom is not None:
            self._dominant_names = dominant_entries(self.names, *self._dom)
            self._dom = None
        return self._dominant_names

    @dominant.setter
    def dominant(self, value: list[tuple[str, float]]) -> None:
        self._dominant_names = value
        self._dom = None

    def limiting(self, count: int = 3) -> list[tuple[str, float]]:
        """(name, weighted value) of the variables with the largest correction in the last accepted
        step, relative to their error weights (filtered where the error filter is on): those whose local
        error holds the step size."""
        e = getattr(self, "_e_est", None) if self.error_filter else None
        return dominant_entries(self.names, self.e if e is None else e, self._error_weights(), count)

    def _error_weights(self) -> Any:
        return self._iw_err_cur

    # --- dense output -------------------------------------------------------------------
    def _v_interpolate(self, ts: np.ndarray, t: float, k: int, psi: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """y(ts), y'(ts) (m, n) from the history of the last step (at t, order k)."""
        m = ts.shape[0]
        if m <= INTERPOLATE_FLOATS_MAX:
            rows = [interpolation_coefficients(tt - t, 1.0, 0.0, k, psi) for tt in ts.tolist()]
            cs, ds = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        else:
            c, d = interpolation_coefficients(ts - t, np.ones(m), np.zeros(m), k, psi)
            cs, ds = np.column_stack(c), np.column_stack(d)
        ph = self._v_history(k)
        if self.n < LARGE_N:
            return cs @ ph, ds @ ph
        return np.einsum("mj,ji->mi", cs, ph), np.einsum("mj,ji->mi", ds, ph)

    # --- the operations of a step --------------------------------------------------------
    def _v_first(self, h: float) -> None:
        """phi_1 = h y'."""
        np.multiply(self.yp, h, out=self.phi[1])

    def _v_new_coefficients(self, k: int) -> None:
        """The predictor's y' row for order k after new coefficients (gamma)."""
        self._cpred[k][1, 1:] = self.gamma[1:k + 1]  # type: ignore[attr-defined]

    def _v_scale(self, lo: int, hi: int) -> None:
        """phi_i *= beta_i for i in [lo, hi)."""
        rows, sc, beta = self._rows, self._sc, self.beta  # type: ignore[attr-defined]
        for i in range(lo, hi):
            sc[()] = beta[i]
            np.multiply(rows[i], sc, out=rows[i])

    def _v_unscale(self, lo: int, hi: int) -> None:
        """phi_i /= beta_i for i in [lo, hi) (after a failed step)."""
        rows, beta = self._rows, self.beta  # type: ignore[attr-defined]
        for i in range(lo, hi):
            np.divide(rows[i], beta[i], out=rows[i])

    def _v_i2_weights(self, h: float, relax: bool) -> None:
        """This step's error weights (INDEX2 times |h| unless excluded) and Newton weights (INDEX2
        times min(|h|, 1) when ``relax``)."""
        if not self._exclude_i2:
            iw_err = self._iw_err
            iw_err[:] = self.iw
            if self._masked:
                iw_err *= self._keep
            iw_err[self.i2] = self.iw[self.i2] * abs(h)
            self._iw_err_cur = iw_err
        if relax:
            iw_n = self._iw_n
            iw_n[:] = self.iw
            iw_n[self.i2] *= min(abs(h), 1.0)
            self._iw_newton = iw_n
        else:
            self._iw_newton = self.iw

    def _v_predict(self, k: int) -> float:
        """The prediction y = sum_j phi_j, y' = sum_j gamma_j phi_j and the correction e = 0 (rows of
        one array); returns ||y|| in the weights."""
        z = self._z = np.zeros((3, self.n))
        self._zy, self._zyp, self.e = z[0], z[1], z[2]
        if self._small:
            np.dot(self._cpred[k], self._pred_views[k], out=z[:2])
        else:  # (not BLAS: see LARGE_N)
            np.einsum("kj,ji->ki", self._cpred[k], self._pred_views[k], out=z[:2])
        return self._wrms(self._zy, self.iw)

    def _v_residual(self, t: float) -> None:
        self._res = np.asarray(self._residual(t, self._zy, self._zyp), dtype=float)

    def _v_not_finite(self) -> list[str]:
        """The names of up to three equations whose residual is not finite."""
        bad = ~np.isfinite(self._res)
        return [self.names[i] for i in np.flatnonzero(bad)[:3]] if bad.any() else []

    def _v_new_matrix(self, t: float, cj: float) -> bool:
        """dF/dy + cj dF/dy' at the prediction, factored; False when singular."""
        return self._factor_at(t, self._zy, self._zyp, cj)

    def _factor_at(self, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> bool:
        """Make and factor the iteration matrix at (t, y, yp); with the error filter on, keep dF/dy'."""
        self._matrix_cj = cj
        if self.error_filter:
            dense = self._dense
            jy, jyp = dense.jacobians(t, y, yp) if dense is not None else self.dae.jacobians(t, y, yp)
            if dense is not None:
                mat = dense.scatter(jy, jyp, cj)
                # (dF/dy')^T as a C-ordered array: the filter's products are one BLAS call
                self._jyp = np.asarray(jyp.toarray() if sp.issparse(jyp) else jyp, dtype=float).T.copy()
            else:
                mat = sp.csc_matrix(jy + cj * jyp)
                self._jyp = jyp
        else:
            mat = self._dense(t, y, yp, cj) if self._dense is not None else self.dae.jacobian(t, y, yp, cj)
        return self.lin.factor(mat, owned=True)

    def _v_newton(self, scale: float, cj: float) -> float:
        """One Newton correction delta from the last residual (times ``scale``): y -= delta,
        y' -= cj delta, e -= delta; returns its norm in the Newton weights."""
        delta = self.lin.solve(self._res)
        if scale != 1.0:
            sc = self._sc
            sc[()] = scale
            np.multiply(delta, sc, out=delta)
        self._delta = delta
        # (a broadcast assignment and one product are cheaper than a (3, 1) x (n,) broadcast product)
        tmp, cjs = self._tmp3, self._cjs
        tmp[:] = delta
        cjs[()] = cj
        np.multiply(tmp[1], cjs, out=tmp[1])
        self._z -= tmp
        return self._wrms(delta, self._iw_newton)

    def _v_note_correction(self) -> None:
        """The last Newton correction is what a failure names (``dominant``)."""
        self._dom = (self._delta.copy(), self._iw_newton.copy())

    def _v_error_norms(self, k: int) -> tuple[float, float]:
        """||e|| and (k > 1) ||e + phi_k|| in this step's error weights, filtered when the filter is on
        (the estimates of orders k and k - 1 before their constants)."""
        e = self.e
        if self.error_filter:
            e, ephi = self._filtered(e, k)
        else:
            ephi = self._rows
        self._e_est, self._ephi = e, ephi
        w, iw_err = self._w, self._iw_err_cur
        np.multiply(e, iw_err, out=w)
        enorm = math.sqrt(self._sumsq(w) / self.n)
        if k <= 1:
            return enorm, 0.0
        delta = np.add(ephi[k], e, out=self._d)
        np.multiply(delta, iw_err, out=w)
        return enorm, math.sqrt(self._sumsq(w) / self.n)

    def _v_error_norm2(self, k: int) -> float:
        """||e + phi_k + phi_{k-1}|| (after :meth:`_v_error_norms`)."""
        delta, w = self._d, self._w
        delta += self._ephi[k - 1]
        np.multiply(delta, self._iw_err_cur, out=w)
        return math.sqrt(self._sumsq(w) / self.n)

    def _v_error_norm_up(self, kp1: int) -> float:
        """||e - phi_{k+1}|| (the estimate of order k + 1 before its constant)."""
        if self.error_filter:
            delta = np.subtract(self._e_est, self._fphi[kp1], out=self._d)
        else:
            delta = np.subtract(self.e, self._rows[kp1], out=self._d)
        return self._wrms(delta, self._iw_err_cur)

    def _v_note_error(self) -> None:
        """The last error estimate is what a failure names (``dominant``)."""
        self._dom = (np.array(self._e_est), self._iw_err_cur.copy())

    def _v_accept(self, k: int) -> None:
        """The corrected y, y' become the state; phi_{k+1} = e (read at the next step if the order
        rises), then phi_j += phi_{j+1} for j = k .. 0 (suffix sums, in the same order either way);
        new weights."""
        rows = self._rows
        kp1 = k + 1
        rows[kp1][:] = self.e
        if self._accumulate:
            np.add.accumulate(self._rev_views[kp1], axis=0, out=self._rev_views[kp1])
        else:
            for j in range(k, -1, -1):
                np.add(rows[j], rows[j + 1], out=rows[j])
        self.y = self._zy
        self.yp = self._zyp
        self._set_weights(self.y)

    # --- the error filter ------------------------------------------------------------------
    def _filtered(self, e: np.ndarray, k: int) -> tuple[np.ndarray, dict[int, np.ndarray]]:
        """The error estimate filtered by P = (dF/dy + cj dF/dy')^-1 cj dF/dy' (Shampine,
        "Implementation of implicit formulas for the solution of ODEs", SIAM J. Sci. Stat. Comput. 1,
        1980; as in RADAU5, Hairer & Wanner II, IV.8): for y' = lambda y it is e / (1 - h lambda /
        alpha_s), e itself where h |lambda| is small and e / (h |lambda|) for stiff components, which
        the step damps and need not resolve. Returns P e and P phi_j for the j the order selection
        reads (k-1, k, k+1), from one multi-right-hand-side solve with the current LU."""
        js = filtered_rows(k, self.max_order)
        out = self._filter(np.vstack([e[None, :], self.phi[js]]))
        self._fphi = {j: out[1 + i] for i, j in enumerate(js)}
        return np.ascontiguousarray(out[0]), self._fphi

    def _filter(self, v: np.ndarray) -> np.ndarray:
        """P^p v for the rows of v (m, n), p = ``filter_passes``, with the matrix and dF/dy' of the last LU."""
        for _ in range(self.filter_passes):  # type: ignore[attr-defined]
            if self.lin.kind == "dense":
                rhs = (v @ self._jyp) * self._matrix_cj  # (self._jyp holds (dF/dy')^T)
                v = self.lin.solve(rhs.T).T
            else:
                v = np.asarray(self.lin.solve(np.asarray(self._jyp @ v.T, dtype=float) * self._matrix_cj)).T
        return v
