"""RC ladder scaling, N = 100 to 100,000 cells: total time and memory, every measurement a fresh process.

The RC ladder of the reference problems (:class:`bondflow_testset.RCLadder`: a 1 V, 0.05 Hz sine source;
N cells of a 1 Ohm resistor in series and a 1 F capacitor to ground; t in [0, 10] s, rtol 1e-6, atol 1e-8),
five ways (:data:`SERIES`):

- ``floor``: the ladder written by hand as an ODE in the N capacitor voltages, scipy's BDF
  (``solve_ivp(method="BDF")``) with its analytic sparse Jacobian; total = make the ODE + solve. The
  targets are ratios to this floor.
- ``casadi``: the same hand-written ODE in CasADi IDAS (SX expressions built and compiled, then
  integrated; total = build + integrate), a second floor, up to :data:`CASADI_MAX` cells.
- ``python``: bondflow through the Python API (:func:`bondflow_testset.rc_ladder_bond_graph.rc_ladder_model`),
  the default compile (``eliminate="auto"``: N + 1 unknowns here), :meth:`simulate` (its settings and start
  checked), and capacitor 1's voltage read by name; total = build + compile + simulate + read.
- ``full``: the same with ``compile(eliminate=False)`` (every port variable that alias elimination leaves an
  unknown: 5N + 1), the compile that was the default before ``"auto"``.
- ``scene``: the same model written as a flat scene file (every component and bond a line of TOML,
  :func:`flat_scene`, written to a file before the clock starts), run by :meth:`bondflow.scenes.Scene.run` in
  memory; total = read + construct + compile + run + read; up to :data:`SCENE_MAX` cells.

Every measurement is a new interpreter (:class:`benchmarks.timing.Runner` in ``"spawn"`` mode, one BLAS and
OpenMP thread: the machine is shared and has two cores): it imports, makes a warm-up run at
:data:`WARM_UP` cells (kernels from the disk cache, the first-call costs of numpy, scipy and the solver on
the paths of the large runs), collects garbage, notes its RSS and resets the kernel's high-water mark to it,
then times one run at N and reports the growth of its peak RSS (``VmHWM``) over that. In-process repeats
flatter the floor (its second ``solve_ivp`` is faster than its first), so nothing is repeated in a process;
instead the series alternate in a rotated order (:func:`benchmarks.timing.round_order`) at each N, and
every round goes through every size (up to its :data:`ROUNDS`), so that a change of the machine's load weighs
on all sizes alike; a point is the median of its rounds, a ratio the median of its rounds' ratios. Each
process records the 1-minute load before and after it, as every job of the harness does.

Besides: the cold first compile (N = 10, the kernels derived with the disk cache off, a process of its own);
BondGraphTools 0.4.6's equation derivation (``model.constitutive_relations``; its ``simulate`` needs
scikits.odes, which does not build), each N a child limited to :data:`BGT_LIMIT` seconds up to the first that
does not finish (numpy 2 dropped ``np.NaN``, which it still uses: the child sets it first; the source is a
constant effort source, since a time-varying one needs its control variables, whose ``lambdify`` on
``sympy.symarray`` fails with sympy 1.14); and published totals of other tools, from other machines.

``python -m benchmarks.scaling`` (or ``python -m benchmarks``) writes benchmarks/reports/scaling.json, which
:func:`benchmarks.report.scaling_section` reads; ``--sizes``, ``--rounds`` choose less, ``--no-bgt`` skips
BondGraphTools.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import tomllib
from pathlib import Path
from typing import Any
from collections.abc import Callable

from .timing import Job, Policy, Runner, machine, now, paired_ratios, round_order

from bondflow.collector import collector_paused
from bondflow.compile import kernels
from bondflow_testset import RCLadder
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

ROOT = Path(__file__).resolve().parents[1]
JSON = ROOT / "benchmarks" / "reports" / "scaling.json"

SIZES = (100, 300, 1_000, 3_000, 10_000, 30_000, 100_000)
SERIES = ("floor", "casadi", "python", "full", "scene")
LABELS = {"floor": "floor: hand-written ODE, scipy BDF", "casadi": "hand-written ODE, CasADi IDAS",
          "python": "bondflow, Python API (default compile)", "full": "bondflow, compile(eliminate=False)",
          "scene": "bondflow, flat scene file"}
#: the flat scene's largest size (its text at 100,000 cells is 20 MB, whose parse alone takes ~7 s)
SCENE_MAX = 30_000
#: CasADi's largest size (its SX graph and generated code grow with N; a floor beside scipy's)
CASADI_MAX = 30_000
#: rounds per size (the targets' sizes 10,000 and 100,000 the most; a 100,000-cell run of the full compile
#: takes ~10 s; the whole run ~10-15 minutes on two shared cores)
ROUNDS = {100: 7, 300: 7, 1_000: 7, 3_000: 7, 10_000: 11, 30_000: 5, 100_000: 9}
RTOL, ATOL, T_END = 1e-6, 1e-8, 10.0
#: The targets: the default compile's total against the floor's (at 10,000 and 100,000 cells), the flat
#: scene's against the Python API's (10,000), and the RSS growth against the floor's (100,000).
TARGETS = {"python/floor": {10_000: 2.0, 100_000: 2.5}, "scene/python": {10_000: 1.5},
           "RSS python/floor": {100_000: 4.0}}
#: The warm-up run's cells: above 150 unknowns, so that it takes the paths of the large runs (the
#: elimination, the sparse and banded LU, scipy's sparse BDF) and their first-call costs stay out.
WARM_UP = 200
#: Each child's environment: one BLAS and OpenMP thread.
THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: What a child imports before its job (the harness' default also imports every peer and plugin).
PRELOAD = ("numpy", "scipy.integrate", "scipy.sparse.linalg", "threadpoolctl", "bondflow", "bondflow.solver",
           "bondflow_testset", "benchmarks.scaling")
#: Seconds allowed to one BondGraphTools derivation.
BGT_LIMIT = 60.0
BGT_SIZES = (2, 5, 10, 20, 40)
#: Published totals (build + simulate) of other tools, from other machines; the sympy-based toolkit's
#: figures are its equation derivation on a machine of this project's kind.
PUBLISHED = {
    "ModelingToolkit": [(5, 0.042), (1000, 52.5), (4000, 1148.0)],
    "OpenModelica": [(5, 2.9), (1000, 66.8), (4000, 393.0)],
    "a sympy-based Python bond-graph toolkit (equation derivation only)": [(20, 13.0), (40, 51.0)],
}


def flat_scene(n: int) -> str:
    """The ladder of ``n`` cells as a flat scene: the components and bonds of
    :func:`~bondflow_testset.rc_ladder_bond_graph.rc_ladder_model`, one TOML entry each."""
    lines = ["[scene]", 'name = "ladder"', "", "[components]", 'src = { type = "MSE", domain = "electrical" }',
             'sine = { type = "Sine", amplitude = 1.0, frequency = 0.05 }', 'n0 = { type = "Zero" }']
    for k in range(1, n + 1):
        lines += [f's{k} = {{ type = "One" }}', f'r{k} = {{ type = "R", R = 1.0 }}', f'n{k} = {{ type = "Zero" }}',
                  f'c{k} = {{ type = "C", C = 1.0 }}']
    lines += ["", "[connections]", 'signals = ["sine.y -> src.u"]', "bonds = [", '    "src.port -> n0",']
    lines += [f'    "n{k - 1} -> s{k}", "s{k} -> r{k}.port", "s{k} -> n{k}", "n{k} -> c{k}.port",'
              for k in range(1, n + 1)]
    lines += ["]", "", "[simulation]", 't_end = "10 s"', f"rtol = {RTOL}", f"atol = {ATOL}", 'times = ["10 s"]',
              "", "[outputs]", 'record = ["c1.port.e"]']
    return "\n".join(lines) + "\n"


# ----- one run (in a child process) ------------------------------------------------------------------
def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _reset_peak() -> bool:
    """Set the kernel's high-water mark of this process's RSS to its RSS now (Linux >= 4.0); False if it
    cannot (the peak is then ``ru_maxrss``, which also holds what ran before)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _peak_mib(reset: bool) -> float:
    if reset:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024  # (kB)
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # (kilobytes on Linux)


def _floor(n: int) -> dict[str, Any]:
    from scipy.integrate import solve_ivp  # noqa: PLC0415

    t0 = time.perf_counter()
    ode = RCLadder(n).ode_form()
    sol = solve_ivp(ode.fun, (0.0, T_END), ode.z0, method="BDF", jac=ode.jac, rtol=RTOL, atol=ATOL)
    total = time.perf_counter() - t0
    return {"total": total, "solve": total, "v1": float(sol.y[0, -1]), "steps": int(sol.t.size - 1),
            "unknowns": n, "success": bool(sol.success)}


def _casadi(n: int) -> dict[str, Any]:
    from .peers import run_casadi  # noqa: PLC0415

    t0 = time.perf_counter()
    r = run_casadi(RCLadder(n), RTOL, ATOL, t_end=T_END)
    total = time.perf_counter() - t0
    return {"total": total, "build": r.build, "solve": r.wall, "v1": float(r.y[0]) if r.y is not None else None,
            "steps": int(r.steps or 0), "unknowns": n, "success": bool(r.success)}


def _python(n: int, eliminate: Any) -> dict[str, Any]:
    t0 = time.perf_counter()
    model = rc_ladder_model(n)
    t1 = time.perf_counter()
    dae = model.compile(eliminate=eliminate)
    t2 = time.perf_counter()
    res = dae.simulate(T_END, rtol=RTOL, atol=ATOL, t_eval=[T_END])
    v1 = float(res["c1.port.e"][-1])  # the answer read by name is part of the total (the floor's is an array)
    t3 = time.perf_counter()
    return {"total": t3 - t0, "build": t1 - t0, "compile": t2 - t1, "solve": t3 - t2, "v1": v1,
            "steps": int(res.stats["steps"]), "nlu": int(res.stats["nlu"]), "unknowns": int(dae.n),
            "success": res.status == "success"}


def _scene(n: int) -> dict[str, Any]:
    import bondflow.scenes as scenes  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ladder.toml"
        path.write_text(flat_scene(n))
        t0 = time.perf_counter()
        scene = scenes.load(path)
        result = scene.run()
        v1 = float(result["c1.port.e"][-1])
        total = time.perf_counter() - t0
        # tomllib's share of the read: the same text parsed again after the timed run, as the read parses it
        # (the collector paused)
        text = path.read_text()
        with collector_paused():
            t0 = time.perf_counter()
            tomllib.loads(text)
            parse = time.perf_counter() - t0
    return {"total": total, "read": scene.read_s, "parse": parse, "build": scene.construct_s, "compile": scene.compile_s,
            "solve": result.solve_s, "v1": v1, "steps": int(result.results.stats["steps"]),
            "unknowns": int(scene.dae.n), "success": result.status == "success"}


RUNS: dict[str, Callable[[int], dict[str, Any]]] = {
    "floor": _floor, "casadi": _casadi, "python": lambda n: _python(n, "auto"),
    "full": lambda n: _python(n, False), "scene": _scene}


def point(series: str, N: int) -> dict[str, Any]:
    """One run of ``series`` at ``N`` cells after a warm-up at :data:`WARM_UP` cells, with the growth of the
    peak RSS [MiB] over the RSS before it (:mod:`benchmarks.timing`'s job target; ``wall`` is the total)."""
    import gc  # noqa: PLC0415

    run = RUNS[series]
    run(WARM_UP)
    gc.collect()
    rss0, reset = _rss_mib(), _reset_peak()
    out = run(N)
    out["rss_growth"], out["rss_before"] = _peak_mib(reset) - rss0, rss0
    out["rss_peak"] = "VmHWM after clear_refs" if reset else "ru_maxrss"
    out["wall"] = out["total"]
    return out


def cold_compile() -> dict[str, Any]:
    """The first compile in a process with the disk cache off: N = 10, deriving the R, C, MSE and
    Sine kernels (a job target: its warm-up is the measurement)."""
    os.environ["BONDFLOW_CACHE_DIR"] = "off"  # (this child only)
    kernels._CACHE.clear()
    t = time.perf_counter()
    rc_ladder_model(10).compile()
    return {"wall": time.perf_counter() - t, "success": True}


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
        from importlib.metadata import version  # noqa: PLC0415

        version("BondGraphTools")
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
    return {"N": N, "total": build + derive, "build": build, "derive": derive, "note": "equation derivation only"}


# ----- the driver ------------------------------------------------------------------------------------
def series_at(n: int) -> list[str]:
    """The series measured at ``n`` cells."""
    return [s for s in SERIES if not (s == "scene" and n > SCENE_MAX) and not (s == "casadi" and n > CASADI_MAX)]


def _run_record(res: dict[str, Any]) -> dict[str, Any]:
    """What a record keeps of one process's result."""
    if "error" in res:
        return {"error": res["error"].strip().splitlines()[-1][:300], "success": False, "round": res.get("round")}
    f = res["fields"]
    return {**f, "total": res["best"], "round": res["round"], "pid": res["pid"], "load1_start": res.get("load1_start"),
            "load1_end": res.get("load1_end"), "threads": res.get("threads"), "wall_clock": res.get("wall_clock")}


def run(sizes: tuple[int, ...] = SIZES, rounds: dict[int, int] | None = None, log: Callable[[str], Any] | None = print,
        *, bgt: bool = True) -> dict[str, Any]:
    """Every series at every size, alternating in fresh processes; the runs, medians, ratios and growth."""
    rounds = {n: (rounds or ROUNDS).get(n, 3) for n in sizes}
    started, load0, m = now(), list(os.getloadavg()), machine()
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {s: {} for s in SERIES}
    with Runner("spawn", policy=Policy(long_run=0.0), timeout=900.0, preload=PRELOAD) as runner:
        cold = runner.run(Job("cold", "benchmarks.scaling:cold_compile", env=THREADS))
        for r in range(max(rounds.values())):
            for n in sizes:  # (every size in every round: a change of the load weighs on all sizes alike)
                if r >= rounds[n]:
                    continue
                for s in round_order(series_at(n), r):
                    res = runner.run(Job(s, "benchmarks.scaling:point", {"series": s, "N": n}, env=THREADS))
                    res["round"] = r
                    rec = _run_record(res)
                    runs[s].setdefault(str(n), []).append(rec)
                    if log:
                        log(f"scaling round {r + 1} {s:7s} N = {n:7,d}: " + (
                            f"total {rec['total']:.4f} s, RSS growth {rec['rss_growth']:.0f} MiB, load "
                            f"{rec['load1_end']:.2f}" if rec.get("success") else f"FAILED {rec.get('error', '')}"))
    bgt_points: list[dict[str, Any]] = []
    for N in BGT_SIZES if bgt else ():
        p = bgt_point(N)
        bgt_points.append(p)
        if log:
            log(f"scaling BondGraphTools N = {N}: {p.get('total')} {p.get('note')}")
        if p.get("total") is None:
            break
    data = {"started": started, "finished": now(), "load_start": load0, "load_end": list(os.getloadavg()),
            "machine": m, "rtol": RTOL, "atol": ATOL, "t_end": T_END, "sizes": list(sizes),
            "rounds": {str(n): r for n, r in rounds.items()}, "warm_up": WARM_UP, "threads_env": THREADS,
            "labels": LABELS, "targets": {k: {str(n): v for n, v in t.items()} for k, t in TARGETS.items()},
            "cold_compile": cold.get("best"), "runs": runs, "bondgraphtools": bgt_points,
            "published": PUBLISHED}
    data["summary"] = summarise(data)
    return data


# ----- the figures of a record -----------------------------------------------------------------------
KEYS = ("total", "build", "compile", "solve", "read", "parse", "rss_growth", "unknowns", "steps")


def _median(runs: list[dict[str, Any]], key: str) -> float | None:
    vals = [r[key] for r in runs if r.get("success") and r.get(key) is not None]
    return statistics.median(vals) if vals else None


def _paired(a: list[dict[str, Any]], b: list[dict[str, Any]], key: str = "total") -> list[float]:
    """Round by round, a's figure over b's (:func:`benchmarks.timing.paired_ratios` of ``key``)."""
    def shaped(rs: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{"round": r["round"], "best": r[key]} if r.get("success") and r.get(key) else {"error": "-"}
                for r in rs]

    return paired_ratios(shaped(a), shaped(b))


def fit_exponent(ns: list[int], ts: list[float]) -> float | None:
    """The least-squares slope of log t against log N (cost ~ N^slope)."""
    if len(ns) < 2:
        return None
    x, y = [math.log(n) for n in ns], [math.log(t) for t in ts]
    mx, my = statistics.fmean(x), statistics.fmean(y)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)


def summarise(data: dict[str, Any]) -> dict[str, Any]:
    """Medians per series and size; per size the ratios (the median of the rounds' ratios, their range, and
    the ratio of the medians); the growth exponents of the total, between successive sizes, fitted from 1,000
    cells on, and from 10,000 cells to the largest."""
    runs, sizes = data["runs"], data["sizes"]
    med = {s: {n: {k: _median(rs, k) for k in KEYS} for n, rs in by_n.items()} for s, by_n in runs.items()}
    pairs = {"python/floor": ("python", "floor", "total"), "full/floor": ("full", "floor", "total"),
             "casadi/floor": ("casadi", "floor", "total"), "scene/python": ("scene", "python", "total"),
             "scene/floor": ("scene", "floor", "total"), "RSS python/floor": ("python", "floor", "rss_growth"),
             "RSS full/floor": ("full", "floor", "rss_growth"), "RSS scene/floor": ("scene", "floor", "rss_growth")}
    ratios: dict[str, dict[str, Any]] = {}
    for n in map(str, sizes):
        row: dict[str, Any] = {}
        for name, (a, b, key) in pairs.items():
            x, y = med.get(a, {}).get(n, {}).get(key), med.get(b, {}).get(n, {}).get(key)
            per = _paired(runs.get(a, {}).get(n, []), runs.get(b, {}).get(n, []), key)
            row[name] = {"ratio": statistics.median(per) if per else (x / y if x and y else None),
                         "rounds": [min(per), max(per)] if per else None, "of_medians": x / y if x and y else None}
        ratios[n] = row
    growth: dict[str, Any] = {}
    for s in med:
        ns = [n for n in sizes if med[s].get(str(n), {}).get("total")]
        ts = [med[s][str(n)]["total"] for n in ns]
        steps = [math.log(tb / ta) / math.log(b / a) for a, b, ta, tb in zip(ns, ns[1:], ts, ts[1:])]
        big = [(n, t) for n, t in zip(ns, ts) if n >= 1_000]
        top = [(n, t) for n, t in zip(ns, ts) if n >= 10_000]
        growth[s] = {"sizes": ns, "steps": steps,
                     "fit_from_1000": fit_exponent([n for n, _ in big], [t for _, t in big]),
                     "from_10000": (math.log(top[-1][1] / top[0][1]) / math.log(top[-1][0] / top[0][0])
                                    if len(top) > 1 else None)}
    return {"medians": med, "ratios": ratios, "growth": growth}


def target_rows(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The targets measured: name, N, target, the ratio of the medians and its range over the rounds."""
    out = []
    for name, by_n in data.get("targets", {}).items():
        for n, target in by_n.items():
            r = data["summary"]["ratios"].get(str(n), {}).get(name)
            if r is not None:
                out.append({"name": name, "N": int(n), "target": target, "ratio": r["ratio"], "rounds": r["rounds"]})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.scaling", description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--rounds", type=int, help="rounds at every size (default: ROUNDS)")
    ap.add_argument("--no-bgt", action="store_true", help="skip BondGraphTools' derivation")
    ap.add_argument("--out", type=Path, default=JSON, help="the record to write")
    args = ap.parse_args(argv)
    rounds = {n: args.rounds for n in args.sizes} if args.rounds else None
    data = run(tuple(args.sizes), rounds, bgt=not args.no_bgt)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(data, indent=1, default=float) + "\n")
    for t in target_rows(data):
        print(f"{t['name']} at {t['N']:,}: {t['ratio']} (target {t['target']}; rounds {t['rounds']})")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
