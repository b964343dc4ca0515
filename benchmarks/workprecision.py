"""Work-precision sweep: bondflow's BDF beside SUNDIALS IDA, CasADi IDAS and scipy.

For every problem of :data:`PROBLEMS` and every solver of :data:`SOLVERS`, the
tolerance runs from rtol = 1e-2 to 1e-10 in half decades (atol as the
problem states, :func:`benchmarks.peers.default_atol`). Each run is scored at
the reference time by scd and mescd (shared/REFERENCES.md) and its counters
are kept: steps, failed steps, residual evaluations (nre), Jacobian
evaluations (nje), LU factorisations (nlu). Time is the median of repeated
runs (:func:`repeats_for`), the solvers' runs of a problem interleaved tolerance by
tolerance (:func:`sweep_problem`): the solve only; CasADi's symbolic build and code
generation is reported apart (``build``).

A run that fails is a result: it is kept with its message and marked as a
failure. A solver's sweep of a problem stops tightening the
tolerance when a run took longer than :data:`RUN_BUDGET` seconds (the rows
not run say so), which keeps the whole sweep within a quarter of an hour.

Records are plain dicts (JSON) so the report (:mod:`benchmarks.report`) can
be regenerated without re-running.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from bondflow.reference import CarAxis, Pendulum, RCLadder, Robertson, SliderCrank, Transistor
from bondflow.reference.rc_ladder_bond_graph import rc_ladder_model
from bondflow.solver import solve

from .peers import PeerResult, _score, default_atol, run_casadi, run_ida, run_scipy

#: rtol = 1e-2 ... 1e-10 in half decades (17 values).
TOLERANCES: tuple[float, ...] = tuple(10.0 ** (-k / 2) for k in range(4, 21))
#: A run slower than this [s] ends the sweep of its (problem, solver) pair.
RUN_BUDGET = 20.0


@dataclass(frozen=True)
class ProblemSpec:
    """A benchmark problem: ``make()`` builds a fresh instance; ``index2`` marks
    problems with index-2 variables (they get the index-2 solver variant)."""

    key: str
    title: str
    make: Callable[[], Any]
    index2: bool = False


PROBLEMS: dict[str, ProblemSpec] = {
    "robertson": ProblemSpec("robertson", "Robertson (index 1, t = 4e10)", Robertson),
    "pendulum": ProblemSpec("pendulum", "Pendulum (index 2, t = 10)", Pendulum, index2=True),
    "transistor": ProblemSpec("transistor", "Transistor amplifier (index 1, t = 0.2)", Transistor),
    "slider_crank": ProblemSpec("slider_crank", "Slider crank, flexible (index 2, t = 0.1)", SliderCrank,
                                index2=True),
    "car_axis": ProblemSpec("car_axis", "Car axis, GGL form (index 2, t = 3)", CarAxis, index2=True),
    "rc_ladder": ProblemSpec("rc_ladder", "RC ladder N = 1,000 (t = 10)", lambda: RCLadder(1000)),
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


def repeats_for(first_wall: float) -> int:
    """How many timed runs in all, from the first run's time [s]: more for quick runs
    (their median is worth it: on a shared 2-core VM the speed of the same code moves by 10-40 %
    from second to second, and a run under 50 ms samples little of it), one for runs over 5 s."""
    if first_wall < 0.05:
        return 11
    if first_wall < 0.3:
        return 5
    if first_wall < 1.5:
        return 3
    if first_wall < 5.0:
        return 2
    return 1


def _record(spec: ProblemSpec, solver: SolverSpec, rtol: float, runs: list[PeerResult]) -> dict[str, Any]:
    r = runs[0]
    walls = [x.wall for x in runs]
    return {
        "problem": spec.key, "solver": solver.key, "label": solver.label, "rtol": rtol,
        "status": "ok" if r.success else "failed", "success": bool(r.success), "message": str(r.message)[:300],
        "steps": r.steps, "failed_steps": r.failed_steps, "nre": r.nre, "nje": r.nje, "nlu": r.nlu,
        "scd": _finite(r.scd), "mescd": _finite(r.mescd), "wall": statistics.median(walls), "walls": walls,
        "build": r.build, "t_reached": _finite(r.t),
        "ran_at": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "load1": os.getloadavg()[0],
    }


def _finite(v: Any) -> Any:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else (None if math.isnan(v) else (1e300 if v > 0 else -1e300))


def sweep_problem(spec: ProblemSpec, solvers: list[SolverSpec], tolerances: tuple[float, ...] = TOLERANCES, *,
                  budget: float = RUN_BUDGET, max_repeats: int = 11,
                  log: Callable[[str], Any] | None = print) -> list[dict[str, Any]]:
    """All tolerances of one problem for several solvers, loosest first, the solvers' runs interleaved.

    At each tolerance every solver runs once, then the repeats (:func:`repeats_for` of its first run)
    follow in rounds, one run of each solver a round, the order rotated from round to round. A load
    that changes while the sweep runs then weighs on every solver alike: run one after another, a
    change between two solvers' sweeps moved a time ratio by 10-20 %. A solver whose first run at a
    tolerance took longer than ``budget`` [s] is not run at the tighter ones (its rows say so).
    """
    rows: list[dict[str, Any]] = []
    stop_reason = {sol.key: "" for sol in solvers}
    for rtol in tolerances:
        active = [sol for sol in solvers if not stop_reason[sol.key]]
        for sol in solvers:
            if stop_reason[sol.key]:
                rows.append({"problem": spec.key, "solver": sol.key, "label": sol.label, "rtol": rtol,
                             "status": "not run", "success": False, "message": stop_reason[sol.key]})
        atol = default_atol(spec.make(), rtol)
        runs = {sol.key: [sol.run(spec.make(), rtol, atol)] for sol in active}
        wanted = {sol.key: min(max_repeats, repeats_for(runs[sol.key][0].wall)) for sol in active}
        for round_ in range(1, max(wanted.values(), default=1)):
            shift = round_ % len(active)
            for sol in active[shift:] + active[:shift]:
                if len(runs[sol.key]) < wanted[sol.key]:
                    runs[sol.key].append(sol.run(spec.make(), rtol, atol))
        for sol in active:
            row = _record(spec, sol, rtol, runs[sol.key])
            rows.append(row)
            if log:
                sc = row["scd"]
                log(f"{spec.key:13s} {sol.key:18s} rtol {rtol:8.1e}  {row['status']:6s} steps {row['steps']!s:>7s} "
                    f"nlu {row['nlu']!s:>6s} scd {('%.2f' % sc) if sc is not None else '-':>6s} "
                    f"time {row['wall']:.4f} s x{len(runs[sol.key])}"
                    + ("" if row["success"] else f"  [{row['message'][:70]}]"))
            first = runs[sol.key][0]
            if first.wall > budget:
                stop_reason[sol.key] = (f"not run: the run at rtol {rtol:.1e} took {first.wall:.1f} s, over the "
                                        f"{budget:.0f} s budget per run of the sweep")
    return rows


def sweep(problems: list[str], solvers: list[str], tolerances: tuple[float, ...] = TOLERANCES, *,
          budget: float = RUN_BUDGET, max_repeats: int = 11, log: Callable[[str], Any] | None = print,
          sink: Callable[[list[dict[str, Any]]], Any] | None = None) -> list[dict[str, Any]]:
    """The whole sweep, problem by problem, each problem's solvers interleaved (:func:`sweep_problem`);
    ``sink(rows_so_far)`` is called after each problem (to save progress)."""
    rows: list[dict[str, Any]] = []
    for pk in problems:
        spec = PROBLEMS[pk]
        sols = [SOLVERS[sk] for sk in solvers if SOLVERS[sk].applies(spec)]
        if not sols:
            continue
        rows.extend(sweep_problem(spec, sols, tolerances, budget=budget, max_repeats=max_repeats, log=log))
        if sink:
            sink(rows)
    return rows


def machine() -> dict[str, Any]:
    """What the numbers ran on."""
    import platform  # noqa: PLC0415

    import scipy  # noqa: PLC0415

    info: dict[str, Any] = {"python": platform.python_version(), "platform": platform.platform(),
                            "cpus": os.cpu_count(), "numpy": np.__version__, "scipy": scipy.__version__}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    for mod in ("sksundae", "casadi", "matplotlib"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001 - optional peers
            info[mod] = "not installed"
    try:
        import subprocess  # noqa: PLC0415

        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "core/bondflow"], cwd=root, capture_output=True,
                               text=True)
        info["commit"] = head.stdout.strip() + (" + uncommitted changes in core/bondflow" if dirty.stdout.strip()
                                                else "")
    except OSError:
        pass
    try:
        info["loadavg"] = os.getloadavg()
    except OSError:
        pass
    return info


__all__ = ["PROBLEMS", "SOLVERS", "TOLERANCES", "ProblemSpec", "SolverSpec", "machine", "run_bondflow",
           "run_bondflow_compiled_ladder", "sweep", "sweep_problem"]
