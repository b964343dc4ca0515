"""The step's rules, written once: DASSL's DDASTP (Brenan, Campbell & Petzold 1996, ch. 5) with
bondflow's additions, as the source of :meth:`BDF._steps`, expanded for each stepper.

A line ``@name args`` of :data:`TEMPLATE` is a vector operation: the numpy stepper
(:class:`bondflow.solver.bdf.BDF`) expands it into a call of one of its ``_v_*`` methods
(:data:`bondflow.solver.bdf.NUMPY_OPS`), the stepper for small systems
(:mod:`bondflow.solver.unrolled`) into straight-line code on Python floats held in local
variables. The rest, the rules, is the same text for both, so they take the same steps.

The method's state (t, h, the order, the counters, ...) lives in local variables while
``_steps`` runs, and goes back to the attributes of the stepper when it returns: at small n an
attribute costs about as much as the arithmetic it feeds. ``_steps(t_out, count)`` takes up to
``count`` accepted steps, stopping at the first that reaches ``t_out``; ``BDF.step`` takes one.
"""

from __future__ import annotations

from collections.abc import Callable

#: ``{...}`` are not format fields here; macros are lines that start with "@".
TEMPLATE = '''
def _steps(self, t_out, count):
    psi, alpha, beta, gamma, sigma = self.psi, self.alpha, self.beta, self.gamma, self.sigma
    hmax, t_stop, maxord = self.hmax, self.t_stop, self.max_order
    has_i2, fixed, exact = self.has_i2, self.fixed_step, self._exact_newton
    t = self.t; h = self.h; k = self.k; kold = self.kold; hold = self.hold; ns = self.ns
    phase = self.phase; jcalc = self.jcalc; cj_now = self.cj; cjold = self.cjold; s = self.s
    s_fresh = self._s_fresh; i2_relax = self._i2_relax
    alpha0, ck, coef_k = self._alpha0, self._ck, self._coef_k
    nst = self.nst; nre = self.nre; nni = self.nni; netf = self.netf; ncfn = self.ncfn
    nje = self.nje; nlu = self.nlu
    filter_auto = self._filter_auto; etf_avg = self._etf_avg
    stop_tol = 4 * UROUND * abs(t_stop)
    h_used = self.h_used; k_used = self.k_used
    code = 0
    why = ""
    trace = self.corrector_trace
    @load
    # (finally: an interrupt or an exception from the model leaves the state of the last accepted
    # step and the counters in the attributes, for the results and their message)
    try:
        while count > 0 and t < t_out:
            count -= 1
            ncf = nef = nsf = 0
            # DASSL: 4 uround max(|t|, |tout|); relative to t alone here (t_stop
            # may be far away; IDA only asks that t + h != t)
            # (comparisons written out where min() and max() would be called: a call of either costs
            # ~0.1 us, as much as five lines of the rules; each line picks what the call would)
            hmin = 4.0 * UROUND * abs(t)
            if 1e-280 > hmin:
                hmin = 1e-280
            while True:
                # keep within max_step and do not pass t_stop
                if abs(h) > hmax:
                    h = copysign(hmax, h)
                if (t + h - t_stop) * h > 0 or abs(t_stop - t - h) <= stop_tol:
                    h = t_stop - t
                if abs(h) < hmin:
                    self.message = f"step size {abs(h):.3g} fell below the minimum {hmin:.3g}"
                    code = FAIL_HMIN
                    break
                if kold == 0:
                    # first step: phi_1 = h y' and psi_1 = h follow every change of h (DASSL)
                    @first h
                    psi[0] = h
                kp1 = k + 1
                # --- coefficients (DDASTP block 200) ---
                if h != hold or k != kold:
                    ns = 0
                ns += 1
                if kold + 2 < ns:
                    ns = kold + 2
                if kp1 >= ns:
                    beta[0] = alpha[0] = sigma[0] = 1.0
                    gamma[0] = 0.0
                    @coefficients k
                    @gamma k
                alphas = ALPHAS[k]
                if kp1 >= ns or k != coef_k:
                    # (alpha changes only with the coefficients above)
                    alpha0 = -sum(alpha[:k])
                    ck = abs(alpha[k] + alphas - alpha0)
                    if alpha[k] > ck:
                        ck = alpha[k]
                    coef_k = k
                cj = -alphas / h
                # DASSL: a rate estimate is only trusted for the cj it was made with
                if cj != cj_now:
                    s = 100.0
                cj_now = cj
                ratio = cj / cjold
                if ratio < CJ_LO or ratio > CJ_HI:
                    jcalc = -1
                if ns < kp1:
                    @scale ns kp1
                t_new = t + h
                if has_i2:
                    # error-test weights: INDEX2 variables excluded (weights kept by _set_weights) or
                    # scaled by h; Newton-test weights: an index-2 variable's correction d moves the
                    # differential ones by about h d (its Newton correction grows like 1/h while theirs
                    # does not), so after a Newton failure it dominated it is weighed times h
                    @i2_weights h NEWTON_I2_SCALE and i2_relax > 0
                # --- predict and correct (blocks 300-375) ---
                while True:
                    @predict k
                    # modified Newton on F(t, y, yp) = 0 with yp = yp_pred + cj (y - y_pred);
                    # status 0 converged, 1 not converged, 2 singular matrix
                    why = ""
                    status = 0
                    if trace is not None:
                        entry = {"t": t_new, "cj": cj, "jcalc": jcalc, "cjold": cjold, "s_in": s, "fresh": s_fresh,
                                 "nni": nni}
                    nre += 1
                    @residual t_new
                    if jcalc == -1:
                        # (otherwise a non-finite residual shows up as a non-finite correction norm)
                        @not_finite bad
                        if bad:
                            why = "residual not finite"
                            @dominant_names bad
                            status = 1
                        else:
                            nje += 1
                            nlu += 1
                            jcalc = 0
                            cjold = self.cjold = cj
                            s = 100.0
                            @new_matrix ok t_new cj
                            if not ok:
                                why = "singular iteration matrix"
                                status = 2
                    elif jcalc == 1 and not (has_i2 and s_fresh):
                        # a matrix from an earlier step: the rate estimate s it left is not trusted for
                        # a first-iteration acceptance (bondflow; docs/solver.md): where the Jacobian has
                        # changed since (an exponential diode or transistor law), the old matrix gives
                        # small corrections that a carried-over small s accepted although the residual
                        # was not solved. With index-2 variables, a rate measured on the step just before
                        # (same matrix, same cj) is kept for this one step: there a stale matrix often
                        # diverges on the second iteration where the first correction was good, and each
                        # such failure costs a new LU
                        s = 100.0
                    if status == 0:
                        s_fresh = False
                        scale = 2.0 / (1.0 + cj / cjold)
                        stol = 100.0 * UROUND * pnorm
                        # (exact: the corrector's equations are linear and the matrix is theirs)
                        exact_now = exact and scale == 1.0
                        m = 0
                        oldnrm = 1.0
                        while True:
                            nni += 1
                            @newton delnrm scale cj
                            if not delnrm < inf:  # (delnrm >= 0: not finite)
                                @not_finite bad
                                if bad:
                                    why = "residual not finite"
                                    @dominant_names bad
                                else:
                                    why = "Newton correction not finite"
                                @dominant_correction
                                status = 1
                                break
                            if delnrm <= stol or exact_now:
                                break
                            if m == 0:
                                oldnrm = delnrm
                            else:
                                rate = delnrm / oldnrm if m == 1 else (delnrm / oldnrm) ** (1.0 / m)
                                if rate > MAX_RATE and jcalc == 0 and max(delnrm, oldnrm) <= ROUNDOFF_NEWTON:
                                    # corrections that stop shrinking far below the tolerance, with a
                                    # matrix made at this very point: roundoff, not divergence (bondflow;
                                    # a variable that is a small difference of large ones, e.g. a bridge
                                    # current near zero, carries roundoff of eps times the large ones,
                                    # above a tight atol; the iteration has converged)
                                    break
                                if jcalc == 1 and rate > STALE_MAX_RATE:
                                    why = f"slow with a matrix from an earlier step, rate {rate:.2f}"
                                    @dominant_correction
                                    status = 1
                                    break  # (the step loop redoes the step with a fresh matrix)
                                if rate > MAX_RATE:
                                    why = f"diverging, rate {rate:.2f}"
                                    @dominant_correction
                                    status = 1
                                    break
                                s = rate / (1.0 - rate)
                                s_fresh = True
                            if s * delnrm <= NEWTON_TOL:
                                break
                            m += 1
                            if m >= MAX_NEWTON:
                                why = f"no convergence in {MAX_NEWTON} iterations"
                                @dominant_correction
                                status = 1
                                break
                            nre += 1
                            @residual t_new
                    if trace is not None:
                        entry.update(status=status, iters=nni - entry["nni"], s_out=s, measured=s_fresh, why=why)
                        trace.append(entry)
                    if status == 1 and (jcalc == 1 or (jcalc == 0 and cj != cjold)):
                        # a matrix from an earlier step, or made at this point for the cj of an attempt
                        # that failed its error test: redo the step with a fresh one before cutting h
                        # (bondflow; DASSL cuts h by 4 here, and the scale 2/(1 + cj/cjold) does not
                        # rescale an index-2 block: the flexible four-bar at rtol 10^-3.5 and 10^-5.5
                        # fell from such a cut into a cascade of tiny steps, 239 and 544 steps -> 26, 208)
                        jcalc = -1
                        continue
                    break
                if status == 0:
                    # --- error estimates at orders k, k-1, k-2 (block 400) ---
                    @error_norms enorm enorm1 k
                    erk = sigma[k] * enorm
                    terk = (k + 1) * erk
                    est = erk
                    knew = k
                    terkm1 = 0.0
                    erkm1 = 0.0
                    if k > 1:
                        erkm1 = sigma[k - 1] * enorm1
                        terkm1 = k * erkm1
                        if k > 2:
                            # (terkm2 matters only when terkm1 <= terk)
                            if terkm1 <= terk:
                                @error_norm2 enorm2 k
                                erkm2 = sigma[k - 2] * enorm2
                                terkm2 = (k - 1) * erkm2
                                if not terkm2 > terk:  # (max(terkm1, terkm2) <= terk, as terkm1 <= terk)
                                    knew, est = k - 1, erkm1
                        elif terkm1 <= 0.5 * terk:
                            knew, est = k - 1, erkm1
                    err = ck * enorm
                    if err <= 1.0 or fixed:
                        # --- accept: order and step for the next step, update phi (blocks 500-595) ---
                        kdiff = k - kold
                        kold = k
                        hold = h
                        nst += 1
                        if i2_relax > 0:
                            i2_relax -= 1
                        if jcalc == 0:
                            jcalc = 1
                        hnew = h
                        if knew == k - 1 or k == maxord:
                            phase = 1
                        if phase == 0:
                            # start-up: raise the order and double the step
                            k = kp1
                            hnew = 2.0 * h
                        else:
                            newk = k
                            if knew == k - 1:
                                newk = k - 1  # est is already erkm1
                            elif k != maxord and not (kp1 >= ns or kdiff == 1):
                                @error_norm_up enormp1 kp1
                                erkp1 = enormp1 / (k + 2)
                                terkp1 = (k + 2) * erkp1
                                if k == 1:
                                    if terkp1 < 0.5 * terk:
                                        newk, est = kp1, erkp1
                                elif terkm1 <= (terkp1 if terkp1 < terk else terk):
                                    newk, est = k - 1, terkm1 / k
                                elif not (terkp1 >= terk or k == maxord):
                                    newk, est = kp1, erkp1
                            k = newk
                            r = (2.0 * est + 1e-4) ** (-1.0 / (newk + 1))
                            if r >= GROW_MAX:
                                hnew = 2.0 * h
                            elif r <= 1.0:
                                r = r if r < SHRINK_MAX else SHRINK_MAX
                                hnew = h * (r if r > SHRINK_MIN else SHRINK_MIN)
                        if fixed:
                            k, hnew = kold, h
                        h = hnew
                        t = t_new
                        h_used = hold
                        k_used = kold
                        @accept kold
                        if filter_auto and not self.error_filter:
                            etf_avg += AUTO_FILTER_GAIN * ((nef if nef < 1 else 1) - etf_avg)
                            if etf_avg > AUTO_FILTER_RATE and nst > AUTO_FILTER_AFTER:
                                # from the next step on; its matrix is made afresh, with dF/dy' for the filter
                                self.error_filter, self.filter_from, jcalc = True, t_new, -1
                                @filter_changed
                        break
                # --- failure: restore the history (block 600) ---
                phase = 1
                if ns < kp1:
                    @unscale ns kp1
                for i in range(1, kp1):
                    psi[i - 1] = psi[i] - h
                if status == 0:
                    # error-test failure
                    netf += 1
                    nef += 1
                    @dominant_error
                    if nef == 1:
                        k = knew
                        r = ETF_SAFETY * (2.0 * est + 1e-4) ** (-1.0 / (knew + 1))
                        r = max(ETF_MIN, min(ETF_MAX, r))
                    elif nef == 2:
                        k = knew
                        r = 0.25
                    else:
                        k = 1
                        r = 0.25
                    h = h * r
                    if abs(h) < hmin:
                        self.message = (f"error test failed repeatedly (weighted error {err:.3g}) and the step size "
                                        f"{abs(h):.3g} fell below the minimum {hmin:.3g}")
                        code = FAIL_ERROR_TEST
                        break
                elif status == 2:
                    nsf += 1
                    ncfn += 1
                    h = h * 0.25
                    jcalc = -1
                    if nsf >= MAX_SINGULAR or abs(h) < hmin:
                        self.message = f"the iteration matrix dF/dy + {cj:.3g} dF/dy' is singular"
                        code = FAIL_SINGULAR
                        break
                else:
                    ncf += 1
                    ncfn += 1
                    @dominant_now
                    if has_i2 and self.dominant and i2_relax == 0 and \\
                            self.i2[self.names.index(self.dominant[0][0])]:
                        i2_relax = I2_RELAX_STEPS
                    h = h * CONV_FAIL_FACTOR
                    jcalc = -1
                    if ncf >= MAX_CONV_FAILS or abs(h) < hmin:
                        reason = "the Newton iteration failed to converge" + (
                            f" {ncf} times" if ncf > 1 else "") + (
                            "" if abs(h) >= hmin else f" and the step size fell below the minimum {hmin:.3g}")
                        self.message = reason + (f" ({why})" if why else "")
                        code = FAIL_CONVERGENCE
                        break
            if code:
                break
    finally:
        @store
        @dominant_now
        self.t = t; self.h = h; self.k = k; self.kold = kold; self.hold = hold; self.ns = ns
        self.phase = phase; self.jcalc = jcalc; self.cj = cj_now; self.cjold = cjold; self.s = s
        self._s_fresh = s_fresh; self._i2_relax = i2_relax
        self._alpha0, self._ck, self._coef_k = alpha0, ck, coef_k
        self.nst = nst; self.nre = nre; self.nni = nni; self.netf = netf; self.ncfn = ncfn
        self.nje = nje; self.nlu = nlu
        self.h_used = h_used; self.k_used = k_used
        self._newton_why = why
        self._etf_avg = etf_avg
    return code
'''


#: DDASTP block 200 for i = 1..k: psi, beta, alpha, sigma, gamma of the new step (h, the order k);
#: the numpy stepper's ``@coefficients k`` (the stepper for small systems writes it out for each order,
#: the same operations in the same order: ~0.1 us less for each i)
COEFFICIENTS = """temp1 = h
for i in range(1, k + 1):
    temp2 = psi[i - 1]
    psi[i - 1] = temp1
    beta[i] = beta[i - 1] * psi[i - 1] / temp2
    temp1 = temp2 + h
    alpha[i] = h / temp1
    sigma[i] = i * sigma[i - 1] * alpha[i]
    gamma[i] = gamma[i - 1] + alpha[i - 1] / h
psi[k] = temp1"""


def coefficients_written_out(k: int) -> list[str]:
    """:data:`COEFFICIENTS` for order k as straight-line code (the chain in locals)."""
    out = ["temp1 = h"]
    for i in range(1, k + 1):
        prev = lambda name, first: first if i == 1 else f"{name}{i - 1}"  # noqa: E731
        out += [f"temp2 = psi[{i - 1}]; psi[{i - 1}] = temp1",
                f"be{i} = beta[{i}] = {prev('be', '1.0')} * temp1 / temp2",
                "temp1 = temp2 + h",
                f"al{i} = alpha[{i}] = h / temp1",
                f"si{i} = sigma[{i}] = {i} * {prev('si', '1.0')} * al{i}",
                f"ga{i} = gamma[{i}] = {prev('ga', '0.0')} + {prev('al', '1.0')} / h"]
    return [*out, f"psi[{k}] = temp1"]


def expand(ops: dict[str, Callable[..., list[str]]]) -> str:
    """:data:`TEMPLATE` with every ``@name args`` line replaced by the lines ``ops[name](*args)``,
    each indented as the macro was."""
    out: list[str] = []
    for line in TEMPLATE.splitlines():
        code = line.lstrip()
        if not code.startswith("@"):
            out.append(line)
            continue
        indent = line[: len(line) - len(code)]
        name, *args = code[1:].split()
        out += [indent + s for s in ops[name](*args)]
    return "\n".join(out) + "\n"
