"""Variable-coefficient BDF integrator for F(t, y, y') = 0 of index <= 2.

The method is DASSL's (Brenan, Campbell & Petzold, *Numerical Solution of
Initial-Value Problems in DAEs*, SIAM 1996, ch. 5): the solution history is
kept as modified divided differences phi_j(n), the BDF coefficients are
recomputed from the actual step history (the *variable-coefficient* form, not
the fixed-leading-coefficient form of Jackson & Sacks-Davis 1980), orders 1-5,
and the corrector is a modified Newton iteration with a reused iteration
matrix dF/dy + cj dF/dy'.

This module does one step at a time; :func:`bondflow.solver.solve` drives it
(output, events, re-initialisation, results).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgetrs as _getrs
import scipy.sparse as sp

from bondflow.dae import DAE, INDEX2

from .linear import DenseIterationMatrix, LinearSolver
from .stepping import COEFFICIENTS, expand

# --- constants of the method --------------------------------------------------
#: Highest BDF order (BDF6 and above are not zero-stable; BCP 1996 sec. 5.1).
MAX_ORDER = 5
#: Newton iterations per corrector solve (DASSL ``MAXIT``).
MAX_NEWTON = 4
#: Newton convergence test S * ||delta|| <= NEWTON_TOL (DASSL, 0.33).
NEWTON_TOL = 0.33
#: Newton rate above which the iteration is declared divergent (DASSL, 0.9).
MAX_RATE = 0.9
#: With a matrix from an earlier step, a Newton rate above this is taken as a sign that the matrix no
#: longer fits the Jacobian (bondflow): the step is redone with a fresh one. A rate estimated from
#: the whole correction can be low while one weakly held component barely contracts: in a Shockley
#: bridge with floating nodes, accepted steps at rates 0.74-0.85 left node b 1e4 error weights off
#: its solution (diode-current residuals of 2e-9 A), and the fresh matrix of a later step then
#: failed the error test down to steps of 2.4e-11 s.
STALE_MAX_RATE = 0.5
#: With a matrix made at the current point, Newton corrections that stop shrinking while both are at
#: most this (in the error weights: 1/33 of the 0.33 convergence bound) are roundoff, and the iteration
#: is converged (bondflow; DASSL and IDA declare divergence).
ROUNDOFF_NEWTON = 0.01
#: Reference convergence rate that sets the cj-ratio window for reusing the
#: iteration matrix: refactor when cj/cjold leaves [(1-x)/(1+x), (1+x)/(1-x)]
#: = [0.6, 1.667] (DASSL ``XRATE`` = 0.25).
XRATE = 0.25
#: Convergence failures with a current matrix allowed per step (DASSL, 10).
MAX_CONV_FAILS = 10
#: Singular iteration matrices allowed per step (DASSL, 3).
MAX_SINGULAR = 3
#: Step reduction after a convergence failure (DASSL, 0.25).
CONV_FAIL_FACTOR = 0.25
#: Error-test failure step factor bounds (DASSL: r in [0.25, 0.9], safety 0.9).
ETF_MIN, ETF_MAX, ETF_SAFETY = 0.25, 0.9, 0.9
#: Step growth after success: double if r >= 2, keep if 1 < r < 2, else shrink
#: to r in [0.5, 0.9] (DASSL).
GROW_MAX, SHRINK_MIN, SHRINK_MAX = 2.0, 0.5, 0.9
#: After a Newton failure dominated by an index-2 variable, weigh index-2
#: variables by h in the Newton convergence test for this many steps
#: (bondflow; after the h-scaling of their error, Hairer & Wanner II,
#: VII.3). At tiny steps their corrections carry roundoff ~ uround / h^2
#: (the iteration matrix's condition) and can never meet the unscaled test;
#: elsewhere the unscaled test is kept, since a loose multiplier makes the
#: error estimates of the differential variables noisy.
NEWTON_I2_SCALE = True
I2_RELAX_STEPS = 20
UROUND = float(np.finfo(float).eps)
#: Dense output at up to this many times per call computes its coefficients on Python floats
#: (bondflow: a point at a time is the usual call, from output times or root finding)
INTERPOLATE_FLOATS_MAX = 8
#: ``error_filter="auto"``: the filter is switched on for the rest of the run once the moving share of
#: accepted steps that failed their error test first (weight AUTO_FILTER_GAIN for the newest step: a
#: window of about ten steps) exceeds AUTO_FILTER_RATE after AUTO_FILTER_AFTER steps (bondflow). That
#: is the cycle in which an accepted step with a small error estimate grows, the grown step's estimate,
#: led by a stiff component, is tens of times larger than the step's order predicts, it fails, and the
#: step shrinks again: with h never constant the order cannot rise either (the transistor amplifier
#: at rtol 1e-10: 213,367 steps and 400,363 LUs unfiltered, 10,612 steps filtered). The filter damps
#: exactly those components' estimates.
AUTO_FILTER_GAIN = 0.1
AUTO_FILTER_RATE = 0.5
#: (not during the first steps, whose failures are the search for a first step size; the slider crank's
#: start at rtol 1e-9 fails one step in two for over 50 steps)
AUTO_FILTER_AFTER = 100
#: the cj-ratio window of XRATE
_CJ_LO = (1.0 - XRATE) / (1.0 + XRATE)
_CJ_HI = 1.0 / _CJ_LO
#: alpha_s = -sum_{i=1..k} 1/i, the fixed-leading-coefficient part of cj (BCP 1996 sec. 5.2)
_ALPHAS = [-sum(1.0 / i for i in range(1, k + 1)) for k in range(MAX_ORDER + 1)]

# step() return codes
OK = 0
FAIL_ERROR_TEST = 1   # step size too small after error-test failures
FAIL_CONVERGENCE = 2  # repeated Newton convergence failures
FAIL_SINGULAR = 3     # singular iteration matrix, repeatedly
FAIL_HMIN = 4         # step size underflow


def _sumsq(b: np.ndarray) -> float:
    """b . b; at large n not by a threaded BLAS dot, which is slow on a loaded 2-core machine (as in _wrms)."""
    return float(b.dot(b)) if len(b) < 2000 else float(np.einsum("i,i->", b, b))


def _interpolation_coefficients(dt: Any, c: Any, d: Any, k: int, psi: list[float]) -> tuple[list[Any], list[Any]]:
    """DASSL's DDATRP coefficients of phi_0 .. phi_k in y(t) and y'(t), at dt = t - t_n (a float, or an
    array with c = ones, d = zeros of its shape)."""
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


def per_variable(v: float | np.ndarray, n: int) -> np.ndarray:
    """A tolerance, a scalar or (n,), as a fresh array (n,) (np.broadcast_to costs ~5 us)."""
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return np.full(n, float(a))
    return a.copy() if a.shape == (n,) else np.broadcast_to(a, (n,)).copy()


class BDF:
    """One-step-at-a-time variable-coefficient BDF for a :class:`bondflow.dae.DAE`.

    Contract:

    1. ``BDF(dae, t, y, yp, t_stop, ...)`` takes *consistent* values y, yp
       (n,) at t (see :mod:`bondflow.solver.initial`) and never steps past
       ``t_stop``.
    2. ``step()`` attempts steps until one is accepted or the step is given
       up; it returns ``OK`` or a ``FAIL_*`` code. On ``OK``, ``t``, ``y``,
       ``yp`` hold the new point, ``h_used``/``k_used`` the step and order just
       used; ``h``/``k`` are the proposals for the next step. On failure the
       state is the last accepted point, ``message`` says why and
       ``dominant`` lists (name, weighted value) of the variables that
       dominate the failing error estimate or Newton correction.
    3. ``interpolate(ts)`` evaluates the interpolating polynomial of the last
       step (dense output) at times ts (m,) in [t - h_used, t]: (y (m, n),
       yp (m, n)).
    4. ``restart(t, y, yp, h)`` drops the history (after an event) and starts
       again at order 1.
    5. Error control: weighted RMS norm with weights rtol*|y| + atol
       (updated after every step); INDEX2 variables excluded from the local
       error test (``index2="exclude"``; the Newton test still includes
       them) or their error multiplied by h (``index2="scale"``). After a
       Newton failure dominated by an INDEX2 variable, the Newton test
       weighs INDEX2 variables by h for ``I2_RELAX_STEPS`` steps.
    6. Iteration matrix reuse (DASSL): a new dF/dy + cj dF/dy' and LU when
       cj/cjold leaves [0.6, 1.667] and after any convergence failure (with
       a matrix from an earlier step or made for another cj the step is
       first retried with a fresh one, as it is when a matrix from an
       earlier step converges at a rate above ``STALE_MAX_RATE``); a Newton
       step with a matrix made for another cj is scaled by 2/(1 + cj/cjold).
    7. Counters: ``nst`` steps, ``netf`` error-test failures, ``ncfn``
       convergence failures (singular matrices included), ``nre`` residual
       evaluations, ``nje`` Jacobian (iteration matrix) evaluations, ``nlu``
       LU factorisations, ``nni`` Newton iterations.
    8. Diagnostics: ``set_history`` starts from exact past values at a
       constant step and ``fixed_step = True`` keeps step and order and
       skips the error test (for order-of-convergence tests).
    9. The rules are :data:`bondflow.solver.stepping.TEMPLATE`, whose vector
       operations this class expands into calls of its ``_v_*`` methods (numpy
       arrays) and :func:`bondflow.solver.unrolled.unrolled_bdf` into generated
       float code for small n.
    """

    def __init__(self, dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, t_stop: float, *,
                 rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8,
                 max_order: int = MAX_ORDER, max_step: float = math.inf, h0: float | None = None,
                 index2: str = "exclude", linear_solver: str = "auto", error_filter: bool | str = False) -> None:
        self.dae = dae
        if error_filter not in (True, False, "auto"):
            raise ValueError(f"error_filter must be True, False or 'auto', got {error_filter!r}")
        self.error_filter = error_filter is True
        self._filter_auto = error_filter == "auto"
        self._etf_avg = 0.0
        #: with error_filter="auto": the time at which the filter was switched on, or None
        self.filter_from: float | None = None
        self._jyp: Any = None
        n = self.n = int(dae.n)
        if not 1 <= max_order <= MAX_ORDER:
            raise ValueError(f"max_order must be in 1..{MAX_ORDER}, got {max_order}")
        if index2 not in ("exclude", "scale"):
            raise ValueError(f"index2 must be 'exclude' or 'scale', got {index2!r}")
        self.max_order = int(max_order)
        self.hmax = float(max_step)
        if not self.hmax > 0:
            raise ValueError(f"max_step must be > 0, got {max_step}")
        self.t_stop = float(t_stop)
        self.span = abs(self.t_stop - float(t))
        self.rtol = per_variable(rtol, n)
        self.atol = per_variable(atol, n)
        if (self.rtol < 0).any() or (self.atol < 0).any() or (self.rtol + self.atol <= 0).any():
            raise ValueError("rtol and atol must be >= 0 and not both 0 for any variable")
        self.index2 = index2
        self.i2 = np.asarray(dae.kinds) == INDEX2
        self.has_i2 = bool(self.i2.any())
        self.names = list(dae.names)
        self.lin = LinearSolver(n, linear_solver)
        self._dense = DenseIterationMatrix(dae) if self.lin.kind == "dense" else None
        self.nst = self.netf = self.ncfn = self.nre = self.nje = self.nlu = self.nni = 0
        self.message = ""
        self.dominant: list[tuple[str, float]] = []
        #: diagnostic mode (order tests): keep h and k, skip the error test
        self.fixed_step = False
        # method coefficients as Python lists: they are used one scalar at a
        # time, where numpy scalars cost ~10x a float
        self.psi = [0.0] * (MAX_ORDER + 1)
        self.alpha = [0.0] * (MAX_ORDER + 1)
        self.beta = [0.0] * (MAX_ORDER + 1)
        self.gamma = [0.0] * (MAX_ORDER + 1)
        self.sigma = [0.0] * (MAX_ORDER + 1)
        self._i2_relax = 0
        #: INDEX2 excluded from the error test: iw_err = iw * _keep, updated with iw
        self._exclude_i2 = self.has_i2 and index2 == "exclude"
        self._keep = (~self.i2).astype(float)
        self._v_alloc(n)
        #: alpha_0 and the error constant ck of the current coefficients, and the order they were made for
        self._alpha0 = self._ck = 0.0
        self._coef_k = -1
        self._residual = dae.residual
        #: below this size a dot product is a BLAS call (see _sumsq)
        self._small = n < 2000
        #: F affine with a constant Jacobian (dae.py, item 10): one Newton step with a matrix made at
        #: the current cj solves the corrector
        self._exact_newton = bool(getattr(dae, "constant_jacobian", False))
        self.restart(t, y, yp, h0)

    # --- bookkeeping ------------------------------------------------------------
    def _v_alloc(self, n: int) -> None:
        """The work arrays, allocated once."""
        self.phi = np.zeros((MAX_ORDER + 2, n))
        #: the rows of phi as views, so that a row update is one ufunc call (``phi[j] += x`` also
        #: indexes phi twice and assigns the row back onto itself: ~1.5 us more at small n)
        self._rows = list(self.phi)
        #: phi_j .. phi_0 (reversed views) for the suffix sums of _v_accept: one accumulate over them
        #: costs ~2 us up to n ~ 64 against ~1 us a row, but walks the rows column by column, which
        #: is slower than row by row above that (n = 10,000: 285 against 19 us)
        self._rev_views = [self.phi[j::-1] for j in range(MAX_ORDER + 2)]
        self._accumulate = n <= 64
        self.e = np.zeros(n)
        self.iw = np.zeros(n)
        self.iw_err = np.zeros(n)
        self.iw_newton = np.zeros(n)
        self._iw_newton = self.iw
        self._buf = np.zeros(n)
        self._w = np.zeros(n)
        self._d = np.zeros(n)
        self._tmp3 = np.zeros((3, n))
        self._tmp1 = self._tmp3[1]
        self._iw_err_cur = self.iw
        #: per order k, the predictor (2, k+1): y = sum_j phi_j (row 0, ones) and y' = sum_j gamma_j phi_j
        #: (row 1, gamma_0 = 0), one matrix product with phi_0..phi_k (the views of _pred_views)
        self._cpred = [np.vstack([np.ones(k + 1), np.zeros(k + 1)]) for k in range(MAX_ORDER + 1)]
        self._pred_views = [self.phi[:k + 1] for k in range(MAX_ORDER + 1)]
        #: 0-d scratch scalars (the step's scale factor; cj): at small n a ufunc with a 0-d array
        #: operand costs ~0.5 us less than with a Python float, which it converts on every call
        self._sc = np.zeros(())
        self._cjs = np.zeros(())

    def restart(self, t: float, y: np.ndarray, yp: np.ndarray, h0: float | None = None) -> None:
        """Start (again) at order 1 from consistent (t, y, yp)."""
        self.t = float(t)
        ypnorm = self._v_restart(y, yp)
        tdist = self.t_stop - self.t
        if h0 is None:
            # DASSL's initial step: 0.001 of the span, or 0.5/||y'|| if smaller.
            h = 1e-3 * abs(tdist) if tdist != 0 else 1e-6
            if ypnorm > 0.5 / h:
                h = 0.5 / ypnorm
        else:
            h = abs(float(h0))
        h = min(h, self.hmax)
        self.h = math.copysign(max(h, 4 * UROUND * max(abs(self.t), 1.0)), tdist if tdist != 0 else 1.0)
        self.k = 1
        self.kold = 0
        self.hold = 0.0
        self.ns = 0
        self.phase = 0  # 0: start-up phase (raise order, double h); 1: normal
        self.jcalc = -1  # -1: need a new matrix; 0: current this step; 1: from an earlier step
        self.cj = 0.0
        self.cjold = 1.0 / self.h
        self.s = 100.0
        #: s was measured in the last corrector call (index-2 systems keep it for one step)
        self._s_fresh = False
        self.psi[:] = [0.0] * (MAX_ORDER + 1)
        self._coef_k = -1
        self.h_used = 0.0
        self.k_used = 0

    def set_history(self, t: float, h: float, ys: np.ndarray) -> None:
        """Diagnostics: start from exact past values at constant step h.

        ``ys`` (k+1, n): y at t, t - h, ..., t - k h; the next steps use
        order k with step h (set ``fixed_step`` to keep them). With a
        constant step the modified divided differences are the backward
        differences, phi_j = nabla^j y_n (BCP 1996 sec. 5.2).
        """
        ys = np.asarray(ys, dtype=float)
        k = ys.shape[0] - 1
        self.restart(t, ys[0], np.zeros(self.n), h)
        d = ys.copy()
        rows = []
        for j in range(k + 1):
            rows.append(d[0])
            d = d[:-1] - d[1:]
        self._v_set_history(np.array(rows))
        self.psi[: k + 1] = [h * (i + 1) for i in range(k + 1)]
        self.k = self.kold = k
        self.hold = self.h = h
        self.ns = 0
        self.phase = 1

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

    def _iteration_matrix(self, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> Any:
        """dF/dy + cj dF/dy': a dense Fortran-ordered array for the dense LU
        (:class:`DenseIterationMatrix`), else the DAE's sparse ``jacobian``."""
        if self._dense is not None:
            return self._dense(t, y, yp, cj)
        return self.dae.jacobian(t, y, yp, cj)

    def _set_weights(self, y: np.ndarray) -> None:
        b = np.abs(y, out=self._buf)
        b *= self.rtol
        b += self.atol
        np.reciprocal(b, out=self.iw)  # (1.0 / b bit for bit, without converting the scalar)
        if self._exclude_i2:
            # the error-test weights: INDEX2 variables get weight 0
            np.multiply(self.iw, self._keep, out=self.iw_err)

    def _wrms(self, v: np.ndarray, iw: np.ndarray) -> float:
        b = np.multiply(v, iw, out=self._buf)
        if self.n < 2000:
            return math.sqrt(float(b.dot(b)) / self.n)
        # not b @ b: a threaded BLAS dot is slow on a loaded 2-core machine (0.8 ms at n = 50,000)
        return math.sqrt(float(np.einsum("i,i->", b, b)) / self.n)

    def _dominant(self, v: np.ndarray, iw: np.ndarray, count: int = 3) -> list[tuple[str, float]]:
        w = np.abs(v * iw)
        w[~np.isfinite(w)] = np.inf
        order = np.argsort(-w)[:count]
        return [(self.names[i], float(w[i])) for i in order if w[i] > 0]

    # --- dense output -----------------------------------------------------------
    def interpolate(self, ts: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Interpolating polynomial of the last step at ts (m,): y, yp (m, n).

        DASSL's DDATRP: y(t) = sum_j c_j(t) phi_j with products of
        (t - t_n + psi_{j-1}) / psi_j.
        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        m = ts.shape[0]
        kk = self.kold
        psi = self.psi
        if m <= INTERPOLATE_FLOATS_MAX:
            # the coefficients on floats: the same operations as on arrays, a few us less a point
            rows = [_interpolation_coefficients(tt - self.t, 1.0, 0.0, kk, psi) for tt in ts.tolist()]
            cs, ds = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        else:
            c, d = _interpolation_coefficients(ts - self.t, np.ones(m), np.zeros(m), kk, psi)
            cs, ds = np.column_stack(c), np.column_stack(d)
        ph = self._v_history(kk)
        if self._small:
            return cs @ ph, ds @ ph
        return np.einsum("mj,ji->mi", cs, ph), np.einsum("mj,ji->mi", ds, ph)

    def _v_history(self, k: int) -> np.ndarray:
        """phi_0 .. phi_k, (k + 1, n) (a view)."""
        return self.phi[: k + 1]

    # --- one step ---------------------------------------------------------------
    #: a list to which every corrector call appends a record (its t, cj, jcalc, cjold, the rate
    #: estimate s before and after, Newton iterations, status, why it failed), or None: for tests and
    #: diagnostics (set on the class or an instance)
    corrector_trace: list[dict[str, Any]] | None = None

    def step(self) -> int:
        """Take one step (retrying as needed); return OK or a FAIL_* code.

        The rules of DASSL's DDASTP on Python floats, in :data:`bondflow.solver.stepping.TEMPLATE`;
        every operation on vectors is one of the ``_v_*`` methods (the numpy versions below;
        :mod:`bondflow.solver.unrolled` writes them out as straight-line code on Python floats for
        small systems). On small systems numpy's per-call overhead (about 1 us) dominates, so the
        numpy versions keep the number of array operations low (y, y' and the correction are rows of
        one array that one subtraction moves by a Newton correction; rows of phi are updated through
        kept views) and the coefficient recurrences run on Python floats (docs/solver.md, "Hot loop").
        """
        return self._steps(math.inf, 1)

    def advance(self, t_out: float, count: int) -> int:
        """Take up to ``count`` steps (>= 1), stopping after the first that reaches ``t_out``; return
        OK or the FAIL_* code of the step that failed (the state is then its last accepted point).
        For a driver with nothing to do between steps (no event functions, no output or callback at
        every step)."""
        return self._steps(t_out, count)

    # --- the vector operations, on numpy arrays ----------------------------------------------
    def _v_first(self, h: float) -> None:
        """phi_1 = h y'."""
        np.multiply(self.yp, h, out=self.phi[1])

    def _v_gamma(self, k: int) -> None:
        """The predictor's y' row for order k after new coefficients."""
        self._cpred[k][1, 1:] = self.gamma[1:k + 1]

    def _v_scale(self, lo: int, hi: int) -> None:
        """phi_i *= beta_i for i in [lo, hi) (and :meth:`_v_unscale` undoes it after a failed step)."""
        rows, sc, beta = self._rows, self._sc, self.beta
        for i in range(lo, hi):
            sc[()] = beta[i]
            np.multiply(rows[i], sc, out=rows[i])

    def _v_unscale(self, lo: int, hi: int) -> None:
        rows, beta = self._rows, self.beta
        for i in range(lo, hi):
            np.divide(rows[i], beta[i], out=rows[i])

    def _v_i2_weights(self, h: float, relax: bool) -> None:
        """This step's error-test weights (INDEX2 scaled by |h| unless excluded) and Newton-test
        weights (INDEX2 times min(|h|, 1) when ``relax``)."""
        iw_err = self.iw_err
        if not self._exclude_i2:
            iw_err[:] = self.iw
            iw_err[self.i2] = self.iw[self.i2] * abs(h)
        self._iw_err_cur = iw_err
        if relax:
            iw_n = self.iw_newton
            iw_n[:] = self.iw
            iw_n[self.i2] *= min(abs(h), 1.0)
            self._iw_newton = iw_n
        else:
            self._iw_newton = self.iw

    def _v_predict(self, k: int) -> None:
        """Rows of z: y = sum_j phi_j, y' = sum_j gamma_j phi_j and the correction e = 0."""
        z = self._z = np.zeros((3, self.n))
        self._zy, self._zyp, self.e = z[0], z[1], z[2]
        if self._small:
            np.dot(self._cpred[k], self._pred_views[k], out=z[:2])
        else:  # not BLAS: its threads spin on a second core and crawl on a loaded machine
            np.einsum("kj,ji->ki", self._cpred[k], self._pred_views[k], out=z[:2])

    def _v_norm_predicted(self) -> float:
        b = np.multiply(self._zy, self.iw, out=self._buf)
        return math.sqrt((float(b.dot(b)) if self._small else _sumsq(b)) / self.n)

    def _v_residual(self, t: float) -> None:
        self._res = np.asarray(self._residual(t, self._zy, self._zyp), dtype=float)

    def _v_residual_not_finite(self) -> list[str]:
        """The names of up to three equations whose residual is not finite."""
        bad = ~np.isfinite(self._res)
        return [self.names[i] for i in np.flatnonzero(bad)[:3]] if bad.any() else []

    def _v_new_matrix(self, t: float, cj: float) -> bool:
        """dF/dy + cj dF/dy' at the prediction, factored; False when singular."""
        return self._factor_at(t, self._zy, self._zyp, cj)

    def _factor_at(self, t: float, y: np.ndarray, yp: np.ndarray, cj: float) -> bool:
        """Make and factor the iteration matrix at (t, y, yp) (n,); with the filter on, keep dF/dy'."""
        if self.error_filter:
            jy, jyp = self._dense.jacobians(t, y, yp) if self._dense is not None else self.dae.jacobians(t, y, yp)
            # dense LU: dF/dy' as a (transposed, C-ordered) array, so the filter's products are
            # one BLAS call instead of a scipy.sparse product (~30 us each at small n)
            mat = self._dense.scatter(jy, jyp, cj) if self._dense is not None else sp.csc_matrix(jy + cj * jyp)
            if self.lin.kind == "dense":
                self._jyp = np.asarray(jyp.toarray() if sp.issparse(jyp) else jyp, dtype=float).T.copy()
            else:
                self._jyp = jyp
        else:
            mat = self._iteration_matrix(t, y, yp, cj)
        return self.lin.factor(mat, owned=True)

    def _v_newton(self, scale: float, cj: float) -> float:
        """One Newton correction delta from the last residual (times ``scale``): y -= delta,
        y' -= cj delta, e -= delta; returns its norm in the Newton weights."""
        if self.lin.kind == "dense":
            lu, piv = self.lin._lu
            delta = _getrs(lu, piv, self._res)[0]
        else:
            delta = self.lin._lu.solve(self._res)
        if scale != 1.0:
            sc = self._sc
            sc[()] = scale
            np.multiply(delta, sc, out=delta)
        self._delta = delta
        # (a broadcast assignment and one product are cheaper than a (3, 1) x (n,) broadcast product)
        tmp, tmp1, cjs = self._tmp3, self._tmp1, self._cjs
        tmp[:] = delta
        cjs[()] = cj
        np.multiply(tmp1, cjs, out=tmp1)
        self._z -= tmp
        b = np.multiply(delta, self._iw_newton, out=self._buf)
        # not b @ b at large n: a threaded BLAS dot is slow on a loaded 2-core machine
        return math.sqrt((float(b.dot(b)) if self._small else _sumsq(b)) / self.n)

    def _v_dominant_correction(self) -> list[tuple[str, float]]:
        return self._dominant(self._delta, self._iw_newton)

    def _v_error_norms(self, k: int) -> tuple[float, float]:
        """||e|| and (k > 1) ||e + phi_k|| in this step's error weights, e and phi filtered when the
        filter is on (the estimates of orders k and k - 1 before their constants)."""
        e = self.e
        if self.error_filter:
            e, ephi = self._filtered(e, k)
        else:
            ephi = self._rows
        self._e_est, self._ephi = e, ephi
        w, iw_err, n = self._w, self._iw_err_cur, self.n
        small = self._small
        np.multiply(e, iw_err, out=w)
        enorm = math.sqrt((float(w.dot(w)) if small else _sumsq(w)) / n)
        if k <= 1:
            return enorm, 0.0
        delta = np.add(ephi[k], e, out=self._d)
        np.multiply(delta, iw_err, out=w)
        return enorm, math.sqrt((float(w.dot(w)) if small else _sumsq(w)) / n)

    def _v_error_norm2(self, k: int) -> float:
        """||e + phi_k + phi_{k-1}|| (after :meth:`_v_error_norms`)."""
        delta, w = self._d, self._w
        delta += self._ephi[k - 1]
        np.multiply(delta, self._iw_err_cur, out=w)
        return math.sqrt((float(w.dot(w)) if self._small else _sumsq(w)) / self.n)

    def _v_error_norm_up(self, kp1: int) -> float:
        """||e - phi_{k+1}|| (the estimate of order k + 1 before its constant)."""
        if self.error_filter:
            delta = np.subtract(self._e_est, self._fphi[kp1], out=self._d)
        else:
            delta = np.subtract(self.e, self._rows[kp1], out=self._d)
        return self._wrms(delta, self._iw_err_cur)

    def _v_dominant_error(self) -> list[tuple[str, float]]:
        return self._dominant(self._e_est, self._iw_err_cur)

    def _v_accept(self, k: int) -> None:
        """The corrected y, y' become the state; phi_{k+1} = e (read at the next step if the order
        rises; at k = max_order a scratch row that nothing reads), then phi_j += phi_{j+1} for
        j = k .. 0: suffix sums, in the same order either way; new weights."""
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

    def _filtered(self, e: np.ndarray, k: int) -> tuple[np.ndarray, dict[int, np.ndarray]]:
        """The error estimate filtered by P = (dF/dy + cj dF/dy')^-1 cj dF/dy' (Shampine,
        "Implementation of implicit formulas for the solution of ODEs", SIAM J. Sci. Stat. Comput. 1,
        1980; as in RADAU5, Hairer & Wanner II, IV.8): for y' = lambda y it is e / (1 - h lambda /
        alpha_s), e itself where h |lambda| is small and e / (h |lambda|) for stiff components, which
        the step damps and need not resolve. Returns P e and P phi_j for the j the order selection
        reads (k-1, k, k+1), all from one multi-right-hand-side solve with the current LU (the matrix
        and dF/dy' of its last evaluation, the cj it was made with)."""
        js = _filtered_rows(k)
        out = self._filter(np.vstack([e[None, :], self.phi[js]]))
        self._fphi = {j: out[1 + i] for i, j in enumerate(js)}
        return np.ascontiguousarray(out[0]), self._fphi

    def _filter(self, v: np.ndarray) -> np.ndarray:
        """P v for the rows of v (m, n)."""
        if self.lin.kind == "dense":
            # rows of v times (dF/dy')^T: the right-hand sides as rows, i.e. a Fortran-ordered (n, m) array
            rhs = (v @ self._jyp) * self.cjold  # self._jyp holds (dF/dy')^T here
            return self.lin.solve(rhs.T).T
        return np.asarray(self.lin.solve(np.asarray(self._jyp @ v.T, dtype=float) * self.cjold)).T


def _filtered_rows(k: int) -> list[int]:
    """The rows of phi that the order selection reads filtered at order k (k-1, k, k+1)."""
    return [j for j in (k - 1, k, k + 1) if 1 <= j <= MAX_ORDER + 1]


#: The numpy stepper's vector operations in :data:`bondflow.solver.stepping.TEMPLATE`: calls of the
#: ``_v_*`` methods, which keep their vectors in attributes.
NUMPY_OPS = {
    "load": lambda: [], "store": lambda: [], "filter_changed": lambda: [],
    "coefficients": lambda k: COEFFICIENTS.splitlines(),  # (the template's order is k)
    "first": lambda h: [f"self._v_first({h})"],
    "i2_weights": lambda h, *relax: [f"self._v_i2_weights({h}, {' '.join(relax)})"],
    "gamma": lambda k: [f"self._v_gamma({k})"],
    "scale": lambda lo, hi: [f"self._v_scale({lo}, {hi})"],
    "unscale": lambda lo, hi: [f"self._v_unscale({lo}, {hi})"],
    "predict": lambda k: [f"self._v_predict({k})", "pnorm = self._v_norm_predicted()"],
    "residual": lambda t: [f"self._v_residual({t})"],
    "not_finite": lambda bad: [f"{bad} = self._v_residual_not_finite()"],
    "new_matrix": lambda ok, t, cj: [f"{ok} = self._v_new_matrix({t}, {cj})"],
    "newton": lambda out, scale, cj: [f"{out} = self._v_newton({scale}, {cj})"],
    "dominant_correction": lambda: ["self.dominant = self._v_dominant_correction()"],
    "error_norms": lambda out, out1, k: [f"{out}, {out1} = self._v_error_norms({k})"],
    "error_norm2": lambda out, k: [f"{out} = self._v_error_norm2({k})"],
    "error_norm_up": lambda out, kp1: [f"{out} = self._v_error_norm_up({kp1})"],
    "dominant_error": lambda: ["self.dominant = self._v_dominant_error()"],
    "dominant_now": lambda: [],
    "dominant_names": lambda bad: [f"self.dominant = [(name, inf) for name in {bad}]"],
    "accept": lambda k: [f"self._v_accept({k})"],
}

#: The names the step's template reads besides the stepper's attributes.
STEP_GLOBALS = {**{k: v for k, v in globals().items() if k.isupper()},
                "copysign": math.copysign, "inf": math.inf, "isfinite": math.isfinite, "sqrt": math.sqrt,
                "ALPHAS": _ALPHAS, "CJ_LO": _CJ_LO, "CJ_HI": _CJ_HI}


def compile_steps(ops: dict[str, Any], label: str, extra: dict[str, Any] | None = None) -> Any:
    """The step function of the template with the vector operations ``ops``."""
    ns = {**STEP_GLOBALS, **(extra or {})}
    exec(compile(expand(ops), f"<bondflow BDF steps: {label}>", "exec"), ns)  # noqa: S102 - generated here
    return ns["_steps"]


BDF._steps = compile_steps(NUMPY_OPS, "numpy")
