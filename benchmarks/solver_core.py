"""The solver core on a busy machine, and against another checkout of it.

Two measurements, written to benchmarks/reports/solver_core.md (and .json):

1. **A busy machine.** The transistor amplifier and the index-2 pendulum at rtol 1e-4, 1e-7 and
   1e-10, each timed in pairs in this one process: once with the machine quiet, once beside a busy
   process (a Python loop on one core, started by this script and paused with SIGSTOP / resumed with
   SIGCONT around each run, so that on 2 cores a single-threaded solver still has a core to itself).
   The figure is the median over the pairs of busy / quiet. The same pairs are also timed with the
   solver's BLAS thread limit switched off, to show what it saves.
2. **Against another checkout** (``--against DIR``, DIR the folder holding that checkout's
   ``bondflow`` package, e.g. a ``git worktree`` of an earlier commit plus ``/core``): Robertson, the
   pendulum and the transistor at rtol 1e-2 .. 1e-10 in half decades (atol as the work-precision
   sweep's), each tolerance timed in fresh processes of both codes, alternating, ``--rounds`` rounds,
   each process the best of REPEATS solves after a warm-up. Both runs are scored by scd at the
   reference time; the figure is this code's time over the other's at equal scd (the runs take the
   same steps to rounding, so the scd are equal or within 0.05, which the table shows).

Run: ``python -m benchmarks.solver_core [--against DIR --label TEXT] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "benchmarks" / "reports"
#: solves per process (the best is kept; the first is a warm-up)
REPEATS = 7
#: pairs of quiet and busy runs per (problem, tolerance)
PAIRS = 7
TOLERANCES = tuple(10.0 ** (-k / 2) for k in range(4, 21))


def _problem(key: str) -> Any:
    from bondflow.reference import Pendulum, Robertson, Transistor

    return {"robertson": Robertson, "pendulum": Pendulum, "transistor": Transistor}[key]()


def _atol(key: str, rtol: float) -> Any:
    return rtol * np.array([1e-4, 1e-10, 1e-4]) if key == "robertson" else rtol


def solve_once(key: str, rtol: float) -> tuple[float, int, float]:
    """(wall time [s], steps, scd) of one solve of a reference problem, output at its end time."""
    from bondflow.reference import scd
    from bondflow.solver import solve

    p = _problem(key)
    tf = float(p.reference.t_end)
    t0 = time.perf_counter()
    r = solve(p, tf, rtol=rtol, atol=_atol(key, rtol), t_eval=[tf])
    wall = time.perf_counter() - t0
    ref = p.reference
    return wall, int(r.stats["steps"]), float(scd(ref.select(r.y[-1]), ref.y)) if r.success else float("nan")


# --- 1. a busy machine ----------------------------------------------------------------------------
@contextlib.contextmanager
def busy_process():
    """A process that keeps one core busy while resumed; yields (pause, resume)."""
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield (lambda: proc.send_signal(signal.SIGSTOP)), (lambda: proc.send_signal(signal.SIGCONT))
    finally:
        proc.kill()
        proc.wait()


def busy_machine(log: Any = print) -> list[dict[str, Any]]:
    import bondflow.solver.integrator as integrator

    rows = []
    limit = integrator.single_threaded_blas
    with busy_process() as (pause, resume):
        for key in ("transistor", "pendulum"):
            for rtol in (1e-4, 1e-7, 1e-10):
                for limited in (True, False):
                    integrator.single_threaded_blas = limit if limited else (lambda active=True: contextlib.nullcontext())
                    try:
                        solve_once(key, rtol)  # (warm-up)
                        pairs = []
                        for _ in range(PAIRS):
                            pause()
                            time.sleep(0.05)
                            quiet = solve_once(key, rtol)[0]
                            resume()
                            time.sleep(0.05)
                            busy = solve_once(key, rtol)[0]
                            pairs.append((quiet, busy))
                        pause()
                    finally:
                        integrator.single_threaded_blas = limit
                    ratios = [b / q for q, b in pairs]
                    row = {"problem": key, "rtol": rtol, "threads_limited": limited,
                           "quiet_s": statistics.median(q for q, _ in pairs),
                           "busy_s": statistics.median(b for _, b in pairs), "busy_over_quiet": statistics.median(ratios),
                           "range": [min(ratios), max(ratios)]}
                    rows.append(row)
                    log(f"{key:10s} {rtol:.0e} limited={limited!s:5s} quiet {row['quiet_s'] * 1e3:8.1f} ms  "
                        f"busy {row['busy_s'] * 1e3:8.1f} ms  busy/quiet {row['busy_over_quiet']:.2f}")
    return rows


# --- 2. against another checkout --------------------------------------------------------------------
def _one(core: Path, key: str, rtol: float) -> tuple[float, int, float]:
    """(best time, steps, scd) of REPEATS solves in a fresh process of the code in ``core``."""
    env = dict(os.environ, PYTHONPATH=str(core))
    out = subprocess.run([sys.executable, "-m", "benchmarks.solver_core", "--one", key, repr(rtol)], env=env,
                         cwd=ROOT, capture_output=True, text=True, check=True)
    t, steps, s = json.loads(out.stdout.strip().splitlines()[-1])
    return float(t), int(steps), float(s)


def against(other: Path, rounds: int, log: Any = print) -> list[dict[str, Any]]:
    import bondflow

    mine = Path(bondflow.__file__).resolve().parents[1]
    rows = []
    for key in ("robertson", "pendulum", "transistor"):
        for rtol in TOLERANCES:
            now, before = [], []
            for i in range(rounds):
                order = ((mine, now), (other, before)) if i % 2 else ((other, before), (mine, now))
                for core, sink in order:
                    sink.append(_one(core, key, rtol))
            t_now, t_before = min(x[0] for x in now), min(x[0] for x in before)
            row = {"problem": key, "rtol": rtol, "now_s": t_now, "before_s": t_before, "ratio": t_now / t_before,
                   "steps_now": now[0][1], "steps_before": before[0][1], "scd_now": now[0][2], "scd_before": before[0][2]}
            rows.append(row)
            log(f"{key:10s} {rtol:.1e} steps {row['steps_before']:6d} -> {row['steps_now']:6d}  scd "
                f"{row['scd_before']:5.2f} -> {row['scd_now']:5.2f}  {t_before * 1e3:8.2f} -> {t_now * 1e3:8.2f} ms  "
                f"ratio {row['ratio']:.3f}")
    return rows


# --- the report ---------------------------------------------------------------------------------------
def report(data: dict[str, Any]) -> str:
    import numpy
    import scipy

    lines = ["# The solver core: a busy machine, and against the code before the redesign", "",
             f"Written by `python -m benchmarks.solver_core` (see its docstring), {data['started']} UTC: Python "
             f"{platform.python_version()}, numpy {numpy.__version__}, scipy {scipy.__version__}, {os.cpu_count()} "
             f"CPUs ({platform.processor() or platform.machine()}), OPENBLAS_CORETYPE="
             f"{os.environ.get('OPENBLAS_CORETYPE', '(unset)')}, OPENBLAS_NUM_THREADS="
             f"{os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')}; 1-minute load at the start "
             f"{data['load'][0]:.2f}."]
    busy = data.get("busy")
    if busy:
        lines += ["", "## Beside a busy process", "",
                  f"Medians of {PAIRS} pairs of runs in one process, the busy process paused for the quiet run of "
                  "each pair and resumed for the busy one. \"limited\": the solver as it runs (BLAS held to one "
                  "thread in dense runs); \"not limited\": the same with that switched off.", "",
                  "| problem | rtol | quiet [ms] | busy [ms] | busy / quiet, limited | busy / quiet, not limited |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for r in (x for x in busy if x["threads_limited"]):
            other = next(x for x in busy if x["problem"] == r["problem"] and x["rtol"] == r["rtol"]
                         and not x["threads_limited"])
            lines.append(f"| {r['problem']} | {r['rtol']:.0e} | {r['quiet_s'] * 1e3:.1f} | {r['busy_s'] * 1e3:.1f} | "
                         f"**{r['busy_over_quiet']:.2f}** | {other['busy_over_quiet']:.2f} |")
        worst = max(r["busy_over_quiet"] for r in busy if r["threads_limited"])
        lines += ["", f"Largest busy / quiet with the limit: {worst:.2f} (target: at most 1.3)."]
    rows = data.get("against")
    if rows:
        lines += ["", f"## Against {data.get('label') or 'another checkout'}", "",
                  "Each tolerance timed in fresh processes of both codes, alternating, the best of "
                  f"{REPEATS} solves a process; \"ratio\" is this code's time over the other's.", "",
                  "| problem | median ratio | range | steps equal | largest scd difference |",
                  "| --- | --- | --- | --- | --- |"]
        for key in ("robertson", "pendulum", "transistor"):
            rs = [r for r in rows if r["problem"] == key]
            ratios = [r["ratio"] for r in rs]
            same = sum(r["steps_now"] == r["steps_before"] for r in rs)
            dscd = max(abs(r["scd_now"] - r["scd_before"]) for r in rs)
            lines.append(f"| {key} | **{statistics.median(ratios):.3f}** | {min(ratios):.2f}-{max(ratios):.2f} | "
                         f"{same} of {len(rs)} | {dscd:.2f} |")
        lines += ["", "Target: at most 1.1 at equal scd.", "", "<details><summary>every run</summary>", "",
                  "| problem | rtol | steps before / now | scd before / now | before [ms] | now [ms] | ratio |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        lines += [f"| {r['problem']} | {r['rtol']:.1e} | {r['steps_before']} / {r['steps_now']} | "
                  f"{r['scd_before']:.2f} / {r['scd_now']:.2f} | {r['before_s'] * 1e3:.2f} | {r['now_s'] * 1e3:.2f} | "
                  f"{r['ratio']:.3f} |" for r in rows]
        lines += ["", "</details>"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.solver_core", description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, help="another checkout's folder that holds its bondflow package")
    ap.add_argument("--label", default="", help="what the other checkout is (e.g. 'main before the redesign, 8f26731')")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--skip-busy", action="store_true")
    ap.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:  # (a subprocess of --against)
        key, rtol = args.one[0], float(args.one[1])
        solve_once(key, rtol)
        runs = [solve_once(key, rtol) for _ in range(REPEATS)]
        print(json.dumps([min(r[0] for r in runs), runs[0][1], runs[0][2]]))
        return 0
    data: dict[str, Any] = {"started": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "load": list(os.getloadavg()),
                            "label": args.label}
    if not args.skip_busy:
        data["busy"] = busy_machine()
    if args.against:
        data["against"] = against(args.against, args.rounds)
    REPORTS.mkdir(parents=True, exist_ok=True)
    (REPORTS / "solver_core.json").write_text(json.dumps(data, indent=1) + "\n")
    (REPORTS / "solver_core.md").write_text(report(data))
    print(f"wrote {REPORTS / 'solver_core.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
