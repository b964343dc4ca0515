"""The solver core on a busy machine, and against another checkout of it.

Two measurements, written to benchmarks/reports/solver_core.md (and .json):

1. **A busy machine.** The transistor amplifier and the index-2 pendulum at rtol 1e-4, 1e-7 and
   1e-10, each timed in pairs in this one process: once with the machine quiet, once beside a busy
   process (a Python loop on one core, started by this script and paused with SIGSTOP / resumed with
   SIGCONT around each run, so that on 2 cores a single-threaded solver still has a core to itself).
   The figure is the median over the pairs of busy / quiet. The same pairs are also timed with the
   solver's BLAS thread limit switched off, to show what it saves.
2. **Against another checkout** (``--against DIR``, DIR the folder holding that checkout's
   ``bondflow`` package, e.g. ``git archive <commit> core | tar -x -C /tmp/old``, then ``/tmp/old/core``):
   Robertson, the pendulum and the transistor at rtol 1e-2 .. 1e-10 in half decades (atol as the
   work-precision sweep's), each tolerance timed by :mod:`benchmarks.timing`: a new interpreter per
   run (``PYTHONPATH`` set to each code's folder, and its ``testset/src`` if it has one; a checkout from
   before the test set left the core runs its own ``bondflow.reference``), the two codes alternating,
   ``--rounds`` rounds, each process the best of 3-7 solves after a warm-up (:data:`AGAINST_POLICY`).
   (With ``git archive <commit> core testset``, DIR ``/tmp/old/core``.) Neither side's BLAS
   threads are held by the harness: each code runs as it would for a user. Both runs are scored by scd
   at the reference time; the figure is the median over the rounds of this code's time over the
   other's in the same round (the runs take the same steps to rounding, so the scd are equal or within
   0.05, which the table shows).

Run: ``python -m benchmarks.solver_core [--against DIR --label TEXT] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .timing import Job, Policy, Runner, alternate, machine, now, paired_ratios

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "benchmarks" / "reports"
#: solves per process against another checkout (after a warm-up; the best is kept): more than the
#: sweep's, since the figure is a ratio near 1
AGAINST_POLICY = Policy(min_repeats=3, max_repeats=7, process_budget=0.5, long_run=2.0)
#: pairs of quiet and busy runs per (problem, tolerance)
PAIRS = 7
TOLERANCES = tuple(10.0 ** (-k / 2) for k in range(4, 21))


def _testset() -> Any:
    """The module of the test problems: ``bondflow.reference`` when the bondflow imported is a checkout from
    before the test set left the core (so that a checkout runs its own problems, as it always did), else
    :mod:`bondflow_testset`."""
    import importlib
    import importlib.util

    if importlib.util.find_spec("bondflow.reference") is not None:
        return importlib.import_module("bondflow.reference")
    return importlib.import_module("bondflow_testset")


def _problem(key: str) -> Any:
    ts = _testset()
    return {"robertson": ts.Robertson, "pendulum": ts.Pendulum, "transistor": ts.Transistor}[key]()


def _atol(key: str, rtol: float) -> Any:
    return rtol * np.array([1e-4, 1e-10, 1e-4]) if key == "robertson" else rtol


def solve_once(key: str, rtol: float) -> tuple[float, int, float]:
    """(wall time [s], steps, scd) of one solve of a reference problem, output at its end time."""
    from bondflow.solver import solve

    scd = _testset().scd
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
def solve_timed(key: str, rtol: float) -> dict[str, Any]:
    """:func:`solve_once` as a job of :mod:`benchmarks.timing`."""
    import bondflow

    wall, steps, s = solve_once(key, rtol)
    # (where the bondflow that ran lives: the check that PYTHONPATH chose the checkout)
    return {"wall": wall, "steps": steps, "scd": s, "success": bool(np.isfinite(s)),
            "core": str(Path(bondflow.__file__).resolve().parents[1])}


def _path(core: Path) -> str:
    """``PYTHONPATH`` for a checkout's ``core`` folder: with the checkout's test set (``testset/src``
    beside it) when it has one."""
    testset = core.parent / "testset" / "src"
    return os.pathsep.join([str(core), *([str(testset)] if testset.is_dir() else [])])


def against(other: Path, rounds: int, log: Any = print) -> list[dict[str, Any]]:
    import bondflow

    mine = Path(bondflow.__file__).resolve().parents[1]
    rows = []
    with Runner("spawn", policy=AGAINST_POLICY) as runner:
        for key in ("robertson", "pendulum", "transistor"):
            for rtol in TOLERANCES:
                kw = {"key": key, "rtol": rtol}
                jobs = [Job("before", "benchmarks.solver_core:solve_timed", kw, env={"PYTHONPATH": _path(other)}),
                        Job("now", "benchmarks.solver_core:solve_timed", kw, env={"PYTHONPATH": _path(mine)})]
                res = alternate(jobs, rounds, runner)
                for side in ("before", "now"):
                    bad = [r for r in res[side] if "error" in r]
                    if bad:
                        raise RuntimeError(f"{key} at {rtol:g}, {side}: {bad[0]['error']}")
                pairs = paired_ratios(res["now"], res["before"])
                now, before = res["now"][0]["fields"], res["before"][0]["fields"]
                if Path(before["core"]) != other.resolve() or Path(now["core"]) != mine:
                    raise RuntimeError(f"the runs imported bondflow from {before['core']} and {now['core']}, "
                                       f"not {other} and {mine}")
                row = {"problem": key, "rtol": rtol, "now_s": min(r["best"] for r in res["now"]),
                       "before_s": min(r["best"] for r in res["before"]), "ratio": statistics.median(pairs),
                       "round_ratios": pairs, "steps_now": now["steps"], "steps_before": before["steps"],
                       "scd_now": now["scd"], "scd_before": before["scd"],
                       "load1": statistics.median(r["load1_start"] for r in res["now"] + res["before"])}
                rows.append(row)
                log(f"{key:10s} {rtol:.1e} steps {row['steps_before']:6d} -> {row['steps_now']:6d}  scd "
                    f"{row['scd_before']:5.2f} -> {row['scd_now']:5.2f}  {row['before_s'] * 1e3:8.2f} -> "
                    f"{row['now_s'] * 1e3:8.2f} ms  ratio {row['ratio']:.3f}")
    return rows


# --- the report ---------------------------------------------------------------------------------------
#: The project's targets: busy / quiet with one busy process, and this code's time over the code's
#: before its redesign, at equal scd.
BUSY_TARGET = 1.3
AGAINST_TARGET = 1.1


def section(data: dict[str, Any], details: bool = True) -> list[str]:
    """The markdown of a run's records (tables and how they were measured), for both reports;
    ``details``: with every tolerance's row (in a collapsed block)."""
    lines: list[str] = []
    busy = data.get("busy")
    if busy:
        worst = max(r["busy_over_quiet"] for r in busy if r["threads_limited"])
        lines += ["### Beside a busy process", "",
                  f"Each problem and tolerance timed in {PAIRS} pairs in one process: a quiet run, then the same "
                  "beside a Python loop that keeps one of the 2 cores busy (started by the benchmark, paused for the "
                  "quiet run of each pair and resumed for the busy one). \"limited\": the solver as it runs (BLAS "
                  "held to one thread in dense runs); \"not limited\": the same with that switched off, to show "
                  f"what the limit is for. Target: busy / quiet at most {BUSY_TARGET} with the limit; measured at "
                  f"most {worst:.2f}{' (met)' if worst <= BUSY_TARGET else ' (missed)'}.", "",
                  "| problem | rtol | quiet [ms] | busy [ms] | busy / quiet, limited | busy / quiet, not limited |",
                  "|---|---|---|---|---|---|"]
        for r in (x for x in busy if x["threads_limited"]):
            other = next(x for x in busy if x["problem"] == r["problem"] and x["rtol"] == r["rtol"]
                         and not x["threads_limited"])
            lines.append(f"| {r['problem']} | {r['rtol']:.0e} | {r['quiet_s'] * 1e3:.1f} | {r['busy_s'] * 1e3:.1f} | "
                         f"**{r['busy_over_quiet']:.2f}** | {other['busy_over_quiet']:.2f} |")
        lines.append("")
    rows = data.get("against")
    if rows:
        meds = {k: statistics.median(r["ratio"] for r in rows if r["problem"] == k)
                for k in dict.fromkeys(r["problem"] for r in rows)}
        worst = max(meds.values())
        lines += [f"### Against {data.get('label') or 'another checkout'}", "",
                  "Each tolerance (rtol 1e-2 to 1e-10 in half decades) timed with both codes, a new interpreter per "
                  f"run, alternating, {data.get('rounds', '?')} rounds, each process the best of 3-7 solves after a "
                  "warm-up; a ratio is this code's time over the other's in the same round, the median over the "
                  "rounds, and the table gives the median over the tolerances. Both codes take the same steps to "
                  "rounding, so the ratio is at equal scd (the largest scd difference is shown). Target: at most "
                  f"{AGAINST_TARGET}; measured at most {worst:.2f}{' (met)' if worst <= AGAINST_TARGET else ' (missed)'}.",
                  "", "| problem | now / before, median | range over tolerances | same steps | largest scd difference |",
                  "|---|---|---|---|---|"]
        for key in meds:
            rs = [r for r in rows if r["problem"] == key]
            ratios = [r["ratio"] for r in rs]
            same = sum(r["steps_now"] == r["steps_before"] for r in rs)
            dscd = max(abs(r["scd_now"] - r["scd_before"]) for r in rs)
            lines.append(f"| {key} | **{meds[key]:.3f}** | {min(ratios):.2f}-{max(ratios):.2f} | {same} of {len(rs)} "
                         f"| {dscd:.2f} |")
        lines.append("")
        if not details:
            return lines
        lines += ["<details><summary>every tolerance</summary>", "",
                  "| problem | rtol | steps before / now | scd before / now | before [ms] | now [ms] | ratio |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['problem']} | {r['rtol']:.1e} | {r['steps_before']} / {r['steps_now']} | "
                  f"{r['scd_before']:.2f} / {r['scd_now']:.2f} | {r['before_s'] * 1e3:.2f} | {r['now_s'] * 1e3:.2f} | "
                  f"{r['ratio']:.3f} |" for r in rows]
        lines += ["", "</details>", ""]
    return lines


def report(data: dict[str, Any]) -> str:
    """benchmarks/reports/solver_core.md."""
    m = data.get("machine", {})
    head = ["# The solver core: a busy machine, and against the code before its redesign", "",
            f"Written by `python -m benchmarks.solver_core` (see its docstring), {data['started']} UTC: "
            f"{m.get('cpu', '?')}, {m.get('cpus')} CPUs, Python {m.get('python')}, numpy {m.get('numpy')}, scipy "
            f"{m.get('scipy')}, OPENBLAS_CORETYPE={m.get('OPENBLAS_CORETYPE')}, OPENBLAS_NUM_THREADS="
            f"{m.get('OPENBLAS_NUM_THREADS')}; 1-minute load at the start {data['load'][0]:.2f}.", ""]
    return "\n".join(head + section(data)).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.solver_core", description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, help="another checkout's folder that holds its bondflow package")
    ap.add_argument("--label", default="", help="what the other checkout is, as the report says it (e.g. 'the solver "
                    "before its redesign'; the commit goes to the records, --commit)")
    ap.add_argument("--commit", default="", help="the other checkout's commit (kept in the JSON only)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--skip-busy", action="store_true")
    args = ap.parse_args(argv)
    data: dict[str, Any] = {"started": now(), "load": list(os.getloadavg()), "label": args.label,
                            "rounds": args.rounds, "machine": machine()}
    old = json.loads((REPORTS / "solver_core.json").read_text()) if (REPORTS / "solver_core.json").exists() else {}
    # (a part not run this time keeps its last records)
    data["busy"] = busy_machine() if not args.skip_busy else old.get("busy")
    if args.against:
        data["against"] = against(args.against, args.rounds)
        data["against_commit"] = args.commit
    elif old.get("against"):
        data["against"], data["label"] = old["against"], old.get("label", "")
    data.update(finished=now(), load_end=list(os.getloadavg()))
    REPORTS.mkdir(parents=True, exist_ok=True)
    (REPORTS / "solver_core.json").write_text(json.dumps(data, indent=1) + "\n")
    (REPORTS / "solver_core.md").write_text(report(data))
    print(f"wrote {REPORTS / 'solver_core.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
