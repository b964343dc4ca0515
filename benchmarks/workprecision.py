"""Work-precision sweep: bondflow's BDF beside SUNDIALS IDA, CasADi IDAS and scipy.

For every problem of :data:`PROBLEMS` and every solver asked for (:data:`DEFAULT_SOLVERS`; all are
in :data:`SOLVERS`), the tolerance runs from rtol = 1e-2 to 1e-10 in half decades (atol as the
problem states, :func:`benchmarks.peers.default_atol`). Each run is scored at the reference time by
scd and mescd (the IVP Test Set's scores, Mazzia and Magherini, release 2.4, section I.3:
:mod:`bondflow_testset.scores`), and its counters are kept: steps, failed steps, residual
evaluations (nre), Jacobian evaluations (nje), LU factorisations (nlu).

Time is the integration only (CasADi's symbolic build and code generation is kept apart, as
``build``), measured by :mod:`benchmarks.timing`: at each tolerance the solvers' runs alternate in
fresh processes over :data:`ROUNDS` rounds, each process the best of a few solves after a warm-up,
and a row's time is the median of its rounds.

A run that fails is a result: it is kept with its message and marked as a failure. A solver's sweep
of a problem stops tightening the tolerance when a run took longer than :data:`RUN_BUDGET` seconds
(the rows not run say so).

Records are plain dicts (JSON) so the report (:mod:`benchmarks.report`) can be regenerated without
re-running.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any
from collections.abc import Callable

import numpy as np

from bondflow.solver import solve
from bondflow.solver.linear import DENSE_MAX_N
from bondflow_testset import CarAxis, Pendulum, RCLadder, Robertson, SliderCrank, Transistor
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

from .peers import PeerResult, _score, default_atol, run_casadi, run_ida, run_scipy
from .timing import Job, Runner, alternate, now, summary

#: rtol = 1e-2 ... 1e-10 in half decades (17 values).
TOLERANCES: tuple[float, ...] = tuple(10.0 ** (-k / 2) for k in range(4, 21))
#: A run slower than this [s] ends the sweep of its (problem, solver) pair (and is not repeated in
#: later rounds): it keeps the sweep's tail, where a peer crawls, from taking most of its time.
RUN_BUDGET = 10.0


@dataclass(frozen=True)
class ProblemSpec:
    """A benchmark problem: ``make()`` builds a fresh instance; ``index2`` marks
    problems with index-2 variables (they get the index-2 solver variant); ``n``: its unknowns
    (whether bondflow runs it on the dense LU, with BLAS held to one thread)."""

    key: str
    title: str
    make: Callable[[], Any]
    index2: bool = False
    n: int | None = None


PROBLEMS: dict[str, ProblemSpec] = {
    "robertson": ProblemSpec("robertson", "Robertson (index 1, t = 4e10)", Robertson, n=3),
    "pendulum": ProblemSpec("pendulum", "Pendulum (index 2, t = 10)", Pendulum, index2=True, n=5),
    "transistor": ProblemSpec("transistor", "Transistor amplifier (index 1, t = 0.2)", Transistor, n=8),
    "slider_crank": ProblemSpec("slider_crank", "Slider crank, flexible (index 2, t = 0.1)", SliderCrank,
                                index2=True, n=24),
    "car_axis": ProblemSpec("car_axis", "Car axis, GGL form (index 2, t = 3)", CarAxis, index2=True, n=12),
    "rc_ladder": ProblemSpec("rc_ladder", "RC ladder N = 1,000 (t = 10)", lambda: RCLadder(1000), n=1000),
}


# ---------------------------------------------------------------------------------------
# bondflow's own runs
# ---------------------------------------------------------------------------------------
def run_bondflow(problem: Any, rtol: float, atol: Any, *, label: str = "bondflow BDF", **options: Any) -> PeerResult:
    """bondflow's :func:`bondflow.solver.solve` on a reference DAE, output at the end time only."""
    name = type(problem).__name__
    tf = float(problem.reference.t_end)
    t0 = time.perf_counter()
    res = solve(problem, tf, rtol=rtol, atol=atol, t_eval=[tf], **options)
    wall = time.perf_counter() - t0
    out = PeerResult(label, name, rtol, atol, res.status == "success", res.message, wall=wall)
    st = res.stats
    out.steps, out.failed_steps = st["steps"], st["failed_steps"]
    out.nre, out.nje, out.nlu = st["nre"], st["nje"], st["nlu"]
    if len(res.t):
        out.t, out.y = float(res.t[-1]), res.y[-1].copy()
    return _score(problem, out, rtol, atol)


def run_bondflow_compiled_ladder(problem: Any, rtol: float, atol: Any) -> PeerResult:
    """The same RC ladder built from elementary bond-graph components and
    compiled (5N + 1 unknowns), scored on the capacitor voltages. Build and
    compile time go to ``build``; ``wall`` is the solve."""
    N = problem.N
    tb = time.perf_counter()
    dae = rc_ladder_model(N).compile()
    build = time.perf_counter() - tb
    tf = float(problem.reference.t_end)
    a = float(np.max(atol))
    t0 = time.perf_counter()
    res = solve(dae, tf, rtol=rtol, atol=a, t_eval=[tf])
    wall = time.perf_counter() - t0
    out = PeerResult("bondflow BDF, compiled bond graph", type(problem).__name__, rtol, a,
                     res.status == "success", res.message, wall=wall, build=build)
    st = res.stats
    out.steps, out.failed_steps = st["steps"], st["failed_steps"]
    out.nre, out.nje, out.nlu = st["nre"], st["nje"], st["nlu"]
    if len(res.t):
        out.t = float(res.t[-1])
        out.y = np.array([res[f"c{k}.port.e"][-1] for k in range(1, N + 1)])
    return _score(problem, out, rtol, a)


# ---------------------------------------------------------------------------------------
# the solver table
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SolverSpec:
    """A solver line of the diagrams. ``applies(spec)`` says whether it runs on a problem."""

    key: str
    label: str
    run: Callable[[Any, float, Any], PeerResult]
    applies: Callable[[ProblemSpec], bool] = lambda spec: True


def _has_ode(spec: ProblemSpec) -> bool:
    return spec.make().ode_form() is not None


def _has_casadi(spec: ProblemSpec) -> bool:
    p = spec.make()
    return isinstance(p, (Robertson, Pendulum, Transistor, RCLadder)) or hasattr(p, "casadi_residual")


SOLVERS: dict[str, SolverSpec] = {
    "bondflow": SolverSpec("bondflow", "bondflow BDF", lambda p, r, a: run_bondflow(p, r, a)),
    "bondflow-o2": SolverSpec("bondflow-o2", "bondflow BDF, max order 2",
                              lambda p, r, a: run_bondflow(p, r, a, label="bondflow BDF, max order 2",
                                                           max_order=2)),
    "bondflow-scale": SolverSpec("bondflow-scale", "bondflow BDF, index-2 error scaled by h",
                                 lambda p, r, a: run_bondflow(p, r, a, label="bondflow BDF, index-2 error scaled by h",
                                                              index2="scale"),
                                 applies=lambda s: s.index2),
    "bondflow-filter": SolverSpec("bondflow-filter", "bondflow BDF, filtered error estimate",
                                  lambda p, r, a: run_bondflow(p, r, a, label="bondflow BDF, filtered error estimate",
                                                               error_filter=True)),
    "bondflow-compiled": SolverSpec("bondflow-compiled", "bondflow BDF, compiled bond graph",
                                    run_bondflow_compiled_ladder, applies=lambda s: s.key == "rc_ladder"),
    "ida": SolverSpec("ida", "IDA (scikit-sundae)", lambda p, r, a: run_ida(p, r, a)),
    "casadi": SolverSpec("casadi", "CasADi IDAS", lambda p, r, a: run_casadi(p, r, a), applies=_has_casadi),
    "scipy-bdf": SolverSpec("scipy-bdf", "scipy BDF (ODE form)", lambda p, r, a: run_scipy(p, "BDF", r, a),
                            applies=_has_ode),
    "scipy-radau": SolverSpec("scipy-radau", "scipy Radau (ODE form)", lambda p, r, a: run_scipy(p, "Radau", r, a),
                              applies=_has_ode),
}


#: The solvers a default sweep runs: bondflow, its compiled bond graph where that applies, and the
#: peers of every target (IDA, CasADi IDAS; scipy's BDF where a problem has an ODE form). bondflow's
#: option variants and scipy's Radau stay available through ``--solvers``.
DEFAULT_SOLVERS: tuple[str, ...] = ("bondflow", "bondflow-compiled", "ida", "casadi", "scipy-bdf")
#: Rounds of fresh processes per (problem, tolerance) (:func:`benchmarks.timing.alternate`).
ROUNDS = 3


def solve_one(problem: str, solver: str, rtol: float) -> dict[str, Any]:
    """One run, as a fresh process of the sweep makes it (:mod:`benchmarks.timing`'s job target):
    ``solver`` on a new instance of ``problem`` at ``rtol`` (atol as the problem states it)."""
    spec = PROBLEMS[problem]
    return result_fields(SOLVERS[solver].run(spec.make(), rtol, default_atol(spec.make(), rtol)))


def result_fields(r: PeerResult) -> dict[str, Any]:
    """What a run reports to the sweep (JSON): ``wall`` [s] and its counters and scores."""
    return {"wall": float(r.wall), "success": bool(r.success), "message": str(r.message)[:300],
            "steps": r.steps, "failed_steps": r.failed_steps, "nre": r.nre, "nje": r.nje, "nlu": r.nlu,
            "scd": _finite(r.scd), "mescd": _finite(r.mescd), "build": r.build, "t_reached": _finite(r.t)}


def _record(spec: ProblemSpec, solver: SolverSpec, rtol: float, s: dict[str, Any]) -> dict[str, Any]:
    """A row of the records from :func:`benchmarks.timing.summary` of a job's rounds."""
    row: dict[str, Any] = {"problem": spec.key, "solver": solver.key, "label": solver.label, "rtol": rtol}
    if "error" in s:
        return {**row, "status": "failed", "success": False, "message": f"the process failed: {s['error'][-300:]}",
                "walls": []}
    f = s["fields"]
    return {**row, "status": "ok" if f["success"] else "failed", **f,
            **{k: s[k] for k in ("wall", "walls", "best", "repeats", "load1", "threads", "same", "mode")},
            "ran_at": now()}


def _finite(v: Any) -> Any:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else (None if math.isnan(v) else (1e300 if v > 0 else -1e300))


def sweep_problem(spec: ProblemSpec, solvers: list[SolverSpec], tolerances: tuple[float, ...] = TOLERANCES, *,
                  runner: Runner, rounds: int = ROUNDS, budget: float = RUN_BUDGET,
                  target: str = "benchmarks.workprecision:solve_one",
                  log: Callable[[str], Any] | None = print) -> list[dict[str, Any]]:
    """All tolerances of one problem for several solvers, loosest first.

    At each tolerance the solvers' runs alternate in fresh processes, ``rounds`` rounds
    (:func:`benchmarks.timing.alternate`: every solver once a round, the order rotated), each process
    the best of a few solves after a warm-up (:class:`benchmarks.timing.Policy`); a row's ``wall`` is
    the median over the rounds. Where bondflow holds BLAS to one thread (a dense run), every solver's
    runs do. A run that fails, or whose first round took longer than ``budget`` [s], is not repeated
    in later rounds, and a solver over the budget is not run at the tighter tolerances (its rows say
    so).
    """
    limit = spec.n is not None and spec.n <= DENSE_MAX_N
    rows: list[dict[str, Any]] = []
    stop_reason = {sol.key: "" for sol in solvers}
    for rtol in tolerances:
        active = [sol for sol in solvers if not stop_reason[sol.key]]
        for sol in solvers:
            if stop_reason[sol.key]:
                rows.append({"problem": spec.key, "solver": sol.key, "label": sol.label, "rtol": rtol,
                             "status": "not run", "success": False, "message": stop_reason[sol.key]})
        jobs = [Job(sol.key, target, {"problem": spec.key, "solver": sol.key, "rtol": rtol}, single_thread_blas=limit)
                for sol in active]

        def done(job: Job, res: dict[str, Any]) -> bool:
            return "error" in res or not res["fields"]["success"] or res["best"] > budget

        results = alternate(jobs, rounds, runner, stop=done)
        for sol in active:
            row = _record(spec, sol, rtol, summary(results[sol.key]))
            rows.append(row)
            if log:
                sc = row.get("scd")
                log(f"{spec.key:13s} {sol.key:18s} rtol {rtol:8.1e}  {row['status']:6s} steps {row.get('steps')!s:>7s} "
                    f"nlu {row.get('nlu')!s:>6s} scd {f'{sc:.2f}' if sc is not None else '-':>6s} "
                    f"time {row.get('wall', math.nan):.4g} s x{len(row['walls'])} rounds"
                    + ("" if row["success"] else f"  [{row['message'][:70]}]"))
            if row["walls"] and row["walls"][0] > budget:
                stop_reason[sol.key] = (f"not run: the run at rtol {rtol:.1e} took {row['walls'][0]:.1f} s, over the "
                                        f"{budget:.0f} s budget per run of the sweep")
    return rows


def sweep(problems: list[str], solvers: list[str], tolerances: tuple[float, ...] = TOLERANCES, *,
          runner: Runner, rounds: int = ROUNDS, budget: float = RUN_BUDGET,
          log: Callable[[str], Any] | None = print,
          sink: Callable[[list[dict[str, Any]]], Any] | None = None) -> list[dict[str, Any]]:
    """The whole sweep, problem by problem (:func:`sweep_problem`); ``sink(rows_so_far)`` is called
    after each problem (to save progress)."""
    rows: list[dict[str, Any]] = []
    for pk in problems:
        spec = PROBLEMS[pk]
        sols = [SOLVERS[sk] for sk in solvers if SOLVERS[sk].applies(spec)]
        if not sols:
            continue
        rows.extend(sweep_problem(spec, sols, tolerances, runner=runner, rounds=rounds, budget=budget, log=log))
        if sink:
            sink(rows)
    return rows


__all__ = ["DEFAULT_SOLVERS", "PROBLEMS", "SOLVERS", "TOLERANCES", "ProblemSpec", "SolverSpec", "result_fields",
           "run_bondflow", "run_bondflow_compiled_ladder", "solve_one", "sweep", "sweep_problem"]
