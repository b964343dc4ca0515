"""The rules of a variable-coefficient BDF step for F(t, y, y') = 0 of index <= 2.

The method is DASSL's (Petzold, "A description of DASSL: a differential/algebraic system
solver", Scientific Computing, North-Holland 1983; Brenan, Campbell & Petzold, *Numerical
Solution of Initial-Value Problems in Differential-Algebraic Equations*, SIAM 1996, ch. 5): the
solution history is kept as modified divided differences phi_j, the BDF coefficients are
recomputed from the actual step history (the variable-coefficient form, not the fixed-leading-
coefficient form of Jackson & Sacks-Davis, ACM TOMS 6, 1980), orders 1-5, and the corrector is a
modified Newton iteration with a reused iteration matrix dF/dy + cj dF/dy'. The blocks of
DASSL's DDASTP are methods here, in the order a step runs them:

    _steps            the loop: one accepted step after another
      _attempt        the attempts at one step
        _limit_step   h within max_step, and not past t_stop
        _coefficients block 200: psi, alpha, beta, gamma, sigma of the step; phi rescaled
        _correct      blocks 300-375: predict, then solve the corrector
          _fresh_matrix   a new iteration matrix and its LU
          _newton         the Newton iterations
        _estimate_errors  block 400: error estimates at orders k, k-1, k-2
        _accept       blocks 500-595: the next order and step, phi updated
        _reject       block 600: history restored, the step cut or given up

bondflow's additions to DASSL are marked where they are made, with why: index-2 variables
excluded from the error test or scaled by h (Hairer & Wanner, *Solving ODEs II*, VII.3), the
error estimate filtered by the iteration matrix for stiff components (Shampine 1980, as in
RADAU5), a retry with a fresh matrix before the step is cut, and a roundoff test in Newton.

The rules work on the method's state in attributes (:data:`STATE`) and on vectors only through
the ``_v_*`` methods: :class:`bondflow.solver.vectors.ArrayVectors` implements them on numpy
arrays. For systems of a few unknowns numpy's per-call cost (about 1 us) dominates a step, so
:mod:`bondflow.solver.specialise` turns these same methods into one function for each size n,
with the blocks inlined, the state in local variables and every vector operation written out on
Python floats, and writes it to a real file that is imported as a module. The rules therefore
obey three conventions: a block has one ``return``, at its end; a block called with arguments
takes them as plain names or expressions; and no method outside the rules reads or writes a
:data:`STATE` attribute while a step runs (what they need comes as arguments). Where a rule
compares instead of calling ``min()`` or ``max()``, it is because a call costs as much as five
lines of the rules in CPython, and the comparison picks what the call would (NaN included); a loop
over the orders 1..k is written ``for i in orders(k)``, which the specialised code writes out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bondflow.dae import DAE, INDEX2

from .options import MAX_ORDER, check_stepper_options, check_tolerances, per_variable
from .vectors import ArrayVectors

copysign = math.copysign
inf = math.inf

# --- constants of the method --------------------------------------------------
#: Newton iterations per corrector solve (DASSL ``MAXIT``).
MAX_NEWTON = 4
#: Newton convergence test S * ||delta|| <= NEWTON_TOL (DASSL, 0.33).
NEWTON_TOL = 0.33
#: Newton rate above which the iteration is declared divergent (DASSL, 0.9).
MAX_RATE = 0.9
#: With a matrix from an earlier step, a Newton rate above this is taken as a sign that the matrix
#: no longer fits the Jacobian, and the step is redone with a fresh one (bondflow). A rate estimated
#: from the whole correction can be low while one weakly held component barely contracts (floating
#: nodes of a diode bridge): accepting it leaves that component off its solution, and a later
#: step's fresh matrix then fails the error test down to tiny steps.
STALE_MAX_RATE = 0.5
#: With a matrix made at the current point, Newton corrections that stop shrinking while both are at
#: most this (in the error weights: 1/33 of the 0.33 convergence bound) are roundoff, and the
#: iteration has converged (bondflow; DASSL and IDA declare divergence). A variable that is a small
#: difference of large ones carries roundoff of eps times the large ones, above a tight atol.
ROUNDOFF_NEWTON = 0.01
#: Reference convergence rate that sets the cj-ratio window for reusing the iteration matrix:
#: refactor when cj/cjold leaves [(1-x)/(1+x), (1+x)/(1-x)] = [0.6, 1.667] (DASSL ``XRATE``).
XRATE = 0.25
CJ_LO = (1.0 - XRATE) / (1.0 + XRATE)
CJ_HI = 1.0 / CJ_LO
#: Convergence failures with a current matrix allowed per step (DASSL, 10).
MAX_CONV_FAILS = 10
#: Singular iteration matrices allowed per step (DASSL, 3).
MAX_SINGULAR = 3
#: Step reduction after a convergence failure (DASSL, 0.25).
CONV_FAIL_FACTOR = 0.25
#: Error-test failure step factor bounds (DASSL: r in [0.25, 0.9], safety 0.9).
ETF_MIN, ETF_MAX, ETF_SAFETY = 0.25, 0.9, 0.9
#: Step growth after success: double if r >= 2, keep if 1 < r < 2, else shrink to r in [0.5, 0.9]
#: (DASSL).
GROW_MAX, SHRINK_MIN, SHRINK_MAX = 2.0, 0.5, 0.9
#: After a Newton failure dominated by an index-2 variable, index-2 variables are weighed by
#: min(|h|, 1) in the Newton test for this many steps (bondflow, after the h-scaling of their error,
#: Hairer & Wanner II, VII.3). At tiny steps their corrections carry roundoff of about uround / h^2
#: (the condition of the iteration matrix) and can never meet the unscaled test; elsewhere the
#: unscaled test is kept, since a loose multiplier makes the differential variables' estimates noisy.
I2_RELAX_STEPS = 20
UROUND = float(np.finfo(float).eps)
#: ``error_filter="auto"``: the filter is switched on for the rest of the run once the moving share of
#: accepted steps that failed their error test first (weight AUTO_FILTER_GAIN for the newest step: a
#: window of about ten steps) exceeds AUTO_FILTER_RATE after AUTO_FILTER_AFTER steps (bondflow). That
#: is the cycle in which an accepted step grows, the grown step's estimate, led by a stiff component,
#: is far larger than its order predicts, it fails, and the step shrinks again; with h never constant
#: the order cannot rise either. The filter damps exactly those components' estimates.
AUTO_FILTER_GAIN = 0.1
AUTO_FILTER_RATE = 0.5
#: (not during the first steps, whose failures are the search for a first step size)
AUTO_FILTER_AFTER = 100
#: alpha_s = -sum_{i=1..k} 1/i, the fixed-leading-coefficient part of cj (Brenan et al. 1996, 5.2)
ALPHAS = [-sum(1.0 / i for i in range(1, k + 1)) for k in range(MAX_ORDER + 1)]

def orders(k: int) -> range:
    """1, ..., k: the orders up to k (a loop over them is written out for each k where the rules are
    specialised, :mod:`bondflow.solver.specialise`)."""
    return range(1, k + 1)


# what step() returns
OK = 0
FAIL_ERROR_TEST = 1   # step size too small after error-test failures
FAIL_CONVERGENCE = 2  # repeated Newton convergence failures
FAIL_SINGULAR = 3     # singular iteration matrix, repeatedly
FAIL_HMIN = 4         # step size underflow

# what the corrector gives
CONVERGED = 0
NOT_CONVERGED = 1
SINGULAR = 2

#: The method's state that the rules read and write while a step runs (specialised: local
#: variables). ``jcalc``: -1 a new matrix is needed, 0 it was made in this step, 1 it is from an
#: earlier step; ``s``: DASSL's Newton rate factor; ``phase``: 0 during the start-up (order raised
#: and step doubled after each step), 1 after; ``ns``: steps taken at constant h and k (DASSL).
STATE = ("t", "h", "k", "kold", "hold", "ns", "phase", "jcalc", "cj", "cjold", "s", "h_used", "k_used",
         "nst", "nre", "nni", "netf", "ncfn", "nje", "nlu",
         "_s_fresh", "_i2_relax", "_alpha0", "_ck", "_coef_k", "_etf_avg", "_why",
         "_hmin", "_stop_tol", "_t_new", "_ncf", "_nef", "_nsf",
         "_knew", "_est", "_err", "_terk", "_terkm1", "_err_first", "_h_first")
#: Attributes the rules only read while a step runs (specialised: loaded into locals once a call).
CONSTANTS = ("psi", "alpha", "beta", "gamma", "sigma", "hmax", "t_stop", "max_order", "has_i2",
             "fixed_step", "_exact_newton", "_filter_auto", "corrector_trace")
#: The methods that are blocks of the rules (inlined when specialised).
BLOCKS = ("_attempt", "_limit_step", "_coefficients", "_correct", "_fresh_matrix", "_newton",
          "_estimate_errors", "_accept", "_next_order_and_step", "_reject")


class BDF(ArrayVectors):
    """One-step-at-a-time variable-coefficient BDF for a :class:`bondflow.dae.DAE`.

    Contract:

    1. ``BDF(dae, t, y, yp, t_stop, ...)`` takes *consistent* values y, yp (n,) at t
       (:func:`bondflow.solver.initial.consistent_init`) and never steps past ``t_stop``.
    2. ``step()`` attempts steps until one is accepted or the step is given up; it returns ``OK``
       or a ``FAIL_*`` code. On ``OK``, ``t``, ``y``, ``yp`` hold the new point, ``h_used`` and
       ``k_used`` the step and order just used; ``h`` and ``k`` are the proposals for the next step.
       On failure the state is the last accepted point, ``message`` says why and ``dominant``
       lists (name, weighted value) of the variables that dominate the failing error estimate or
       Newton correction. ``advance(t_out, count)`` takes up to ``count`` steps in one call.
    3. ``interpolate(ts)`` evaluates the interpolating polynomial of the last step (dense output)
       at times ts (m,) in [t - h_used, t]: (y (m, n), yp (m, n)).
    4. ``restart(t, y, yp, h)`` drops the history (after an event) and starts again at order 1;
       ``t_stop`` may be moved between steps (a stop time).
    5. Error control: weighted RMS norm with weights 1 / (rtol |y| + atol), updated after every
       step; INDEX2 variables excluded from the local error test (``index2="exclude"``; the Newton
       test still includes them) or their error multiplied by h (``index2="scale"``).
    6. Iteration matrix reuse (DASSL): a new dF/dy + cj dF/dy' and LU when cj/cjold leaves
       [0.6, 1.667] and after a convergence failure (a step whose matrix is from an earlier step
       or for another cj is first retried with a fresh one); a Newton step with a matrix made for
       another cj is scaled by 2 / (1 + cj/cjold).
    7. Counters: ``nst`` steps, ``netf`` error-test failures, ``ncfn`` convergence failures
       (singular matrices included), ``nre`` residual evaluations, ``nje`` iteration matrices,
       ``nlu`` LU factorisations, ``nni`` Newton iterations.
    8. Diagnostics: ``set_history`` starts from exact past values at a constant step, and
       ``fixed_step = True`` keeps step and order and skips the error test (order-of-convergence
       tests); ``corrector_trace``, a list, receives a record of every corrector solve.
    """

    #: a list to which every corrector solve appends a record (t, cj, jcalc, cjold, the rate factor
    #: before and after, iterations, status, why it failed), or None: for tests and diagnostics
    corrector_trace: list[dict[str, Any]] | None = None

    def __init__(self, dae: DAE, t: float, y: np.ndarray, yp: np.ndarray, t_stop: float, *,
                 rtol: float | np.ndarray = 1e-6, atol: float | np.ndarray = 1e-8,
                 max_order: int = MAX_ORDER, max_step: float = math.inf, h0: float | None = None,
                 index2: str = "exclude", linear_solver: str = "auto", error_filter: bool | str = False) -> None:
        check_stepper_options(max_order, max_step, index2, error_filter, h0)
        self.dae = dae
        n = self.n = int(dae.n)
        self.names = list(dae.names)
        #: the error filter is on (it may switch on during a run with "auto"), applied ``filter_passes`` times
        self.error_filter = bool(error_filter) and error_filter != "auto"
        self.filter_passes = 1 if error_filter in (True, False, "auto") else int(error_filter)
        self._filter_auto = error_filter == "auto"
        #: with error_filter="auto": the time at which the filter was switched on, or None
        self.filter_from: float | None = None
        self.max_order = int(max_order)
        self.hmax = float(max_step)
        self.t_stop = float(t_stop)
        self.rtol = per_variable(rtol, n, "rtol")
        self.atol = per_variable(atol, n, "atol")
        check_tolerances(self.rtol, self.atol, self.names)
        self.index2 = index2
        self.i2 = np.asarray(dae.kinds) == INDEX2
        self.has_i2 = bool(self.i2.any())
        #: INDEX2 variables out of the error test
        self._exclude_i2 = self.has_i2 and index2 == "exclude"
        #: the unknowns in the error test: not the excluded INDEX2 ones, nor those the model leaves out
        #: (``dae.error_test``); ``_masked``: some are out
        tested = getattr(dae, "error_test", None)
        keep = np.ones(n, dtype=bool) if tested is None else np.asarray(tested, dtype=bool).copy()
        if keep.shape != (n,):
            raise ValueError(f"dae.error_test must be a mask of the {n} unknowns, got shape {keep.shape}")
        if self._exclude_i2:
            keep &= ~self.i2
        self._keep = keep.astype(float)
        self._masked = not bool(keep.all())
        #: F affine with a constant Jacobian (dae.py): one Newton step with a matrix made at the
        #: current cj solves the corrector
        self._exact_newton = bool(getattr(dae, "constant_jacobian", False))
        self.fixed_step = False
        self.message = ""
        self.nst = self.netf = self.ncfn = self.nre = self.nje = self.nlu = self.nni = 0
        # the method's coefficients as lists of floats (used one at a time, where numpy scalars cost
        # ~10x a float)
        self.psi = [0.0] * (MAX_ORDER + 1)
        self.alpha = [0.0] * (MAX_ORDER + 1)
        self.beta = [0.0] * (MAX_ORDER + 1)
        self.gamma = [0.0] * (MAX_ORDER + 1)
        self.sigma = [0.0] * (MAX_ORDER + 1)
        self._etf_avg = 0.0
        self._i2_relax = 0
        self._why = ""
        for name in ("_hmin", "_stop_tol", "_t_new", "_est", "_err", "_terk", "_terkm1", "_err_first", "_h_first"):
            setattr(self, name, 0.0)
        self._ncf = self._nef = self._nsf = self._knew = 0
        self._v_setup(linear_solver)
        self.restart(t, y, yp, h0)

    # --- the public steps -------------------------------------------------------
    def step(self) -> int:
        """Take one step (retrying as needed); return OK or a FAIL_* code."""
        return self._steps(math.inf, 1)

    def advance(self, t_out: float, count: int) -> int:
        """Take up to ``count`` steps (>= 1), stopping after the first that reaches ``t_out``; return
        OK or the FAIL_* code of the step that failed (the state is then its last accepted point).
        For a driver with nothing to do between steps."""
        return self._steps(t_out, count)

    def restart(self, t: float, y: np.ndarray, yp: np.ndarray, h0: float | None = None) -> None:
        """Start (again) at order 1 from consistent (t, y, yp); ``h0`` the first step (None: DASSL's)."""
        self.t = float(t)
        ypnorm = self._v_restart(y, yp)
        tdist = self.t_stop - self.t
        if h0 is None:
            # DASSL's initial step: 0.001 of the span, or 0.5 / ||y'|| if smaller
            h = 1e-3 * abs(tdist) if tdist != 0 else 1e-6
            if ypnorm > 0.5 / h:
                h = 0.5 / ypnorm
        else:
            h = abs(float(h0))
        h = min(h, self.hmax)
        self.h = math.copysign(max(h, 4 * UROUND * max(abs(self.t), 1.0)), tdist if tdist != 0 else 1.0)
        self.k, self.kold, self.hold, self.ns, self.phase = 1, 0, 0.0, 0, 0
        self.jcalc, self.cj, self.cjold, self.s = -1, 0.0, 1.0 / self.h, 100.0
        #: s was measured in the last corrector solve (index-2 systems keep it for one step)
        self._s_fresh = False
        self.psi[:] = [0.0] * (MAX_ORDER + 1)
        self._alpha0 = self._ck = 0.0
        self._coef_k = -1
        self.h_used, self.k_used = 0.0, 0

    def set_history(self, t: float, h: float, ys: np.ndarray) -> None:
        """Diagnostics: start from exact past values at constant step h.

        ``ys`` (k+1, n): y at t, t - h, ..., t - k h; the next steps use order k with step h (set
        ``fixed_step`` to keep them). With a constant step the modified divided differences are the
        backward differences, phi_j = nabla^j y_n (Brenan et al. 1996, 5.2).
        """
        ys = np.asarray(ys, dtype=float)
        k = ys.shape[0] - 1
        self.restart(t, ys[0], np.zeros(self.n), h)
        d, rows = ys.copy(), []
        for _ in range(k + 1):
            rows.append(d[0])
            d = d[:-1] - d[1:]
        self._v_set_history(np.array(rows))
        self.psi[: k + 1] = [h * (i + 1) for i in range(k + 1)]
        self.k = self.kold = k
        self.hold = self.h = h
        self.ns, self.phase = 0, 1

    def interpolate(self, ts: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The interpolating polynomial of the last step at ts (m,) [s]: y, y' (m, n) (DASSL's DDATRP)."""
        return self._v_interpolate(np.atleast_1d(np.asarray(ts, dtype=float)), self.t, self.kold, self.psi)

    # --- the rules ----------------------------------------------------------------
    def _steps(self, t_out: float, count: int) -> int:
        """Up to ``count`` accepted steps, stopping after the first that reaches ``t_out``; OK, or the
        FAIL_* code of the step that failed."""
        code = OK
        self._stop_tol = 4 * UROUND * abs(self.t_stop)
        while count > 0 and self.t < t_out:
            count -= 1
            code = self._attempt()
            if code != OK:
                break
        return code

    def _attempt(self) -> int:
        """Attempts at one step until one passes the corrector and the error test (OK), or the step is
        given up (a FAIL_* code, ``message`` says why)."""
        self._ncf = self._nef = self._nsf = 0
        # DASSL: 4 uround max(|t|, |tout|); relative to t alone here (t_stop may be far away; IDA asks
        # only that t + h != t)
        self._hmin = 4.0 * UROUND * abs(self.t)
        if 1e-280 > self._hmin:
            self._hmin = 1e-280
        code = OK
        while True:
            ok = self._limit_step()
            if not ok:
                code = FAIL_HMIN
                break
            self._coefficients()
            status = self._correct()
            if status == CONVERGED:
                self._estimate_errors()
                if self._err <= 1.0 or self.fixed_step:
                    self._accept()
                    break
            code = self._reject(status)
            if code != OK:
                break
        return code

    def _limit_step(self) -> bool:
        """h within max_step and not past t_stop (a step that would end within roundoff of it ends on
        it); False when |h| fell below the minimum (``message`` says so)."""
        if abs(self.h) > self.hmax:
            self.h = copysign(self.hmax, self.h)
        if (self.t + self.h - self.t_stop) * self.h > 0 or abs(self.t_stop - self.t - self.h) <= self._stop_tol:
            self.h = self.t_stop - self.t
        ok = abs(self.h) >= self._hmin
        if not ok:
            self.message = f"step size {abs(self.h):.3g} fell below the minimum {self._hmin:.3g}"
        return ok

    def _coefficients(self) -> None:
        """DDASTP block 200: the coefficients of a step of size h at order k from the step history,
        cj = -alpha_s / h, whether the iteration matrix is still fit (cj/cjold within [0.6, 1.667]),
        phi_j scaled by beta_j, and this step's error and Newton weights."""
        if self.kold == 0:
            # first step: phi_1 = h y' and psi_1 = h follow every change of h (DASSL)
            self._v_first(self.h)
            self.psi[0] = self.h
        k = self.k
        kp1 = k + 1
        if self.h != self.hold or k != self.kold:
            self.ns = 0
        self.ns += 1
        if self.kold + 2 < self.ns:
            self.ns = self.kold + 2
        psi, alpha, beta, gamma, sigma = self.psi, self.alpha, self.beta, self.gamma, self.sigma
        if kp1 >= self.ns:
            beta[0] = alpha[0] = sigma[0] = 1.0
            gamma[0] = 0.0
            temp1 = self.h
            for i in orders(k):
                temp2 = psi[i - 1]
                psi[i - 1] = temp1
                beta[i] = beta[i - 1] * psi[i - 1] / temp2
                temp1 = temp2 + self.h
                alpha[i] = self.h / temp1
                sigma[i] = i * sigma[i - 1] * alpha[i]
                gamma[i] = gamma[i - 1] + alpha[i - 1] / self.h
            psi[k] = temp1
            self._v_new_coefficients(k)
        alphas = ALPHAS[k]
        if kp1 >= self.ns or k != self._coef_k:
            # alpha_0 and the error constant ck change only with the coefficients above
            self._alpha0 = -sum(alpha[:k])
            self._ck = abs(alpha[k] + alphas - self._alpha0)
            if alpha[k] > self._ck:
                self._ck = alpha[k]
            self._coef_k = k
        cj = -alphas / self.h
        if cj != self.cj:
            self.s = 100.0  # DASSL: a rate estimate holds only for the cj it was measured with
        self.cj = cj
        ratio = cj / self.cjold
        if ratio < CJ_LO or ratio > CJ_HI:
            self.jcalc = -1
        if self.ns < kp1:
            self._v_scale(self.ns, kp1)
        self._t_new = self.t + self.h
        if self.has_i2:
            # error weights: INDEX2 variables excluded or scaled by h; Newton weights: an index-2
            # variable's correction d moves the differential ones by about h d (its correction grows
            # like 1/h while theirs does not), so after a Newton failure it dominated it is weighed by h
            self._v_i2_weights(self.h, self._i2_relax > 0)

    def _correct(self) -> int:
        """Blocks 300-375: predict, then solve F(t, y, y_pred' + cj (y - y_pred)) = 0 by modified
        Newton. CONVERGED, NOT_CONVERGED or SINGULAR (``_why`` says why not). A failure with a matrix
        from an earlier step, or made at this point for the cj of an attempt that failed its error
        test, is retried at once with a fresh matrix before the step is cut (bondflow; DASSL cuts h
        by 4 here, and the scale 2/(1 + cj/cjold) does not rescale an index-2 block)."""
        trace = self.corrector_trace
        while True:
            pnorm = self._v_predict(self.k)
            self._why = ""
            status = CONVERGED
            if trace is not None:
                entry = {"t": self._t_new, "cj": self.cj, "jcalc": self.jcalc, "cjold": self.cjold,
                         "s_in": self.s, "fresh": self._s_fresh, "nni": self.nni}
            self.nre += 1
            self._v_residual(self._t_new)
            if self.jcalc == -1:
                status = self._fresh_matrix()
            elif self.jcalc == 1 and not (self.has_i2 and self._s_fresh):
                # a matrix from an earlier step: the rate factor s it left is not trusted for a
                # first-iteration acceptance (bondflow): where the Jacobian changed since (an
                # exponential diode law), the old matrix gives small corrections that a carried-over
                # small s would accept although the residual is not solved. With index-2 variables a
                # rate measured on the step just before (same matrix, same cj) is kept for one step:
                # there a stale matrix often diverges on the second iteration after a good first one
                self.s = 100.0
            if status == CONVERGED:
                status = self._newton(pnorm)
            if trace is not None:
                entry.update(status=status, iters=self.nni - entry["nni"], s_out=self.s, measured=self._s_fresh,
                             why=self._why)
                trace.append(entry)
            if status == NOT_CONVERGED and (self.jcalc == 1 or (self.jcalc == 0 and self.cj != self.cjold)):
                self.jcalc = -1
                continue
            break
        return status

    def _fresh_matrix(self) -> int:
        """A new iteration matrix at the prediction and its LU: CONVERGED (go on to Newton),
        NOT_CONVERGED (the residual is not finite) or SINGULAR."""
        bad = self._v_not_finite()
        if bad:
            self._why = "residual not finite"
            self.dominant = [(name, inf) for name in bad]
            status = NOT_CONVERGED
        else:
            self.nje += 1
            self.nlu += 1
            self.jcalc = 0
            self.cjold = self.cj
            self.s = 100.0
            ok = self._v_new_matrix(self._t_new, self.cj)
            status = CONVERGED if ok else SINGULAR
            if not ok:
                self._why = "singular iteration matrix"
        return status

    def _newton(self, pnorm: float) -> int:
        """The Newton iterations from the residual at the prediction (``pnorm``: its weighted norm):
        CONVERGED or NOT_CONVERGED (``_why`` says why)."""
        self._s_fresh = False
        scale = 2.0 / (1.0 + self.cj / self.cjold)
        stol = 100.0 * UROUND * pnorm
        # the corrector's equations are linear and the matrix is theirs: one iteration solves them
        exact_now = self._exact_newton and scale == 1.0
        m = 0
        oldnrm = 1.0
        status = CONVERGED
        while True:
            self.nni += 1
            delnrm = self._v_newton(scale, self.cj)
            if not delnrm < inf:  # (delnrm >= 0: not finite)
                bad = self._v_not_finite()
                if bad:
                    self._why = "residual not finite"
                    self.dominant = [(name, inf) for name in bad]
                else:
                    self._why = "Newton correction not finite"
                    self._v_note_correction()
                status = NOT_CONVERGED
                break
            if delnrm <= stol or exact_now:
                break
            if m == 0:
                oldnrm = delnrm
            else:
                rate = delnrm / oldnrm if m == 1 else (delnrm / oldnrm) ** (1.0 / m)
                if rate > MAX_RATE and self.jcalc == 0 and delnrm <= ROUNDOFF_NEWTON and oldnrm <= ROUNDOFF_NEWTON:
                    break  # roundoff, with a matrix made at this very point (ROUNDOFF_NEWTON)
                if (self.jcalc == 1 and rate > STALE_MAX_RATE) or rate > MAX_RATE:
                    self._why = (f"slow with a matrix from an earlier step, rate {rate:.2f}"
                                 if self.jcalc == 1 and rate > STALE_MAX_RATE else f"diverging, rate {rate:.2f}")
                    self._v_note_correction()
                    status = NOT_CONVERGED
                    break
                self.s = rate / (1.0 - rate)
                self._s_fresh = True
            if self.s * delnrm <= NEWTON_TOL:
                break
            m += 1
            if m >= MAX_NEWTON:
                self._why = f"no convergence in {MAX_NEWTON} iterations"
                self._v_note_correction()
                status = NOT_CONVERGED
                break
            self.nre += 1
            self._v_residual(self._t_new)
        return status

    def _estimate_errors(self) -> None:
        """Block 400: the local error estimates of orders k, k-1 and k-2 from the correction e and the
        history; sets ``_err`` (the test's weighted error), ``_knew`` (k, or k-1 where the lower order's
        error is smaller) and its estimate ``_est``, and ``_terk``, ``_terkm1`` for the order choice."""
        k = self.k
        sigma = self.sigma
        enorm, enorm1 = self._v_error_norms(k)
        erk = sigma[k] * enorm
        self._terk = (k + 1) * erk
        self._est = erk
        self._knew = k
        self._terkm1 = 0.0
        if k > 1:
            erkm1 = sigma[k - 1] * enorm1
            self._terkm1 = k * erkm1
            if k > 2:
                if self._terkm1 <= self._terk:  # (terkm2 matters only then)
                    enorm2 = self._v_error_norm2(k)
                    terkm2 = (k - 1) * (sigma[k - 2] * enorm2)
                    if not terkm2 > self._terk:  # (max(terkm1, terkm2) <= terk)
                        self._knew, self._est = k - 1, erkm1
            elif self._terkm1 <= 0.5 * self._terk:
                self._knew, self._est = k - 1, erkm1
        self._err = self._ck * enorm

    def _accept(self) -> None:
        """Blocks 500-595 for a step that passed: the counters, the next order and step, phi updated
        with the correction, the new point's weights; the auto error filter's check."""
        kdiff = self.k - self.kold
        self.kold = self.k
        self.hold = self.h
        self.nst += 1
        if self._i2_relax > 0:
            self._i2_relax -= 1
        if self.jcalc == 0:
            self.jcalc = 1
        if self._knew == self.k - 1 or self.k == self.max_order:
            self.phase = 1
        hnew = self._next_order_and_step(kdiff)
        if self.fixed_step:
            self.k, hnew = self.kold, self.h
        self.h = hnew
        self.t = self._t_new
        self.h_used = self.hold
        self.k_used = self.kold
        self._v_accept(self.kold)
        if self._filter_auto and not self.error_filter:
            self._etf_avg += AUTO_FILTER_GAIN * ((self._nef if self._nef < 1 else 1) - self._etf_avg)
            if self._etf_avg > AUTO_FILTER_RATE and self.nst > AUTO_FILTER_AFTER:
                # from the next step on, whose matrix is made afresh (with dF/dy' for the filter)
                self.error_filter, self.filter_from, self.jcalc = True, self._t_new, -1

    def _next_order_and_step(self, kdiff: int) -> float:
        """DASSL's order and step selection after a successful step at order ``k`` (sets ``k`` to the
        next order); returns the next step size."""
        k = self.k
        kp1 = k + 1
        hnew = self.h
        if self.phase == 0:
            # start-up: raise the order and double the step
            self.k = kp1
            hnew = 2.0 * self.h
        else:
            newk = k
            est = self._est
            if self._knew == k - 1:
                newk = k - 1  # (est is already erkm1)
            elif k != self.max_order and not (kp1 >= self.ns or kdiff == 1):
                enormp1 = self._v_error_norm_up(kp1)
                erkp1 = enormp1 / (k + 2)
                terkp1 = (k + 2) * erkp1
                if k == 1:
                    if terkp1 < 0.5 * self._terk:
                        newk, est = kp1, erkp1
                elif self._terkm1 <= (terkp1 if terkp1 < self._terk else self._terk):
                    newk, est = k - 1, self._terkm1 / k
                elif not terkp1 >= self._terk:
                    newk, est = kp1, erkp1
            self.k = newk
            r = (2.0 * est + 1e-4) ** (-1.0 / (newk + 1))
            if r >= GROW_MAX:
                hnew = 2.0 * self.h
            elif r <= 1.0:
                r = r if r < SHRINK_MAX else SHRINK_MAX
                hnew = self.h * (r if r > SHRINK_MIN else SHRINK_MIN)
        return hnew

    def _reject(self, status: int) -> int:
        """Block 600 for an attempt that failed: the history restored, h cut (the order lowered after
        error-test failures); OK to try again, or the FAIL_* code when the step is given up."""
        k = self.k
        kp1 = k + 1
        code = OK
        self.phase = 1
        if self.ns < kp1:
            self._v_unscale(self.ns, kp1)
        psi = self.psi
        for i in range(1, kp1):
            psi[i - 1] = psi[i] - self.h
        if status == CONVERGED:
            # error-test failure
            self.netf += 1
            self._nef += 1
            self._v_note_error()
            if self._nef == 1:
                self._err_first, self._h_first = self._err, self.h
                self.k = self._knew
                r = ETF_SAFETY * (2.0 * self._est + 1e-4) ** (-1.0 / (self._knew + 1))
                r = max(ETF_MIN, min(ETF_MAX, r))
            else:
                self.k = self._knew if self._nef == 2 else 1
                r = 0.25
            self.h = self.h * r
            if abs(self.h) < self._hmin:
                self.message = (f"error test failed repeatedly (weighted error {self._err:.3g}) and the step "
                                f"size {abs(self.h):.3g} fell below the minimum {self._hmin:.3g}")
                if self._err >= 0.5 * self._err_first:
                    # the estimate did not fall with h: rounding, not truncation error
                    self.message += (f"; the error estimate did not fall as the step was cut from "
                                     f"{abs(self._h_first):.3g} s: it is rounding, not truncation error, in the "
                                     "variables named below, held to an atol below the rounding of their "
                                     "equations' terms (loosen atol for them)")
                code = FAIL_ERROR_TEST
        elif status == SINGULAR:
            self._nsf += 1
            self.ncfn += 1
            self.h = self.h * 0.25
            self.jcalc = -1
            if self._nsf >= MAX_SINGULAR or abs(self.h) < self._hmin:
                self.message = f"the iteration matrix dF/dy + {self.cj:.3g} dF/dy' is singular"
                code = FAIL_SINGULAR
        else:
            self._ncf += 1
            self.ncfn += 1
            if self.has_i2 and self._i2_relax == 0:
                dominant = self.dominant
                if dominant and self.i2[self.names.index(dominant[0][0])]:
                    self._i2_relax = I2_RELAX_STEPS
            self.h = self.h * CONV_FAIL_FACTOR
            self.jcalc = -1
            if self._ncf >= MAX_CONV_FAILS or abs(self.h) < self._hmin:
                reason = "the Newton iteration failed to converge" + (f" {self._ncf} times" if self._ncf > 1 else "")
                if abs(self.h) < self._hmin:
                    reason += f" and the step size fell below the minimum {self._hmin:.3g}"
                self.message = reason + (f" ({self._why})" if self._why else "")
                code = FAIL_CONVERGENCE
        return code
