"""The source paper's flexible examples as work-precision problems.

Two compiled bondflow models (plugins bondflow-joint and bondflow-beam):

- ``rotating_beam``: hub, ten co-rotational beam elements and a tip mass driven by
  T = T0 sin(2 pi t / 2 s), T0 = 7 N m (:mod:`bondflow_beam.examples.rotating_beam`),
  n = 305 unknowns, index 2, scored at t_end = 1 s (half of the torque pulse) on the hub angle
  ``hub.theta`` [rad] and the tip position ``tip.x``, ``tip.y`` [m];
- ``flexible_fourbar``: the four-bar with flexible links (crank 1, rod 6, follower 4 elements;
  :mod:`bondflow_beam.examples.fourbar`), n = 334, index 2, scored at t_end = 3 s on the crank
  and follower angles at their ground pivots (``crank.beam.e1.a1``, ``follower.beam.e1.a1``
  [rad]) and the position of joint B (the rod's last node, ``rod.beam.e6.x2``/``y2`` [m]).

No published reference solution exists for either, so the reference is a *self-reference*:
bondflow's BDF at a tight tolerance (:data:`REF_RTOL`), with a second run at a looser tight
tolerance (:data:`CHECK_RTOL`) whose distance from it (scd of one against the other) says how
converged the reference is. Both are in benchmarks/reports/flexible_reference.json, written by
``python -m benchmarks.flexible_problems --reference``; the sweep reads that file.

The sweep itself: ``python -m benchmarks.flexible_problems --sweep`` (records in
benchmarks/reports/workprecision_flexible.json; timed by :mod:`benchmarks.timing`, the solvers
alternating in fresh processes forked from a server that has compiled both models), which the
benchmark report's section reads (:func:`benchmarks.report.flexible_section`); ``--report``
rebuilds that report. ``--filter-3s`` runs the beam over its whole pulse with and without the
filtered error estimate (benchmarks/reports/flexible_filter_3s.json; a design note, not in the report).
``--fourbar-12s`` runs the flexible four-bar scene over 12 s against the rigid one in fresh processes and notes
what holds its step (benchmarks/reports/flexible_fourbar_12s.json, the report's flexible multibody target).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:  # run from a checkout without installing
    import bondflow_beam  # noqa: F401
    import bondflow_testset  # noqa: F401
except ImportError:  # pragma: no cover
    for _p in ("core", "testset/src", "plugins/joint/src", "plugins/beam/src"):
        sys.path.insert(0, str(ROOT / _p))

from bondflow.solver import solve  # noqa: E402
from bondflow.solver.initial import consistent_init  # noqa: E402
from bondflow.solver.vectors import filtered_rows  # noqa: E402
from bondflow_testset import Reference  # noqa: E402

REPORTS = Path(__file__).resolve().parent / "reports"
REF_JSON = REPORTS / "flexible_reference.json"
RECORDS_JSON = REPORTS / "workprecision_flexible.json"

#: the reference run's rtol (atol = rtol on every unknown) and the convergence check's
REF_RTOL = {"rotating_beam": 1e-9, "flexible_fourbar": 1e-10}
CHECK_RTOL = {"rotating_beam": 1e-8, "flexible_fourbar": 1e-9}
#: sweep range (a subset of the half-decade sweep: these runs are costly)
RTOL_RANGE = {"rotating_beam": (1e-7, 1e-3), "flexible_fourbar": (1e-8, 1e-3)}
#: the step cap of the variants expected to crawl (no error filter), so they fail instead
CRAWL_MAX_STEPS = 20_000
#: IDA's cap: its steps cost about 20 ms here (n ~ 300, SUNDIALS' own dense LU at most steps)
IDA_MAX_STEPS = 5_000



@dataclass(frozen=True)
class FlexSpec:
    key: str
    title: str
    t_end: float
    outputs: tuple[str, ...]
    units: tuple[str, ...]


SPECS: dict[str, FlexSpec] = {
    "rotating_beam": FlexSpec("rotating_beam", "Rotating flexible beam, T0 = 7 N m (index 2, n = 305, t = 1)", 1.0,
                              ("hub.theta", "tip.x", "tip.y"), ("rad", "m", "m")),
    "flexible_fourbar": FlexSpec("flexible_fourbar", "Flexible four-bar, 1/6/4 elements (index 2, n = 334, t = 3)",
                                 3.0, ("crank.beam.e1.a1", "follower.beam.e1.a1", "rod.beam.e6.x2", "rod.beam.e6.y2"),
                                 ("rad", "rad", "m", "m")),
}


def build(key: str) -> Any:
    """The compiled DAE of a problem (a fresh model and compile)."""
    if key == "rotating_beam":
        from bondflow_beam.examples.rotating_beam import rotating_beam  # noqa: PLC0415

        return rotating_beam(T0=7.0).compile()
    if key == "flexible_fourbar":
        from bondflow_beam.examples.fourbar import fourbar  # noqa: PLC0415

        return fourbar(flexible=True).compile()
    raise KeyError(f"unknown flexible problem {key!r}; choose from {sorted(SPECS)}")


_CACHE: dict[str, tuple[Any, np.ndarray, np.ndarray]] = {}


def _compiled(key: str) -> tuple[Any, np.ndarray, np.ndarray]:
    """The compiled DAE and consistent initial values, once per process (the beam's first
    compile derives its kernels, about 5 s; it is not part of the solve being measured)."""
    if key not in _CACHE:
        dae = build(key)
        y0, yp0, _ = consistent_init(dae, dae.t0, dae.y0, dae.yp0, rtol=1e-12, atol=1e-12)
        _CACHE[key] = (dae, y0, yp0)
    return _CACHE[key]


def load_reference(key: str) -> dict[str, Any] | None:
    if not REF_JSON.exists():
        return None
    return json.loads(REF_JSON.read_text()).get(key)


class CompiledProblem:
    """A compiled bondflow model as a benchmark problem: the DAE protocol by delegation to the
    :class:`~bondflow.compile.system.CompiledDAE`, with consistent ``y0``/``yp0`` (so that IDA
    starts from the same point as bondflow), ``iteration_pattern()`` for IDA's sparse solver,
    no ODE form and no CasADi residual, and ``reference`` (:class:`bondflow_testset.Reference`
    over the output variables, from :data:`REF_JSON`; None before it is computed).
    ``max_steps``: the cap used by the adapters for runs expected to crawl."""

    max_steps = CRAWL_MAX_STEPS

    def __init__(self, key: str):
        self.key = key
        self.spec = SPECS[key]
        dae, y0, yp0 = _compiled(key)
        self._dae = dae
        self.y0, self.yp0 = y0.copy(), yp0.copy()
        self.indices = np.array([dae.lookup(o)[0] for o in self.spec.outputs])
        signs = np.array([dae.lookup(o)[1] for o in self.spec.outputs])
        if np.any(signs != 1):
            raise ValueError(f"{key}: outputs {self.spec.outputs} must be unknowns of the DAE, not negated aliases")
        ref = load_reference(key)
        self.reference = None if ref is None else Reference(
            self.spec.t_end, np.array(ref["y"], dtype=float), self.indices,
            f"self-reference: bondflow BDF at rtol = atol = {ref['rtol']:g}")

    def __getattr__(self, name: str) -> Any:  # the rest of the DAE protocol
        return getattr(self._dae, name)

    def iteration_pattern(self) -> Any:
        m = self._dae.jacobian(self._dae.t0, self.y0, self.yp0, 1.0).tocsc()
        m.data[:] = 1.0
        return m

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> Any:
        return self._dae.jacobian(t, y, yp, c).tocsc()

    def ode_form(self) -> None:
        return None

    def __repr__(self) -> str:
        return f"CompiledProblem({self.key!r}, n={self._dae.n})"


# ---------------------------------------------------------------------------------------
# the reference
# ---------------------------------------------------------------------------------------
def _tight_run(key: str, rtol: float) -> dict[str, Any]:
    p = CompiledProblem(key)
    tf = p.spec.t_end
    t0 = time.perf_counter()
    res = solve(p, tf, rtol=rtol, atol=rtol, t_eval=[tf], max_steps=2_000_000)
    wall = time.perf_counter() - t0
    if res.status != "success":
        raise RuntimeError(f"{key}: the reference run at rtol {rtol:g} failed: {res.message}")
    st = res.stats
    return {"rtol": rtol, "atol": rtol, "y": [float(res[o][-1]) for o in p.spec.outputs], "steps": st["steps"],
            "failed_steps": st["failed_steps"], "nlu": st["nlu"], "wall": wall}


def compute_reference(keys: list[str], log: Any = print) -> dict[str, Any]:
    """Reference and check runs; writes :data:`REF_JSON` (merged per problem)."""
    from bondflow_testset import scd  # noqa: PLC0415

    from .timing import machine  # noqa: PLC0415

    data = json.loads(REF_JSON.read_text()) if REF_JSON.exists() else {}
    for key in keys:
        spec = SPECS[key]
        ref = _tight_run(key, REF_RTOL[key])
        log(f"{key}: reference rtol {ref['rtol']:g}: {ref['steps']} steps, {ref['wall']:.1f} s, y = {ref['y']}")
        chk = _tight_run(key, CHECK_RTOL[key])
        log(f"{key}: check rtol {chk['rtol']:g}: {chk['steps']} steps, {chk['wall']:.1f} s, y = {chk['y']}")
        data[key] = {
            "t_end": spec.t_end, "outputs": list(spec.outputs), "units": list(spec.units), "y": ref["y"],
            "rtol": ref["rtol"], "how": (f"bondflow BDF (solve defaults: filtered error estimate, order <= 2), "
                                         f"rtol = atol = {ref['rtol']:g} on every unknown, output at t_end only"),
            "run": {k: v for k, v in ref.items() if k != "y"}, "check": chk,
            "check_scd": scd(np.array(chk["y"]), np.array(ref["y"])),
            "computed_at": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "commit": machine().get("commit"),
        }
        REF_JSON.parent.mkdir(parents=True, exist_ok=True)
        REF_JSON.write_text(json.dumps(data, indent=1) + "\n")
        log(f"{key}: check run agrees with the reference to scd {data[key]['check_scd']:.2f}")
    return data



# ---------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------
def problem_specs() -> dict[str, Any]:
    """:class:`benchmarks.workprecision.ProblemSpec` s of the two problems."""
    from .workprecision import ProblemSpec  # noqa: PLC0415

    return {k: ProblemSpec(k, s.title, (lambda k=k: CompiledProblem(k)), index2=True, n=_compiled(k)[0].n)
            for k, s in SPECS.items()}


def prepare() -> None:
    """Compile both models and find their consistent values (the fork server does it once: its
    children inherit them, as the sweep's runs did in one process before; not measured)."""
    for key in SPECS:
        _compiled(key)


def solve_one(problem: str, solver: str, rtol: float) -> dict[str, Any]:
    """One run of the sweep (:mod:`benchmarks.timing`'s job target): ``solver`` on ``problem``."""
    from .peers import default_atol  # noqa: PLC0415
    from .workprecision import result_fields  # noqa: PLC0415

    p = CompiledProblem(problem)
    return result_fields(solver_specs()[solver].run(p, rtol, default_atol(p, rtol)))


def solver_specs() -> dict[str, Any]:
    """The solver lines: bondflow's defaults (for these models: the filtered error estimate and
    order <= 2, both asked for by the beam elements), bondflow without the filter (capped at
    :data:`CRAWL_MAX_STEPS` steps, so that it fails instead of crawling), SUNDIALS IDA on the same
    compiled residual and analytic iteration matrix (its default max order 5, and max order 2),
    with its own cap :data:`IDA_MAX_STEPS` and SUNDIALS' dense LU (SuperLU_MT measured 2x slower
    at n = 305). CasADi IDAS needs a symbolic residual (``casadi_residual``), which a
    compiled bondflow DAE does not offer; scipy needs an ODE form: neither runs here.

    Every solver starts from the same consistent values (:func:`_compiled`), so bondflow runs
    with ``initialize=False``, as IDA does (no IDACalcIC): the times compare integrations only.
    bondflow's own consistent initialisation of these models costs a fixed 1-2 s per solve (see
    the report), which a user pays once per run."""
    from .peers import run_ida  # noqa: PLC0415
    from .workprecision import SolverSpec, run_bondflow  # noqa: PLC0415

    nof = "bondflow BDF, error_filter=False"
    cap = IDA_MAX_STEPS
    return {
        "bondflow": SolverSpec("bondflow", "bondflow BDF (defaults: filtered estimate, order <= 2)",
                               lambda p, r, a: run_bondflow(p, r, a, label="bondflow BDF", initialize=False)),
        "bondflow-nofilter": SolverSpec("bondflow-nofilter", f"{nof} (max {CRAWL_MAX_STEPS:,} steps)",
                                        lambda p, r, a: run_bondflow(p, r, a, label=nof, error_filter=False,
                                                                     max_steps=p.max_steps, initialize=False)),
        "ida": SolverSpec("ida", f"IDA (scikit-sundae, dense), max order 5 (max {cap:,} steps)",
                          lambda p, r, a: run_ida(p, r, a, max_steps=cap, linsolver="dense")),
        "ida-o2": SolverSpec("ida-o2", f"IDA (scikit-sundae, dense), max order 2 (max {cap:,} steps)",
                             lambda p, r, a: run_ida(p, r, a, max_steps=cap, max_order=2, linsolver="dense")),
    }


def tolerances(key: str) -> tuple[float, ...]:
    """The half-decade rtols of the main sweep inside :data:`RTOL_RANGE`."""
    from .workprecision import TOLERANCES  # noqa: PLC0415

    lo, hi = RTOL_RANGE[key]
    return tuple(t for t in TOLERANCES if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9))


def run_sweep(problems: list[str], solvers: list[str], *, budget: float = 60.0, rounds: int = 3,
              records: Path = RECORDS_JSON, mode: str = "fork", log: Any = print) -> dict[str, Any]:
    """Sweep the problems (:func:`benchmarks.workprecision.sweep_problem`: at each tolerance the
    solvers alternate in fresh processes, ``rounds`` rounds) and merge them into ``records`` (other
    pairs kept)."""
    from .timing import Policy, Runner, machine, now  # noqa: PLC0415
    from .workprecision import sweep_problem  # noqa: PLC0415

    for key in problems:
        if load_reference(key) is None:
            raise RuntimeError(f"{key}: no reference in {REF_JSON}; run with --reference first")
    pspecs, sspecs = problem_specs(), solver_specs()
    data = json.loads(records.read_text()) if records.exists() else {"rows": []}
    # (these runs take 0.05-5 s: two timed solves at most after the warm-up)
    with Runner(mode, policy=Policy(min_repeats=1, max_repeats=2), prepare=["benchmarks.flexible_problems:prepare"],
                timeout=max(600.0, 10 * budget)) as runner:
        for pk in problems:
            rows = sweep_problem(pspecs[pk], [sspecs[sk] for sk in solvers], tolerances(pk), budget=budget,
                                 rounds=rounds, runner=runner, target="benchmarks.flexible_problems:solve_one",
                                 log=log)
            data["rows"] = [r for r in data["rows"] if not (r["problem"] == pk and r["solver"] in solvers)] + rows
            data.update(machine=machine(), budget=budget, rounds=rounds, finished=now())
            data.pop("max_repeats", None)
            records.parent.mkdir(parents=True, exist_ok=True)
            records.write_text(json.dumps(data, indent=1, default=float) + "\n")
    return data


# ---------------------------------------------------------------------------------------
# what the filter buys over the whole pulse and after it (the beam over 3 s)
# ---------------------------------------------------------------------------------------
FILTER_JSON = REPORTS / "flexible_filter_3s.json"
FILTER_T_END = 3.0
FILTER_RTOLS = (1e-3, 1e-4, 1e-5)
FILTER_REF_RTOL = 1e-7
#: (rtol, atol / rtol) of the comparison: atol = rtol as in the sweep, and atol = rtol / 100 as in
#: benchmarks/paper_examples.py (tighter on the small elastic displacements and velocities)
FILTER_CASES = tuple((r, 1.0) for r in FILTER_RTOLS) + ((1e-3, 1e-2), (1e-4, 1e-2))


def filter_horizon(log: Any = print) -> dict[str, Any]:
    """The rotating beam over 3 s (the 2 s pulse and 1 s of free motion after it), bondflow with
    and without the error filter at :data:`FILTER_RTOLS` (no filter: at most
    :data:`CRAWL_MAX_STEPS` steps), one run each; outputs compared with a filtered run at
    :data:`FILTER_REF_RTOL` (a rough self-reference: no convergence check). Writes :data:`FILTER_JSON`."""
    from bondflow_testset import scd  # noqa: PLC0415

    p = CompiledProblem("rotating_beam")
    tf = FILTER_T_END
    idx = p.indices

    def one(rtol: float, filt: bool, max_steps: int, af: float = 1.0) -> dict[str, Any]:
        t0 = time.perf_counter()
        res = solve(p, tf, rtol=rtol, atol=af * rtol, t_eval=[tf], error_filter=filt, max_steps=max_steps,
                    initialize=False)
        wall = time.perf_counter() - t0
        st = res.stats
        row = {"rtol": rtol, "atol": af * rtol, "error_filter": filt, "status": res.status, "message": str(res.message)[:200],
               "steps": st["steps"], "failed_steps": st["failed_steps"], "nre": st["nre"], "nlu": st["nlu"],
               "wall": wall, "t_reached": float(res.t[-1]) if len(res.t) else None,
               "y": [float(v) for v in res.y[-1][idx]] if len(res.t) and res.t[-1] >= tf else None,
               "load1": os.getloadavg()[0]}
        log(f"beam 3 s rtol {rtol:g} filter {filt}: {row['status']} {row['steps']} steps, {row['nlu']} LU, "
            f"{wall:.1f} s, t = {row['t_reached']}")
        return row

    old = json.loads(FILTER_JSON.read_text()) if FILTER_JSON.exists() else {}
    ref = old.get("reference") if old.get("reference", {}).get("rtol") == FILTER_REF_RTOL else None
    ref = ref or one(FILTER_REF_RTOL, True, 2_000_000)
    done = {(r["rtol"], r.get("atol", r["rtol"]), r["error_filter"]): r for r in old.get("rows", [])}
    rows = []
    for r, af in FILTER_CASES:
        for f in (True, False):
            key = (r, af * r, f)
            rows.append(done[key] if key in done else one(r, f, 2_000_000 if f else CRAWL_MAX_STEPS, af))
    for r in rows:
        r["scd"] = scd(np.array(r["y"]), np.array(ref["y"])) if r["y"] is not None and ref["y"] is not None else None
    data = {"t_end": tf, "outputs": list(p.spec.outputs), "reference": ref, "rows": rows,
            "ran_at": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    FILTER_JSON.write_text(json.dumps(data, indent=1) + "\n")
    return data


# ---------------------------------------------------------------------------------------
# the flexible four-bar over 12 s against the rigid one (the report's flexible multibody target)
# ---------------------------------------------------------------------------------------
FOURBAR_JSON = REPORTS / "flexible_fourbar_12s.json"
FOURBAR_SCENE = ROOT / "examples" / "fourbar" / "fourbar.toml"
RIGID_SCENE = ROOT / "examples" / "fourbar" / "fourbar_rigid.toml"
FOURBAR_T_END = 12.0
#: the target: the flexible four-bar's 12 s at the scene's rtol 1e-6 in at most this many steps, and its solve
#: at most this many times the rigid four-bar's
FOURBAR_TARGETS = {"steps": 8_000, "wall_ratio": 50.0}
#: the accuracy check's reference: the same scene at this rtol (atol in proportion)
FOURBAR_REF_RTOL = 1e-9


def fourbar_scene(flexible: bool, error_filter: int | None = None, rtol: float | None = None) -> Any:
    """examples/fourbar/fourbar.toml with its links flexible (its one line ``[effects] on``), or
    fourbar_rigid.toml; ``error_filter``, ``rtol`` (atol in the scene's proportion) instead of the scene's."""
    import re  # noqa: PLC0415

    import bondflow.scenes as scenes  # noqa: PLC0415

    path = FOURBAR_SCENE if flexible else RIGID_SCENE
    text = path.read_text()
    if flexible:
        text = text.replace("on = []", 'on = ["flexible"]', 1)
    if error_filter is not None:
        text = re.sub(r"(?m)^error_filter = .*$", f"error_filter = {error_filter}", text)
    if rtol is not None:
        m = re.search(r"(?m)^rtol = (.*)$", text), re.search(r"(?m)^atol = (.*)$", text)
        ratio = float(m[1][1]) / float(m[0][1])
        text = re.sub(r"(?m)^rtol = .*$", f"rtol = {rtol!r}", text)
        text = re.sub(r"(?m)^atol = .*$", f"atol = {rtol * ratio!r}", text)
    return scenes.loads(text, name=path.stem, file=str(path))


def fourbar_run(flexible: bool) -> dict[str, Any]:
    """One run of the four-bar scene over :data:`FOURBAR_T_END` (:mod:`benchmarks.timing`'s job target):
    ``wall`` the solve, ``total`` read + build + compile + solve."""
    t0 = time.perf_counter()
    scene = fourbar_scene(flexible)
    result = scene.run(t_end=FOURBAR_T_END)
    total = time.perf_counter() - t0
    res, st = result.results, result.results.stats
    a1 = res["crank.beam.e1.a1" if flexible else "crank.theta"][-1]
    return {"wall": result.solve_s, "total": total, "build": scene.build_s, "steps": st["steps"],
            "failed_steps": st["failed_steps"], "nlu": st["nlu"], "nre": st["nre"], "unknowns": scene.dae.n,
            "a1": float(a1), "W": float(res["drive.W"][-1]), "success": result.status == "success"}


def step_holders(dae: Any, t_end: float, windows: tuple[float, ...] = (), **kw: Any) -> dict[str, Any]:
    """One run of ``dae`` to ``t_end`` (solver options ``kw``), noting after every accepted step its size, its
    order and the variable whose (filtered) local error, relative to its weight, was the largest: the one
    that holds the step (``Stepper.limiting``). ``windows``: times that split the run into phases, each
    summarised alike. Untimed (the hook costs); then the cost of one residual and of one pass of the
    error filter at the end state, the best of repeated calls [s]."""
    from collections import Counter  # noqa: PLC0415

    from bondflow.solver.integrator import Integrator  # noqa: PLC0415

    ts, hs, ks, who = [], [], [], []
    box: dict[str, Any] = {}

    def hook(t: float, fraction: float) -> None:
        s = box["integ"].stepper
        ts.append(t)
        hs.append(s.hold)
        ks.append(s.kold)
        lim = s.limiting(1)
        who.append(lim[0][0] if lim else "")

    kw.setdefault("t_eval", [t_end])
    kw.setdefault("max_steps", 2_000_000)
    integ = box["integ"] = Integrator(dae, t_end, progress=hook, **kw)
    t0 = time.perf_counter()
    res = integ.run()
    wall = time.perf_counter() - t0
    st, s = res.stats, integ.stepper
    t_arr, h_arr, who_arr = np.array(ts), np.array(hs), np.array(who)

    def summary(mask: np.ndarray) -> dict[str, Any]:
        n = int(mask.sum())
        c = Counter(who_arr[mask].tolist())
        return {"steps": n, "h_median": float(np.median(h_arr[mask])) if n else None,
                "limiting": [[name, k / max(n, 1)] for name, k in c.most_common(8) if name]}

    edges = (0.0, *windows, t_end)
    phases = [{"from": a, "to": b, **summary((t_arr > a) & (t_arr <= b))} for a, b in zip(edges, edges[1:])]
    y, yp = s.y, s.yp
    costs = {"residual_s": _best_of(lambda: dae.residual(res.t[-1], y, yp))}
    if s.error_filter and s._jyp is not None:
        # (the rows a step filters at its last order: the estimate and the history rows order selection reads)
        rows = np.vstack([s.e, *s.phi[filtered_rows(s.kold, s.max_order)]])
        costs["filter_pass_s"] = _best_of(lambda: s._filter(rows)) / s.filter_passes
    orders = Counter(ks)
    return {**summary(np.ones(len(t_arr), dtype=bool)), "status": res.status, "t_reached": float(res.t[-1]),
            "steps": st["steps"], "failed_steps": st["failed_steps"], "nlu": st["nlu"], "nre": st["nre"],
            "wall_hooked": wall, "error_filter_passes": st.get("error_filter_passes"),
            "max_order": st.get("max_order"), "h_max": float(np.max(h_arr)) if len(h_arr) else None,
            "orders": {str(k): v / len(ks) for k, v in sorted(orders.items())}, "phases": phases, **costs,
            "result": res}


def _best_of(call: Any, repeats: int = 200) -> float:
    """The best time of ``call()`` [s] over ``repeats`` calls."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def fourbar_diagnose(flexible: bool = True, error_filter: int | None = None, rtol: float | None = None,
                     max_steps: int = 2_000_000) -> dict[str, Any]:
    """:func:`step_holders` of the four-bar scene over :data:`FOURBAR_T_END` (``error_filter``, ``rtol``
    instead of the scene's), with the crank angle ``a1`` and the work ``W`` at the end."""
    scene = fourbar_scene(flexible, error_filter, rtol)
    dae = scene.compile()
    kw = scene.settings(FOURBAR_T_END)
    t_end = kw.pop("t_end")
    d = step_holders(dae, t_end, max_steps=max_steps, **kw)
    res = d.pop("result")
    a1 = res["crank.beam.e1.a1" if flexible else "crank.theta"][-1]
    return {"flexible": flexible, "error_filter": error_filter, "rtol": kw["rtol"], "atol": kw["atol"], **d,
            "a1": float(a1), "W": float(res["drive.W"][-1])}


#: the passes of the error filter compared (:func:`filter_passes`)
PASSES = (1, 2, 3, 4, 5, 6, 8)
#: the rotating beam's comparison of passes: rtol, atol over :data:`FILTER_T_END`
PASSES_BEAM = (1e-4, 1e-6)


def filter_passes(fourbar_ref: dict[str, Any], log: Any = print) -> dict[str, Any]:
    """Steps, LUs and accuracy against the number of passes of the error filter, one untimed run each:
    the flexible four-bar over :data:`FOURBAR_T_END` at the scene's tolerances (crank angle ``a1`` and work
    ``W`` at the end against ``fourbar_ref``), and the rotating beam at 7 N m over :data:`FILTER_T_END` at
    :data:`PASSES_BEAM` (hub angle, tip x, y against the rtol 1e-7 run of :func:`filter_horizon`)."""
    fourbar = []
    for passes in PASSES:
        d = fourbar_diagnose(True, passes)
        row = {k: d[k] for k in ("error_filter", "status", "steps", "failed_steps", "nlu", "h_median", "limiting")}
        row.update(da1=d["a1"] - fourbar_ref["a1"], dW=(d["W"] - fourbar_ref["W"]) / fourbar_ref["W"])
        log(f"four-bar, {passes} passes: {row['steps']} steps, crank angle {row['da1']:.2e} rad, W {row['dW']:.2e}")
        fourbar.append(row)
    beam = []
    ref = json.loads(FILTER_JSON.read_text())["reference"]
    p = CompiledProblem("rotating_beam")
    rtol, atol = PASSES_BEAM
    for passes in (1, 2, 5):
        res = solve(p, FILTER_T_END, rtol=rtol, atol=atol, t_eval=[FILTER_T_END], error_filter=passes,
                    initialize=False)
        err = float(np.max(np.abs(res.y[-1][p.indices] - np.array(ref["y"]))))
        st = res.stats
        beam.append({"error_filter": passes, "status": res.status, "steps": st["steps"],
                     "failed_steps": st["failed_steps"], "nlu": st["nlu"], "error": err})
        log(f"beam 7 N m, {passes} passes: {st['steps']} steps, error {err:.2e}")
    return {"fourbar": fourbar, "beam": beam, "beam_rtol": rtol, "beam_atol": atol, "beam_t_end": FILTER_T_END,
            "beam_reference_rtol": ref["rtol"]}


def fourbar_12s(rounds: int = 3, log: Any = print) -> dict[str, Any]:
    """The flexible four-bar scene (two passes of the error filter, as the scene asks) and the rigid one over
    12 s at the scenes' rtol 1e-6, alternating in fresh processes (a new interpreter each), ``rounds`` rounds;
    then, untimed, what holds the step (:func:`fourbar_diagnose`) with one and two passes and in the rigid
    model, and the flexible scene at :data:`FOURBAR_REF_RTOL` as the accuracy's reference. Writes
    :data:`FOURBAR_JSON`."""
    from .timing import Job, Runner, alternate, machine, now, paired_ratios, summary  # noqa: PLC0415

    data: dict[str, Any] = {"t_end": FOURBAR_T_END, "scene": "examples/fourbar/fourbar.toml",
                            "rigid_scene": "examples/fourbar/fourbar_rigid.toml", "targets": FOURBAR_TARGETS,
                            "rounds": rounds, "started": now(), "load_start": list(os.getloadavg()),
                            "machine": machine()}
    jobs = [Job(k, "benchmarks.flexible_problems:fourbar_run", {"flexible": k == "flexible"},
                env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}) for k in ("flexible", "rigid")]
    with Runner("spawn", timeout=1800.0) as runner:
        res = alternate(jobs, rounds, runner, log=log)
    data["timed"] = {k: [{**r.get("fields", {}), "wall": r.get("best"), "round": r["round"], "pid": r.get("pid"),
                          "repeats": r.get("repeats"), "load1_start": r.get("load1_start"),
                          "load1_end": r.get("load1_end"), "error": r.get("error")} for r in rs]
                     for k, rs in res.items()}
    sf, sr = summary(res["flexible"]), summary(res["rigid"])
    per = paired_ratios(res["flexible"], res["rigid"])
    tot = [a["fields"]["total"] / b["fields"]["total"] for a, b in zip(res["flexible"], res["rigid"])
           if "error" not in a and "error" not in b]
    data["summary"] = {"flexible": {"wall": sf["wall"], **sf["fields"]}, "rigid": {"wall": sr["wall"], **sr["fields"]},
                       "wall_ratio": sf["wall"] / sr["wall"], "wall_ratio_rounds": [min(per), max(per)],
                       "total_ratio": float(np.median(tot)) if tot else None}
    log(f"flexible/rigid solve {data['summary']['wall_ratio']:.1f} (rounds {per}), totals {tot}")
    data["diagnosis"] = []
    for flexible, passes in ((True, None), (True, 1), (False, None)):
        d = fourbar_diagnose(flexible, passes)
        log(f"diagnosis flexible={flexible} passes={passes}: {d['steps']} steps, h median {d['h_median']:.3g}, "
            f"orders {d['orders']}, limiting {d['limiting'][:3]}")
        data["diagnosis"].append(d)
    ref = fourbar_diagnose(True, None, FOURBAR_REF_RTOL)
    log(f"reference rtol {FOURBAR_REF_RTOL:g}: {ref['steps']} steps, a1 {ref['a1']!r}, W {ref['W']!r}")
    data["reference"] = {k: ref[k] for k in ("rtol", "atol", "error_filter", "status", "steps", "a1", "W",
                                             "wall_hooked")}
    data["passes"] = filter_passes(data["reference"], log)
    data.update(finished=now(), load_end=list(os.getloadavg()))
    FOURBAR_JSON.write_text(json.dumps(data, indent=1, default=float) + "\n")
    return data


# ---------------------------------------------------------------------------------------
# what holds the step in the rotating beam and in a beam spun up by a prescribed angle
# ---------------------------------------------------------------------------------------
HOLDERS_JSON = REPORTS / "flexible_holders.json"
#: the spin-up's run: elements, rtol, end time [s], the times that split it into phases (the spin-up ends
#: at 15 s, at 6 rad/s after)
SPIN = {"n": 10, "rtol": 1e-6, "t_end": 20.0, "windows": (5.0, 10.0, 15.0)}


def flexible_holders(log: Any = print) -> dict[str, Any]:
    """:func:`step_holders` of the rotating beam at 7 N m over :data:`FILTER_T_END` (rtol 1e-6, atol 1e-8,
    as in benchmarks/paper_examples.py; phases: the 2 s pulse and the free vibration after), and of the
    10-element beam of :mod:`bondflow_beam.examples.spin_up` over :data:`SPIN` with two sets of atol: that
    of its test (positions 1e-6, velocities 1e-2) and 1e-8 on every unknown (with one pass of the filter,
    the beam's, and with five); the spin-up's accuracy is the mean tip stretch after the spin-up against
    its closed form. Writes :data:`HOLDERS_JSON`."""
    from bondflow_beam.examples.spin_up import L, STRETCH, TS, atol, spun_beam  # noqa: PLC0415

    runs = []
    p = CompiledProblem("rotating_beam")
    d = step_holders(p, FILTER_T_END, (2.0,), rtol=1e-6, atol=1e-8, initialize=False)
    d.pop("result")
    runs.append({"case": "rotating beam, T0 = 7 N m", "rtol": 1e-6, "atol": "1e-8", **d})
    log(f"beam 7 N m: {d['steps']} steps, held by {d['limiting'][:3]}")
    n, tf = SPIN["n"], SPIN["t_end"]
    for label, passes in (("positions 1e-6, velocities 1e-2", None), ("1e-8", None), ("1e-8", 5)):
        dae = spun_beam(n).compile()
        a = atol(dae) if label != "1e-8" else 1e-8
        extra = {} if passes is None else {"error_filter": passes}
        d = step_holders(dae, tf, SPIN["windows"], rtol=SPIN["rtol"], atol=a,
                         t_eval=np.linspace(0.0, tf, int(40 * tf) + 1), **extra)
        res = d.pop("result")
        th, x, y = res["drive.theta"], res[f"beam.e{n}.x2"], res[f"beam.e{n}.y2"]
        after = res.t > TS
        stretch = float(np.mean(np.cos(th[after]) * x[after] + np.sin(th[after]) * y[after] - L))
        late = d["phases"][-1]
        revs = (late["to"] - late["from"]) * 6.0 / (2 * math.pi)
        case = f"spin-up beam, {n} elements" + ("" if passes is None else f", {passes} filter passes")
        runs.append({"case": case, "rtol": SPIN["rtol"], "atol": label, **d,
                     "stretch_error": stretch / STRETCH - 1, "steps_per_rev": late["steps"] / revs})
        log(f"{case}, atol {label}: {d['steps']} steps ({late['steps'] / revs:.0f} a revolution at 6 rad/s), "
            f"stretch error {stretch / STRETCH - 1:.1e}, held by {late['limiting'][:3]}")
    data = {"runs": runs, "ran_at": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    HOLDERS_JSON.write_text(json.dumps(data, indent=1, default=float) + "\n")
    return data


# ---------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.flexible_problems", description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", choices=list(SPECS), default=list(SPECS))
    ap.add_argument("--reference", action="store_true", help="compute the self-reference (minutes)")
    ap.add_argument("--solvers", nargs="+", default=None, help="default: all of solver_specs()")
    ap.add_argument("--sweep", action="store_true", help="run the work-precision sweep (tens of minutes)")
    ap.add_argument("--budget", type=float, default=60.0,
                    help="seconds; a slower run ends the sweep of its (problem, solver) pair")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of fresh processes per (problem, tolerance)")
    ap.add_argument("--mode", choices=("fork", "spawn"), default="fork", help="how each run gets its fresh process")
    ap.add_argument("--filter-3s", action="store_true", help="the beam over 3 s with and without the filter")
    ap.add_argument("--fourbar-12s", action="store_true",
                    help="the flexible four-bar over 12 s against the rigid one, and what holds its step")
    ap.add_argument("--holders", action="store_true",
                    help="what holds the step in the rotating beam and in the spin-up beam (about 2 min)")
    ap.add_argument("--report", action="store_true", help="rebuild docs/benchmarks.md from the saved records")
    args = ap.parse_args(argv)
    if args.reference:
        compute_reference(args.problems)
    if args.sweep:
        run_sweep(args.problems, args.solvers or list(solver_specs()), budget=args.budget, rounds=args.rounds,
                  mode=args.mode)
    if args.filter_3s:
        filter_horizon()
    if args.fourbar_12s:
        fourbar_12s(rounds=args.rounds)
    if args.holders:
        flexible_holders()
    if args.report:
        from .report import write  # noqa: PLC0415

        print(f"wrote {write()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
