"""RC ladder scaling: total time (build + compile + solve) from N = 10 to 10,000 stages.

The RC ladder of the reference problems (:class:`bondflow_testset.RCLadder`: a 1 V, 0.05 Hz sine source; N stages of a
1 Ohm resistor and a 1 F capacitor to ground; t in [0, 10] s), solved at
rtol 1e-6, atol 1e-8, by

- bondflow: built from elementary components
  (:func:`bondflow_testset.rc_ladder_bond_graph.rc_ladder_model`), compiled
  (5N + 1 unknowns), solved by bondflow's BDF. Total = build the model +
  compile + solve. The component kernels are derived once per process and
  cached; the cold first compile is reported apart. The solve includes
  reading the answer (capacitor 1's voltage) by name. A second series compiles
  with ``eliminate=True`` (explicit algebraic elimination: N + 1 unknowns).
- the floor: the ladder written by hand as N capacitor voltages
  (:class:`bondflow_testset.RCLadder`), with scipy's BDF and its sparse
  constant Jacobian, and with CasADi's IDAS (SX expressions built and
  compiled, then integrated; total = build + integrate).
- BondGraphTools 0.4.6: only its equation derivation
  (``model.constitutive_relations``) runs here (its ``simulate`` needs
  scikits.odes, which does not build); each N runs in a child process
  limited to :data:`BGT_LIMIT` seconds, up to the first N that does not
  finish. numpy 2 dropped ``np.NaN``, which BondGraphTools still uses: the
  child sets ``np.NaN = np.nan`` first. The source is a constant effort
  source (the sympy work of the derivation does not depend on the source
  law; a time-varying source needs BondGraphTools' control variables, whose
  ``lambdify`` on ``sympy.symarray`` fails with sympy 1.14).

Each point is measured by :mod:`benchmarks.timing`: at each N the four series alternate in fresh
processes over :data:`ROUNDS` rounds, each process the best of a few runs after a warm-up run (so
the kernels are derived or read from the disk cache once, outside the figures: "warm"), each run
after a ``gc.collect()``; a point is the median of its rounds. The cold first compile, which derives
the kernels with the disk cache off, is a process of its own.

Published totals of other tools are other machines and say so.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from typing import Any, Callable


from .timing import Job, Policy, Runner, alternate, machine, now, summary

from bondflow.compile import kernels
from bondflow.solver.linear import DENSE_MAX_N
from bondflow.solver import solve
from bondflow_testset import RCLadder
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

SIZES = (10, 30, 100, 300, 1000, 3000, 10000)
RTOL, ATOL = 1e-6, 1e-8
T_END = 10.0
#: Seconds allowed to one BondGraphTools derivation.
BGT_LIMIT = 60.0
BGT_SIZES = (2, 5, 10, 20, 40)

#: Rounds of fresh processes per N.
ROUNDS = 3
#: Every process times at least two runs after its warm-up (a run at N = 10,000 takes ~1 s, and its
#: warm-up pays for reading the kernels, which the figures leave out).
POLICY = Policy(min_repeats=2, max_repeats=5, process_budget=1.0, long_run=float("inf"))
#: The project's target: bondflow's total at N = 10,000 at most this many times the best floor's.
TARGET_RATIO = 5.0
#: Published totals (build + simulate) of other tools, from other machines; the sympy-based toolkit's
#: figures are its equation derivation on a machine of this project's kind.
PUBLISHED = {
    "ModelingToolkit": [(5, 0.042), (1000, 52.5), (4000, 1148.0)],
    "OpenModelica": [(5, 2.9), (1000, 66.8), (4000, 393.0)],
    "a sympy-based Python bond-graph toolkit (equation derivation only)": [(20, 13.0), (40, 51.0)],
}


def bondflow_point(N: int, eliminate: bool = False) -> dict[str, Any]:
    t0 = time.perf_counter()
    model = rc_ladder_model(N)
    t1 = time.perf_counter()
    dae = model.compile(eliminate=eliminate)
    t2 = time.perf_counter()
    res = solve(dae, T_END, rtol=RTOL, atol=ATOL, t_eval=[T_END])
    v1 = float(res["c1.port.e"][-1])  # the answer read by name is part of the total (the floor's is an array)
    t3 = time.perf_counter()
    ref = RCLadder(N).reference
    err = abs(v1 - ref.y[0]) / abs(ref.y[0]) if ref is not None else None
    return {"N": N, "unknowns": dae.n, "build": t1 - t0, "compile": t2 - t1, "solve": t3 - t2, "total": t3 - t0,
            "wall": t3 - t0, "steps": res.stats["steps"], "nlu": res.stats["nlu"], "status": res.status,
            "success": res.status == "success", "rel_err_v1": err,
            "note": "" if res.status == "success" else f"FAILED: {res.message[:100]}"}


def scipy_floor_point(N: int) -> dict[str, Any]:
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    t0 = time.perf_counter()
    prob = RCLadder(N)
    ode = prob.ode_form()
    sol = solve_ivp(ode.fun, (0.0, T_END), ode.z0, method="BDF", jac=ode.jac, rtol=RTOL, atol=ATOL)
    total = time.perf_counter() - t0
    return {"N": N, "total": total, "wall": total, "steps": len(sol.t) - 1, "success": bool(sol.success),
            "status": "success" if sol.success else "failed", "note": "" if sol.success else f"FAILED: {sol.message}"}


def casadi_floor_point(N: int) -> dict[str, Any]:
    from .peers import run_casadi  # noqa: PLC0415

    t0 = time.perf_counter()
    r = run_casadi(RCLadder(N), RTOL, ATOL, t_end=T_END)
    total = time.perf_counter() - t0
    return {"N": N, "total": total, "wall": total, "build": r.build, "solve": r.wall, "steps": r.steps,
            "success": bool(r.success), "status": "success" if r.success else "failed",
            "note": "" if r.success else f"FAILED: {r.message[:100]}"}


_BGT_CHILD = textwrap.dedent("""
    import time, warnings, sys
    import numpy as np
    np.NaN = np.nan  # numpy 2 removed the alias BondGraphTools 0.4.6 still uses
    warnings.simplefilter("ignore")
    import BondGraphTools as bgt
    N = int(sys.argv[1])
    t0 = time.perf_counter()
    m = bgt.new(name="ladder")
    se = bgt.new("Se", value=1.0)
    n0 = bgt.new("0")
    bgt.add(m, se, n0)
    bgt.connect(se, n0)
    prev = n0
    for k in range(N):
        s, r, node, c = bgt.new("1"), bgt.new("R", value=1.0), bgt.new("0"), bgt.new("C", value=1.0)
        bgt.add(m, s, r, node, c)
        bgt.connect(prev, s); bgt.connect(s, r); bgt.connect(s, node); bgt.connect(node, c)
        prev = node
    t1 = time.perf_counter()
    rel = m.constitutive_relations
    t2 = time.perf_counter()
    assert len(rel) == N, (len(rel), N)
    print(f"{t1 - t0!r} {t2 - t1!r}")
""")


def bgt_point(N: int, limit: float = BGT_LIMIT) -> dict[str, Any]:
    try:
        import BondGraphTools  # noqa: F401, PLC0415
    except Exception as exc:  # noqa: BLE001
        return {"N": N, "total": None, "note": f"BondGraphTools not installed ({exc})"}
    try:
        p = subprocess.run([sys.executable, "-c", _BGT_CHILD, str(N)], capture_output=True, text=True,
                           timeout=limit)
    except subprocess.TimeoutExpired:
        return {"N": N, "total": None, "note": f"over {limit:.0f} s (stopped)"}
    if p.returncode != 0:
        return {"N": N, "total": None, "note": "failed: " + (p.stderr.strip().splitlines() or ["?"])[-1][:120]}
    build, derive = map(float, p.stdout.split()[-2:])
    return {"N": N, "total": build + derive, "build": build, "derive": derive,
            "note": "equation derivation only"}


def point(series: str, N: int) -> dict[str, Any]:
    """One run of a series at N (:mod:`benchmarks.timing`'s job target); ``wall`` is the total."""
    fns: dict[str, Callable[[int], dict[str, Any]]] = {
        "bondflow": bondflow_point, "bondflow-eliminate": lambda N: bondflow_point(N, True),
        "floor-scipy": scipy_floor_point, "floor-casadi": casadi_floor_point}
    return fns[series](N)


def cold_compile() -> dict[str, Any]:
    """The first compile in a process with the disk cache off: N = 10, deriving the R, C, MSE and
    Sine kernels (a job target: its warm-up is the measurement)."""
    os.environ["BONDFLOW_CACHE_DIR"] = "off"  # (this child only)
    kernels._CACHE.clear()
    t = time.perf_counter()
    rc_ladder_model(10).compile()
    return {"wall": time.perf_counter() - t, "success": True}


SERIES = {
    "bondflow": "bondflow (bond graph: build + compile + solve)",
    "bondflow-eliminate": "bondflow, compile(eliminate=True) (N + 1 unknowns)",
    "floor-scipy": "floor: hand-written ODE, scipy BDF",
    "floor-casadi": "floor: hand-written ODE, CasADi IDAS (build + solve)",
}


def run(sizes: tuple[int, ...] = SIZES, log: Callable[[str], Any] | None = print, *, rounds: int = ROUNDS,
        mode: str = "fork") -> dict[str, Any]:
    """All series; a dict for JSON and :func:`benchmarks.report.plot_scaling`."""
    series: dict[str, Any] = {k: {"label": v, "points": []} for k, v in SERIES.items()}
    series["bondgraphtools"] = {"label": "BondGraphTools 0.4.6 (equation derivation only)", "points": []}
    started, load = now(), list(os.getloadavg())
    with Runner(mode, policy=POLICY) as runner:
        cold = runner.run(Job("cold", "benchmarks.scaling:cold_compile"), policy=Policy(long_run=0.0))
        for N in sizes:
            jobs = [Job(k, "benchmarks.scaling:point", {"series": k, "N": N}, single_thread_blas=5 * N + 1 <= DENSE_MAX_N)
                    for k in SERIES]
            results = alternate(jobs, rounds, runner)
            for k in SERIES:
                s = summary(results[k])
                if "error" in s:
                    p = {"N": N, "total": None, "note": f"failed: {s['error'].strip().splitlines()[-1][:100]}"}
                else:
                    p = {**s["fields"], "total": s["wall"], "totals": s["walls"], "runs": s["repeats"],
                         "load1": s["load1"]}
                    p.pop("wall", None)
                series[k]["points"].append(p)
                if log:
                    log(f"scaling {k:18s} N = {N:6d}: total {p['total'] if p['total'] is None else round(p['total'], 4)} s "
                        f"(rounds {[round(x, 4) for x in p.get('totals', [])]}) {p.get('note', '')}")
    for N in BGT_SIZES:
        p = bgt_point(N)
        series["bondgraphtools"]["points"].append(p)
        if log:
            log(f"scaling BondGraphTools N = {N}: {p.get('total')} {p.get('note')}")
        if p.get("total") is None:
            break
    return {"series": series, "published": {k: v for k, v in PUBLISHED.items()},
            "cold_compile": cold.get("best"), "target_ratio": TARGET_RATIO, "rounds": rounds,
            "machine": machine(), "started": started, "load_start": load, "finished": now(),
            "load_end": list(os.getloadavg())}


def ratios(scal: dict[str, Any]) -> list[dict[str, Any]]:
    """Per N: bondflow's totals over the best floor's (default compile and eliminate=True)."""
    pts = {k: {p["N"]: p for p in s["points"] if p.get("total")} for k, s in scal["series"].items()}
    out = []
    for N in sorted(pts.get("bondflow", {})):
        floors = [pts[f][N]["total"] for f in ("floor-scipy", "floor-casadi") if N in pts.get(f, {})]
        if not floors:
            continue
        floor = min(floors)
        row = {"N": N, "floor": floor, "floor_is": "scipy BDF" if floor == pts["floor-scipy"].get(N, {}).get("total")
               else "CasADi IDAS"}
        for k in ("bondflow", "bondflow-eliminate"):
            if N in pts.get(k, {}):
                b = pts[k][N]
                row[k] = {"total": b["total"], "ratio": b["total"] / floor, "build": b.get("build"),
                          "compile": b.get("compile"), "solve": b.get("solve"), "unknowns": b.get("unknowns")}
        out.append(row)
    return out
