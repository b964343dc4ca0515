"""Adapters that run a bondflow reference DAE with peer solvers.

Peers (optional, none of them a dependency of the core or of its tests):

- SUNDIALS IDA through scikit-sundae (``pip install scikit-sundae``): the same
  Python residual as bondflow's solver, with the problem's analytic iteration
  matrix dF/dy + c dF/dy' (dense LU below ``SPARSE_FROM`` unknowns, SuperLU_MT
  above) or IDA's own finite differences;
- CasADi's IDAS (``pip install casadi``): the residual rebuilt symbolically in
  CasADi SX in semi-explicit form x' = f(t, x, z), 0 = g(t, x, z) (see
  ``casadi_form``), compiled by CasADi, Jacobian by algorithmic differentiation;
- scipy's BDF and Radau on the problem's ``ode_form()`` where it has one.

Every adapter returns a :class:`PeerResult` (success, message, y at the end,
steps, failed steps, residual evaluations, Jacobians, LU factorisations
where the peer reports them, wall time). Run ``python benchmarks/peers.py -h``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable

import numpy as np

try:  # let the script run from a checkout without installing the core and the test set
    import bondflow  # noqa: F401
    import bondflow_testset  # noqa: F401
except ImportError:  # pragma: no cover
    for _p in ("core", "testset/src"):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / _p))

from bondflow.dae import DIFFERENTIAL, INDEX2, fast_paths
from bondflow.solver.linear import DenseIterationMatrix
from bondflow_testset import CarAxis, Pendulum, RCLadder, Robertson, SliderCrank, Transistor, mescd, scd

#: IDA: use the sparse direct solver (SuperLU_MT) from this many unknowns on;
#: below it, dense LU is much faster (measured: Robertson 0.6 s sparse, 0.04 s dense).
SPARSE_FROM = 100
#: atol given to index-2 variables to keep them out of IDA's error test when the
#: binding offers no IDASetSuppressAlg (scikit-sundae 1.2 does not).
EXCLUDED_ATOL = 1e10


@dataclass
class PeerResult:
    """One run of one peer on one problem at one tolerance.

    ``y``: the DAE's full state (n,) at ``t`` (the last time reached) or None.
    Counters are None where the peer does not report them. ``wall``: seconds,
    build (CasADi: symbolic build and code generation) excluded, in ``build``.
    """

    solver: str
    problem: str
    rtol: float
    atol: float | np.ndarray
    success: bool
    message: str
    t: float = math.nan
    y: np.ndarray | None = None
    steps: int | None = None
    failed_steps: int | None = None
    nre: int | None = None
    nje: int | None = None
    nlu: int | None = None
    wall: float = math.nan
    build: float = 0.0
    scd: float | None = None
    mescd: float | None = None
    #: scd over the reference's DIFFERENTIAL variables only (e.g. the car axis
    #: positions and velocities, without the index-2 multipliers)
    scd_diff: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def row(self) -> dict[str, Any]:
        """A flat dict for tables (no arrays)."""
        row = {k: getattr(self, k) for k in ("solver", "problem", "rtol", "success", "steps", "failed_steps",
                                             "nre", "nje", "nlu", "scd", "mescd", "scd_diff", "wall", "build",
                                             "message")}
        row["drift"] = self.extra.get("drift")
        return row


def _drift(problem: Any, t: float, y: np.ndarray) -> float | None:
    """Position-level constraint drift at the end, for the problems that define it."""
    if hasattr(problem, "drift"):
        return float(problem.drift(y))
    if hasattr(problem, "position_drift"):
        return float(problem.position_drift(t, y))
    if hasattr(problem, "position_constraints"):
        return float(np.max(np.abs(problem.position_constraints(t, y))))
    return None


def _score(problem: Any, res: PeerResult, rtol: float, atol: Any) -> PeerResult:
    if res.y is not None and np.all(np.isfinite(res.y)):
        d = _drift(problem, res.t, res.y)
        if d is not None:
            res.extra["drift"] = d
    ref = getattr(problem, "reference", None)
    if res.y is not None and ref is not None and abs(res.t - ref.t_end) <= 1e-9 * max(1.0, abs(ref.t_end)):
        yr = ref.select(res.y)
        res.scd = scd(yr, ref.y)
        a = np.asarray(atol, dtype=float)
        a = a[ref.indices] if a.ndim else a
        res.mescd = mescd(yr, ref.y, rtol, a)
        res.extra["max_abs_err"] = float(np.max(np.abs(yr - ref.y)))
        dmask = problem.kinds[ref.indices] == DIFFERENTIAL
        if np.any(dmask):
            res.scd_diff = scd(yr[dmask], ref.y[dmask])
    return res


def _t_end(problem: Any, t_end: float | None) -> float:
    if t_end is not None:
        return float(t_end)
    ref = getattr(problem, "reference", None)
    if ref is not None:
        return float(ref.t_end)
    return float(problem.t_end)


# ---------------------------------------------------------------------------------------
# SUNDIALS IDA through scikit-sundae
# ---------------------------------------------------------------------------------------
def run_ida(problem: Any, rtol: float, atol: float | np.ndarray, *, t_end: float | None = None,
            jacobian: str = "analytic", linsolver: str = "auto", exclude_index2: bool = True,
            max_steps: int | None = None, max_order: int = 5) -> PeerResult:
    """SUNDIALS IDA (scikit-sundae) on ``problem``'s own residual.

    ``jacobian``: "analytic" (the problem's own Jacobians: dense below
    SPARSE_FROM unknowns, see below; else its sparse ``jacobian(t, y, yp, c)``)
    or "fd" (IDA's difference quotients). ``exclude_index2``: give INDEX2 variables
    atol = EXCLUDED_ATOL (scikit-sundae exposes no IDASetSuppressAlg).
    Without ``max_steps``: one ``solve`` over [t0, t_end] (scikit-sundae then
    steps with IDA_ONE_STEP in its compiled loop and keeps every step, so the
    outputs count the steps; a Python loop of ``step`` calls adds ~14 us a step
    to IDA's time, 20 % on Robertson). With ``max_steps``: that Python loop,
    stopped after max_steps steps (IDA's own max_num_steps counts per call,
    and every call of the compiled loop is one step, so it caps nothing); for
    runs expected to crawl, whose steps cost milliseconds;
    the dense Jacobian is assembled as bondflow's dense LU assembles it
    (:class:`bondflow.solver.linear.DenseIterationMatrix`); scikit-sundae reports
    nfev (IDAGetNumResEvals) and njev; IDA factors the matrix at every
    Jacobian evaluation, so nlu = njev; failed steps are not exposed.
    """
    import sksundae  # noqa: PLC0415 - optional peer

    name = type(problem).__name__
    tf = _t_end(problem, t_end)
    n = problem.n
    atol_v = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).copy()
    if exclude_index2:
        atol_v[problem.kinds == INDEX2] = EXCLUDED_ATOL
    alg = [int(i) for i in np.flatnonzero(problem.kinds != DIFFERENTIAL)]
    opts: dict[str, Any] = dict(rtol=rtol, atol=atol_v, max_num_steps=max_steps or 500_000, max_order=max_order)
    if alg:
        opts["algebraic_idx"] = alg
    sparse = linsolver == "sparse" or (linsolver == "auto" and n >= SPARSE_FROM)

    on_floats = fast_paths(problem).residual_floats  # (cheaper where offered)
    if on_floats is None:
        def resfn(t, y, yp, res):  # noqa: ANN001
            res[:] = problem.residual(t, y, yp)
    else:
        def resfn(t, y, yp, res):  # noqa: ANN001
            res[:] = on_floats(float(t), y.tolist(), yp.tolist())

    if jacobian == "analytic":
        if sparse:
            opts.update(linsolver="sparse", sparsity=problem.iteration_pattern())

            def jacfn(t, y, yp, res, cj, JJ):  # noqa: ANN001
                JJ[:] = problem.jacobian(t, y, yp, cj).data
        else:
            opts["linsolver"] = "dense"
            dense = DenseIterationMatrix(problem)  # the same assembly as bondflow's dense LU

            def jacfn(t, y, yp, res, cj, JJ):  # noqa: ANN001
                JJ[:, :] = dense(t, y, yp, cj)
        opts["jacfn"] = jacfn
    elif jacobian == "fd":
        opts["linsolver"] = "dense"
    else:
        raise ValueError(f"jacobian must be 'analytic' or 'fd', got {jacobian!r}")

    import warnings  # noqa: PLC0415

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = sksundae.ida.IDA(resfn, **opts)
    ok, msg, r, steps = True, "", None, None
    y0, yp0 = np.asarray(problem.y0, float), np.asarray(problem.yp0, float)
    try:
        if max_steps is None:
            # tspan of two points: IDA_ONE_STEP in scikit-sundae's compiled loop, which keeps every step
            r = solver.solve([problem.t0, tf], y0, yp0)
            ok, msg = bool(r.success), str(r.message)
        else:
            solver.init_step(problem.t0, y0, yp0)
            steps = 0
            while True:
                r = solver.step(tf, method="onestep", tstop=tf)
                if not r.success:
                    ok, msg = False, str(r.message)
                    break
                steps += 1
                if r.t >= tf:
                    msg = str(r.message)
                    break
                if steps >= max_steps:
                    ok, msg = False, f"stopped after max_steps = {max_steps}"
                    break
    except Exception as exc:  # noqa: BLE001 - a peer failure is a result
        ok, msg = False, f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    res = PeerResult(f"IDA (scikit-sundae, {jacobian} J{', sparse' if sparse and jacobian == 'analytic' else ''})",
                     name, rtol, atol, ok, msg)
    res.wall = wall
    if r is not None:
        res.t = float(np.atleast_1d(r.t)[-1])
        res.y = np.array(r.y, dtype=float).reshape(-1, n)[-1]
        res.nre, res.nje = int(r.nfev), int(r.njev)
        res.nlu = res.nje
        res.steps = len(np.atleast_1d(r.t)) - 1 if steps is None else steps  # (solve: one output a step)
    return _score(problem, res, rtol, atol)


# ---------------------------------------------------------------------------------------
# CasADi IDAS
# ---------------------------------------------------------------------------------------
@dataclass
class CasadiForm:
    """A semi-explicit form x' = ode(t, x, z), 0 = alg(t, x, z) of a problem.

    ``x0`` (nx,), ``z0`` (nz,); ``to_y(x, z)`` -> the DAE's y (n,);
    ``atol_xz(atol)`` maps the DAE's atol (n,) to x and z; ``index2``:
    whether z holds index-2 variables (then no IDACalcIC, suppress z in the
    error test)."""

    x: Any
    z: Any
    t: Any
    ode: Any
    alg: Any
    x0: np.ndarray
    z0: np.ndarray
    to_y: Callable[[np.ndarray, np.ndarray], np.ndarray]
    atol_xz: Callable[[np.ndarray], np.ndarray]
    index2: bool = False


def casadi_form(problem: Any) -> CasadiForm:
    """Per-problem semi-explicit CasADi forms (Robertson, Pendulum,
    Transistor, RCLadder), else a generic form from ``casadi_residual`` with
    x = the differential variables and z = (their derivatives, the others)."""
    import casadi as ca  # noqa: PLC0415

    t = ca.SX.sym("t")
    if isinstance(problem, Robertson):
        x, z = ca.SX.sym("x", 2), ca.SX.sym("z", 1)
        y = ca.vertcat(x, z)
        r = problem.casadi_residual(t, y, ca.vertcat(0, 0, 0))
        # F_i = y_i' + (...): ode = -(F_i at y' = 0)
        return CasadiForm(x, z, t, ca.vertcat(-r[0], -r[1]), r[2], problem.y0[:2], problem.y0[2:],
                          lambda xv, zv: np.r_[xv, zv], lambda a: a)
    if isinstance(problem, Pendulum):
        x, z = ca.SX.sym("x", 4), ca.SX.sym("z", 1)
        m, g = problem.m, problem.g
        ode = ca.vertcat(x[2], x[3], -z[0] * x[0] / m, -z[0] * x[1] / m - g)
        alg = x[0] * x[2] + x[1] * x[3]
        return CasadiForm(x, z, t, ode, alg, problem.y0[:4], problem.y0[4:],
                          lambda xv, zv: np.r_[xv, zv], lambda a: a, index2=True)
    if isinstance(problem, Transistor):
        # states a = U2 - U1, U3, b = U5 - U4, U6, c = U8 - U7; algebraic z = (U1, U4, U7):
        # rows 1, 3, 4, 6, 7 of M U' = f give the ODE; the row sums 1+2, 4+5, 7+8 the algebraic equations
        x, z = ca.SX.sym("x", 5), ca.SX.sym("z", 3)
        U = ca.vertcat(z[0], z[0] + x[0], x[1], z[1], z[1] + x[2], x[3], z[2], z[2] + x[4])
        mth = ca
        r, ub, uf, al, be = problem.r, problem.ub, problem.uf, problem.alpha, problem.beta
        c1, c2, c3, c4, c5 = problem.c
        g1 = be * (mth.exp((U[1] - U[2]) / uf) - 1.0)
        g2 = be * (mth.exp((U[4] - U[5]) / uf) - 1.0)
        ue = 0.1 * mth.sin(200.0 * np.pi * t)
        f = [(U[0] - ue) / r[0], U[1] / r[1] + (U[1] - ub) / r[2] + (1.0 - al) * g1, U[2] / r[3] - g1,
             (U[3] - ub) / r[4] + al * g1, U[4] / r[5] + (U[4] - ub) / r[6] + (1.0 - al) * g2,
             U[5] / r[7] - g2, (U[6] - ub) / r[8] + al * g2, U[7] / r[9]]
        ode = ca.vertcat(f[0] / c1, -f[2] / c2, f[3] / c3, -f[5] / c4, f[6] / c5)
        alg = ca.vertcat(f[0] + f[1], f[3] + f[4], f[6] + f[7])
        y0 = problem.y0
        x0 = np.array([y0[1] - y0[0], y0[2], y0[4] - y0[3], y0[5], y0[7] - y0[6]])
        z0 = y0[[0, 3, 6]]

        def to_y(xv: np.ndarray, zv: np.ndarray) -> np.ndarray:
            return np.array([zv[0], zv[0] + xv[0], xv[1], zv[1], zv[1] + xv[2], xv[3], zv[2], zv[2] + xv[4]])

        return CasadiForm(x, z, t, ode, alg, x0, z0, to_y, lambda a: np.r_[a[[1, 2, 4, 5, 7]], a[[0, 3, 6]]])
    if isinstance(problem, RCLadder):
        x = ca.SX.sym("x", problem.n)
        z = ca.SX.sym("z", 0)
        ode = -problem.casadi_residual(t, x, ca.SX.zeros(problem.n)) / problem.C
        return CasadiForm(x, z, t, ode, ca.SX.zeros(0), problem.y0.copy(), np.zeros(0),
                          lambda xv, zv: np.asarray(xv), lambda a: a)
    if hasattr(problem, "casadi_residual"):
        d = np.flatnonzero(problem.kinds == DIFFERENTIAL)
        nd = np.flatnonzero(problem.kinds != DIFFERENTIAL)
        x = ca.SX.sym("x", len(d))
        z = ca.SX.sym("z", len(d) + len(nd))
        y = [None] * problem.n
        yp = [0] * problem.n
        for k, i in enumerate(d):
            y[i], yp[i] = x[k], z[k]
        for k, i in enumerate(nd):
            y[i] = z[len(d) + k]
        r = problem.casadi_residual(t, ca.vertcat(*y), ca.vertcat(*yp))
        alg = ca.vertcat(*r) if isinstance(r, list) else r
        z0 = np.r_[problem.yp0[d], problem.y0[nd]]

        def to_y_gen(xv: np.ndarray, zv: np.ndarray) -> np.ndarray:
            out = np.empty(problem.n)
            out[d], out[nd] = xv, zv[len(d):]
            return out

        return CasadiForm(x, z, t, z[: len(d)], alg, problem.y0[d], z0, to_y_gen,
                          lambda a: np.r_[a[d], np.full(len(d), 1e10), a[nd]],
                          index2=bool(np.any(problem.kinds == INDEX2)))
    raise NotImplementedError(f"no CasADi form for {type(problem).__name__}: it has no casadi_residual")


def _ida_h0(problem: Any, tf: float, rtol: float, atol_v: np.ndarray) -> float:
    """IDA's default initial step (IDA guide, IDASolve): min(0.001 |tout - t0|, 0.5 / ||yp0||_WRMS)."""
    w = 1.0 / (rtol * np.abs(problem.y0) + atol_v)
    nrm = float(np.sqrt(np.mean((np.asarray(problem.yp0) * w) ** 2)))
    h = 1e-3 * abs(tf - problem.t0)
    return min(h, 0.5 / nrm) if nrm > 0 else h


def run_casadi(problem: Any, rtol: float, atol: float | np.ndarray, *, t_end: float | None = None,
               max_steps: int = 500_000, step0: float | None = None) -> PeerResult:
    """CasADi IDAS on :func:`casadi_form`. IDACalcIC is not used (the initial
    values are consistent, and IDACalcIC fails on Robertson with t_end = 4e10).
    ``step0``: the first step; by default IDA's own rule h0 = min(1e-3 |t_end - t0|,
    0.5 / ||y'(0)||_WRMS) from the DAE's y0, yp0 (CasADi's default first step
    fails on Robertson at t = 0); for index-2 forms at least 1e-5 |t_end - t0|,
    since the Newton matrix of an index-2 DAE grows like 1/h^2 and IDAS's
    corrector then fails at very small first steps (pendulum, rtol 1e-8).
    Index-2 forms run with suppress_algebraic.
    Counters from CasADi's IDAS stats (nsteps, netfails + nncfails, nfevals,
    njevals, nlinsetups)."""
    import casadi as ca  # noqa: PLC0415 - optional peer

    name = type(problem).__name__
    tf = _t_end(problem, t_end)
    n = problem.n
    tb = time.perf_counter()
    try:
        form = casadi_form(problem)
    except NotImplementedError as exc:
        return PeerResult("CasADi IDAS", name, rtol, atol, False, str(exc))
    atol_v = np.broadcast_to(np.asarray(atol, dtype=float), (n,)).astype(float)
    dae = {"x": form.x, "z": form.z, "t": form.t, "ode": form.ode, "alg": form.alg}
    if form.z.numel() == 0:
        dae = {"x": form.x, "t": form.t, "ode": form.ode}
    opts: dict[str, Any] = {"reltol": rtol, "abstolv": list(map(float, form.atol_xz(atol_v))),
                            "max_num_steps": max_steps, "calc_ic": False,
                            "step0": _ida_h0(problem, tf, rtol, atol_v) if step0 is None else step0}
    if form.index2:
        opts["suppress_algebraic"] = True
        if step0 is None:
            opts["step0"] = max(opts["step0"], 1e-5 * abs(tf - problem.t0))
    # First-step candidates: the default above, then a few others, tried in turn
    # only while IDAS fails before its first step (what was used is in extra).
    span = abs(tf - problem.t0)
    tries = [opts["step0"]] if step0 is not None else list(dict.fromkeys(
        [opts["step0"], _ida_h0(problem, tf, rtol, atol_v), 1e-6 * span, 1e-4 * span, 1e-3 * span]))
    build = time.perf_counter() - tb
    wall = 0.0
    for k, h0 in enumerate(tries):  # noqa: B007 - k, the try that worked, is read after the loop
        opts["step0"] = h0
        tb = time.perf_counter()
        try:
            integ = ca.integrator("I", "idas", dae, problem.t0, [tf], opts)
        except Exception as exc:  # noqa: BLE001
            return PeerResult("CasADi IDAS", name, rtol, atol, False, f"build failed: {exc}")
        build += time.perf_counter() - tb
        t0 = time.perf_counter()
        res = PeerResult("CasADi IDAS", name, rtol, atol, True, "")
        try:
            args = {"x0": form.x0}
            if form.z.numel():
                args["z0"] = form.z0
            out = integ(**args)
            xv = np.array(out["xf"]).ravel()
            zv = np.array(out["zf"]).ravel() if form.z.numel() else np.zeros(0)
            res.y, res.t, res.message = form.to_y(xv, zv), tf, "reached t_end"
        except Exception as exc:  # noqa: BLE001 - a peer failure is a result
            res.success, res.message = False, str(exc).strip().splitlines()[-1][-200:]
        wall += time.perf_counter() - t0
        st = integ.stats()
        if res.success or st.get("nsteps", 0) > 0:
            break
    res.wall = wall  # includes failed first-step tries, if any
    res.build = build
    res.steps = st.get("nsteps")
    if "netfails" in st or "nncfails" in st:
        res.failed_steps = int(st.get("netfails", 0)) + int(st.get("nncfails", 0))
    res.nre = st.get("nfevals")
    res.nje = st.get("njevals")
    res.nlu = st.get("nlinsetups")
    res.extra = {k: v for k, v in st.items() if isinstance(v, (int, float))}
    res.extra.update(step0=opts["step0"], step0_tries=k + 1)
    if k:
        res.message += f" (first step {opts['step0']:.3g} s, try {k + 1} of {len(tries)})"
    return _score(problem, res, rtol, atol)


# ---------------------------------------------------------------------------------------
# scipy BDF / Radau on the ODE form
# ---------------------------------------------------------------------------------------
def run_scipy(problem: Any, method: str, rtol: float, atol: float | np.ndarray, *,
              t_end: float | None = None) -> PeerResult:
    """scipy's ``solve_ivp`` (``method`` "BDF" or "Radau") on ``problem.ode_form()``.

    atol: a scalar, or (n,) when the ODE's variables are the DAE's first m
    (then atol[:m] is used). Counters: nfev, njev, nlu of solve_ivp; steps =
    accepted steps (len(t) - 1); failed steps are not reported.
    """
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    name = type(problem).__name__
    ode = problem.ode_form()
    if ode is None:
        return PeerResult(f"scipy {method}", name, rtol, atol, False, f"{name} has no ODE form")
    tf = _t_end(problem, t_end)
    a = np.asarray(atol, dtype=float)
    if a.ndim:
        a = a[: len(ode.z0)]
    t0 = time.perf_counter()
    kw = {"jac": ode.jac} if ode.jac is not None else {}
    try:
        sol = solve_ivp(ode.fun, (problem.t0, tf), ode.z0, method=method, rtol=rtol, atol=a, **kw)
        ok, msg = bool(sol.success), str(sol.message)
    except Exception as exc:  # noqa: BLE001
        return PeerResult(f"scipy {method}", name, rtol, atol, False, f"{type(exc).__name__}: {exc}",
                          wall=time.perf_counter() - t0)
    res = PeerResult(f"scipy {method}", name, rtol, atol, ok, msg, wall=time.perf_counter() - t0)
    res.t = float(sol.t[-1])
    res.y = ode.to_y(sol.t[-1], sol.y[:, -1])
    res.steps = len(sol.t) - 1
    res.nre, res.nje, res.nlu = int(sol.nfev), int(sol.njev), int(sol.nlu)
    return _score(problem, res, rtol, atol)


# ---------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------
PROBLEMS: dict[str, Callable[[], Any]] = {
    "robertson": Robertson,
    "pendulum": Pendulum,
    "transistor": Transistor,
    "slider_crank": SliderCrank,
    "car_axis": CarAxis,
    "rc_ladder": lambda: RCLadder(1000),
}


def default_atol(problem: Any, rtol: float) -> np.ndarray:
    """The atol of a sweep: rtol times the published weights where a problem
    states them (Robertson: (1e-4, 1e-10, 1e-4)), else atol = rtol."""
    if isinstance(problem, Robertson):
        return rtol * np.array([1e-4, 1e-10, 1e-4])
    return np.full(problem.n, rtol)


def run_peer(peer: str, problem: Any, rtol: float, atol: Any) -> PeerResult:
    """Dispatch: peer in ida, ida-fd, ida-all, casadi, scipy-bdf, scipy-radau."""
    if peer == "ida":
        return run_ida(problem, rtol, atol)
    if peer == "ida-fd":
        return run_ida(problem, rtol, atol, jacobian="fd")
    if peer == "ida-all":  # index-2 variables kept in the error test
        return run_ida(problem, rtol, atol, exclude_index2=False)
    if peer == "casadi":
        return run_casadi(problem, rtol, atol)
    if peer == "scipy-bdf":
        return run_scipy(problem, "BDF", rtol, atol)
    if peer == "scipy-radau":
        return run_scipy(problem, "Radau", rtol, atol)
    raise ValueError(f"unknown peer {peer!r}; choose from ida, ida-fd, ida-all, casadi, scipy-bdf, scipy-radau")


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}" if math.isfinite(v) else str(v)
    return str(v)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=["robertson", "pendulum", "transistor"],
                    choices=list(PROBLEMS))
    ap.add_argument("--peers", nargs="+", default=["ida", "casadi", "scipy-bdf", "scipy-radau"])
    ap.add_argument("--rtol", nargs="+", type=float, default=[1e-4, 1e-6, 1e-8])
    ap.add_argument("--markdown", action="store_true", help="print a markdown table")
    args = ap.parse_args(argv)
    cols = ["problem", "solver", "rtol", "success", "steps", "failed_steps", "nre", "nje", "nlu", "scd",
            "mescd", "scd_diff", "drift", "wall", "build", "message"]
    if args.markdown:
        print("| " + " | ".join(cols) + " |")
        print("|" + "---|" * len(cols))
    else:
        print("\t".join(cols))
    for pname in args.problems:
        for peer in args.peers:
            for rtol in args.rtol:
                prob = PROBLEMS[pname]()
                r = run_peer(peer, prob, rtol, default_atol(prob, rtol))
                row = r.row()
                vals = [_fmt(row[c]) if c != "message" else str(row[c])[:60] for c in cols]
                print(("| " + " | ".join(vals) + " |") if args.markdown else "\t".join(vals), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
