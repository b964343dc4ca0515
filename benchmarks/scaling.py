"""RC ladder scaling: total time (build + compile + solve) from N = 10 to 10,000 stages.

The ladder of shared/REFERENCES.md (1 V, 0.05 Hz sine source; N stages of a
1 Ohm resistor and a 1 F capacitor to ground; t in [0, 10] s), solved at
rtol 1e-6, atol 1e-8, by

- bondflow: built from elementary components
  (:func:`bondflow.reference.rc_ladder_bond_graph.rc_ladder_model`), compiled
  (5N + 1 unknowns), solved by bondflow's BDF. Total = build the model +
  compile + solve. The component kernels are derived once per process and
  cached; the cold first compile is reported apart. The solve includes
  reading the answer (capacitor 1's voltage) by name. A second series compiles
  with ``eliminate=True`` (explicit algebraic elimination: N + 1 unknowns).
- the floor: the ladder written by hand as N capacitor voltages
  (:class:`bondflow.reference.RCLadder`), with scipy's BDF and its sparse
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

Each point is the median of repeated runs in one process, each run after a
``gc.collect()`` (as timeit would, but with the collector left on).

Published totals of other tools are other machines and say so.
"""

from __future__ import annotations

import gc
import os
import statistics
import subprocess
import sys
import textwrap
import time
from typing import Any, Callable

import numpy as np

from bondflow.compile import kernels
from bondflow.reference import RCLadder
from bondflow.reference.rc_ladder_bond_graph import rc_ladder_model
from bondflow.solver import solve

SIZES = (10, 30, 100, 300, 1000, 3000, 10000)
RTOL, ATOL = 1e-6, 1e-8
T_END = 10.0
#: Seconds allowed to one BondGraphTools derivation.
BGT_LIMIT = 60.0
BGT_SIZES = (2, 5, 10, 20, 40)

#: shared/REFERENCES.md, RC ladder: published totals (build + simulate), other machines.
PUBLISHED = {
    "ModelingToolkit": [(5, 0.042), (1000, 52.5), (4000, 1148.0)],
    "OpenModelica": [(5, 2.9), (1000, 66.8), (4000, 393.0)],
    "a sympy-based Python bond-graph toolkit (equation derivation only)": [(20, 13.0), (40, 51.0)],
}


def _repeats(N: int) -> int:
    return 5 if N <= 300 else 3


def _median_of(fn: Callable[[], dict[str, Any]], reps: int) -> dict[str, Any]:
    runs = []
    for _ in range(reps):
        # each run starts from a collected heap: the cyclic garbage of the run before (a 10,000-stage
        # model and its DAE) would otherwise be freed inside the next one's build (50-80 ms)
        gc.collect()
        runs.append(fn())
    out = dict(runs[0])
    for key in ("build", "compile", "solve", "total"):
        if key in out and out[key] is not None:
            out[key] = statistics.median(r[key] for r in runs)
    out["runs"] = reps
    return out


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
            "steps": res.stats["steps"], "nlu": res.stats["nlu"], "status": res.status, "rel_err_v1": err,
            "note": "" if res.status == "success" else f"FAILED: {res.message[:100]}"}


def scipy_floor_point(N: int) -> dict[str, Any]:
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    t0 = time.perf_counter()
    prob = RCLadder(N)
    ode = prob.ode_form()
    sol = solve_ivp(ode.fun, (0.0, T_END), ode.z0, method="BDF", jac=ode.jac, rtol=RTOL, atol=ATOL)
    total = time.perf_counter() - t0
    return {"N": N, "total": total, "steps": len(sol.t) - 1, "status": "success" if sol.success else "failed",
            "note": "" if sol.success else f"FAILED: {sol.message}"}


def casadi_floor_point(N: int) -> dict[str, Any]:
    from .peers import run_casadi  # noqa: PLC0415

    t0 = time.perf_counter()
    r = run_casadi(RCLadder(N), RTOL, ATOL, t_end=T_END)
    total = time.perf_counter() - t0
    return {"N": N, "total": total, "build": r.build, "solve": r.wall, "steps": r.steps,
            "status": "success" if r.success else "failed", "note": "" if r.success else f"FAILED: {r.message[:100]}"}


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


def run(sizes: tuple[int, ...] = SIZES, log: Callable[[str], Any] | None = print) -> dict[str, Any]:
    """All series; a dict for JSON and :func:`benchmarks.report.plot_scaling`."""
    kernels._CACHE.clear()
    os.environ["BONDFLOW_CACHE_DIR"] = "off"  # cold: derived, not read from the disk cache
    t = time.perf_counter()
    rc_ladder_model(10).compile()
    cold = time.perf_counter() - t
    series: dict[str, Any] = {
        "bondflow": {"label": "bondflow (bond graph: build + compile + solve)", "points": []},
        "bondflow-eliminate": {"label": "bondflow, compile(eliminate=True) (N + 1 unknowns)", "points": []},
        "floor-scipy": {"label": "floor: hand-written ODE, scipy BDF", "points": []},
        "floor-casadi": {"label": "floor: hand-written ODE, CasADi IDAS (build + solve)", "points": []},
        "bondgraphtools": {"label": "BondGraphTools 0.4.6 (equation derivation only)", "points": []},
    }
    for N in sizes:
        for key, fn in (("bondflow", bondflow_point), ("bondflow-eliminate", lambda N: bondflow_point(N, True)),
                        ("floor-scipy", scipy_floor_point), ("floor-casadi", casadi_floor_point)):
            p = _median_of(lambda: fn(N), _repeats(N))
            series[key]["points"].append(p)
            if log:
                log(f"scaling {key:13s} N = {N:6d}: total {p['total']:.4f} s (x{p['runs']}) {p.get('note', '')}")
    for N in BGT_SIZES:
        p = bgt_point(N)
        series["bondgraphtools"]["points"].append(p)
        if log:
            log(f"scaling BondGraphTools N = {N}: {p.get('total')} {p.get('note')}")
        if p.get("total") is None:
            break
    notes = [f"bondflow's first (cold) compile in a process, N = 10, deriving the R, C, MSE and Sine kernels: "
             f"{cold:.3f} s; the table's bondflow figures are warm (kernels cached), medians of the stated runs."]
    f = {p["N"]: p for p in series["floor-scipy"]["points"]}
    c = {p["N"]: p for p in series["floor-casadi"]["points"]}
    for key, label in (("bondflow", "bondflow"), ("bondflow-eliminate", "bondflow, eliminate=True,")):
        b = {p["N"]: p for p in series[key]["points"]}
        for N in sizes:
            if not (N in b and N in f and b[N].get("total") and f[N].get("total")):
                continue
            floor = min(f[N]["total"], c[N]["total"] if c.get(N, {}).get("total") else np.inf)
            notes.append(f"N = {N:,}: {label} {b[N]['unknowns']} unknowns, build {b[N]['build']:.3g} s, compile "
                         f"{b[N]['compile']:.3g} s, solve {b[N]['solve']:.3g} s ({b[N]['steps']} steps, "
                         f"{b[N]['nlu']} LU); total / best floor = {b[N]['total'] / floor:.1f} "
                         "(target at N = 10,000: <= 5)")
    return {"series": series, "published": {k: v for k, v in PUBLISHED.items()}, "cold_compile": cold,
            "description": ("Target (issue 7): bondflow's total at N = 10,000 within 5x of the floor. Published "
                            "figures are from other machines (shared/REFERENCES.md) and are plotted dotted."),
            "notes": notes, "finished": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
