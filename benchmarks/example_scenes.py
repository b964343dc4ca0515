"""What a step of the bundled example scenes costs, with the generated float code and without it.

Every scene of examples/*.toml and plugins/*/examples/*.toml is compiled once and solved with its own
[simulation] settings, twice over:

- "generated": as bondflow runs it, a small model's residual, event functions and Jacobians as
  generated straight-line code on floats (:mod:`bondflow.compile.flat`);
- "grouped": the same model with that code switched off, each component type's kernel called by
  group (:meth:`bondflow.compile.system.Group.evaluate`, itself vectorised or on floats).

Both give the same values to roundoff (math's functions on floats, numpy's on arrays), so the runs
mostly take the same steps; the table says per scene whether they did ("same run": the same steps
and the same bits). Times are the best of REPEATS solves in one process, after one warm-up solve (the generated
stepper's class and code are made once per process). The per-step time is the solve time over the
accepted steps.

Run: ``python benchmarks/example_scenes.py`` (writes benchmarks/reports/example_scenes.md and .json).
``--baseline FILE``: the .json of an earlier run (e.g. of an earlier commit, with ``--json-only FILE``)
whose "generated" times the report shows beside this run's. ``--against DIR --label TEXT``: another
checkout's core folder (``git worktree add /tmp/old <commit>``, then ``/tmp/old/core``), timed scene by
scene in ``--rounds`` rounds alternating with this code's, the best of each side kept: on a VM whose speed
drifts by 10-40 %, two passes minutes apart compare badly (one pass each had shown 0.59-1.49x for code
that changes a scene's time by a few per cent).
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import bondflow
import bondflow.scenes as scenes
from bondflow.solver import solve

ROOT = Path(__file__).resolve().parents[1]
#: (the best of them: on a shared 2-core VM a median of 5 moved by up to 1.4x between two runs of the
#: same code, the best by a few per cent)
REPEATS = 15
OFF = {"residual": None, "events": None, "matrix": None, "jacobians": None}


def scene_files() -> list[Path]:
    return sorted([*ROOT.glob("examples/*.toml"), *ROOT.glob("plugins/*/examples/*.toml")])


def timed(dae, t_end: float, kw: dict) -> tuple[float, object]:
    solve(dae, t_end, **kw)  # (warm-up)
    times, res = [], None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        res = solve(dae, t_end, **kw)
        times.append(time.perf_counter() - t0)
    return min(times), res


def baseline_time(core: Path, path: Path) -> tuple[float, int]:
    """(best solve time [s], steps) of a scene with the core in ``core`` (the folder that holds the
    bondflow package), in a subprocess of this script."""
    import subprocess  # noqa: PLC0415

    env = dict(os.environ, PYTHONPATH=str(core))
    out = subprocess.run([sys.executable, __file__, "--one-scene", str(path)], env=env, capture_output=True,
                         text=True, check=True)
    t, steps = json.loads(out.stdout.strip().splitlines()[-1])
    return float(t), int(steps)


def run(against: Path | None = None, rounds: int = 3) -> list[dict]:
    """Every scene's row. ``against``: another checkout's core, timed scene by scene in ``rounds``
    rounds alternating with this code's (on a VM whose speed drifts, runs of the two far apart in time
    compare badly); each side keeps its best."""
    rows = []
    for path in scene_files():
        scene = scenes.load(path)
        kw = scene.settings()
        t_end = kw.pop("t_end")
        dae = scene.compile()
        with np.errstate(all="ignore"):
            t_gen, res = timed(dae, t_end, kw)
            before = None
            if against is not None:
                # (both sides in fresh processes: one that has run many solves before is slower; the
                # generated / grouped columns stay this process's, the two measured alike)
                mine = Path(bondflow.__file__).resolve().parents[1]
                runs, t_now = [], math.inf
                for _ in range(rounds):
                    runs.append(baseline_time(against, path))
                    t_now = min(t_now, baseline_time(mine, path)[0])
                before = {"solve_generated_s": min(r[0] for r in runs), "steps": runs[-1][1], "now_s": t_now}
            generated = getattr(dae, "_on_floats", lambda: False)()  # (an earlier bondflow has no such code)
            dae._flat_fns = dict(OFF)
            t_grp, res_grp = timed(dae, t_end, kw)
        st = res.stats
        rows.append({"scene": str(path.relative_to(ROOT)), "n": int(dae.n), "generated_code": bool(generated),
                     "stepper": st["stepper"], "steps": st["steps"], "failed": st["failed_steps"],
                     "nre": st["nre"], "nlu": st["nlu"], "events": st["events"], "status": res.status,
                     "solve_generated_s": t_gen, "solve_grouped_s": t_grp,
                     "same_run": bool(res_grp.stats["steps"] == st["steps"] and np.array_equal(res_grp.y, res.y)),
                     **({"before": before} if before else {})})
        r = rows[-1]
        print(f"{r['scene']:55s} n={r['n']:3d} steps {r['steps']:5d} {t_gen * 1e3:8.1f} ms "
              f"({t_gen / r['steps'] * 1e6:5.0f} us/step) grouped {t_grp * 1e3:8.1f} ms same={r['same_run']}", flush=True)
    return rows


def _now(row: dict) -> float:
    """This code's time for the now / before column: with --against, its fresh-process best."""
    return row.get("before", {}).get("now_s", row["solve_generated_s"])


def report(rows: list[dict], started: str, baseline: dict | None = None) -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    if baseline is None and any("before" in r for r in rows):
        baseline = {"label": rows[0].get("against", "another checkout"), "started": started,
                    "rows": [{"scene": r["scene"], **r["before"]} for r in rows if "before" in r]}
    before = {r["scene"]: r for r in baseline["rows"]} if baseline else {}
    lines = ["# The bundled example scenes: solve time with the generated float code and without it", "",
             f"Written by benchmarks/example_scenes.py (see its docstring), {started} UTC, Python "
             f"{platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs, 1-minute load at the "
             f"end {load:.2f}. Best of {REPEATS} solves after a warm-up; \"generated\" is how bondflow runs "
             "them, \"grouped\" the same model with the generated code switched off."]
    if baseline:
        lines += ["", f"\"before\": {baseline.get('label', 'an earlier run')} ({baseline['started']} UTC), the same "
                      "script; \"same steps\" compares its step count with this run's."
                      + (" \"now / before\" takes this code's time from the same fresh-process rounds."
                         if any("before" in r for r in rows) else "")]
    head = ("| scene | n | stepper | steps | failed | residuals | LU | events | solve, generated [ms] | per step [us] "
            "| solve, grouped [ms] | generated / grouped | same run |")
    if baseline:
        head += " solve, before [ms] | now / before | same steps |"
    lines += ["", head, "| --- " * head.count(" | ") + "| --- |"]
    for r in rows:
        line = (f"| {r['scene']} | {r['n']} | {r['stepper']} | {r['steps']} | {r['failed']} | {r['nre']} | "
                f"{r['nlu']} | {r['events']} | {r['solve_generated_s'] * 1e3:.1f} | "
                f"{r['solve_generated_s'] / max(r['steps'], 1) * 1e6:.0f} | {r['solve_grouped_s'] * 1e3:.1f} | "
                f"{r['solve_generated_s'] / r['solve_grouped_s']:.2f} | {'yes' if r['same_run'] else 'NO'} |")
        b = before.get(r["scene"])
        if baseline:
            line += (f" {b['solve_generated_s'] * 1e3:.1f} | {_now(r) / b['solve_generated_s']:.2f} | "
                     f"{'yes' if b['steps'] == r['steps'] else 'no'} |" if b else " - | - | - |")
        lines.append(line)
    ratios = [r["solve_generated_s"] / r["solve_grouped_s"] for r in rows]
    lines += ["", f"generated / grouped: median {statistics.median(ratios):.2f}, range {min(ratios):.2f}-"
              f"{max(ratios):.2f} over {len(rows)} scenes."]
    now = [_now(r) / before[r["scene"]]["solve_generated_s"] for r in rows if r["scene"] in before]
    if now:
        lines.append(f"now / before: median {statistics.median(now):.2f}, range {min(now):.2f}-{max(now):.2f} "
                     f"over {len(now)} scenes.")
    return "\n".join(lines) + "\n"


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", type=Path, help="the .json of an earlier run, shown beside this one")
    ap.add_argument("--json-only", type=Path, help="write only this .json (e.g. a baseline), no report")
    ap.add_argument("--label", default="", help="what the run is (kept in the .json: 'the code of 19151c2')")
    ap.add_argument("--against", type=Path, help="another checkout's core folder (e.g. a git worktree's core/), "
                    "timed scene by scene alternating with this code's; --label says what it is")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of each side per scene with --against")
    ap.add_argument("--one-scene", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one_scene:  # (a subprocess of --against: best time and steps of one scene, as JSON)
        sc = scenes.load(args.one_scene)
        kw = sc.settings()
        t_end = kw.pop("t_end")
        with np.errstate(all="ignore"):
            t, res = timed(sc.compile(), t_end, kw)
        print(json.dumps([t, res.stats["steps"]]))
        return
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    rows = run(args.against, args.rounds)
    if args.against:
        for r in rows:
            r["against"] = f"{args.label or args.against}, timed alternately with this run, best of {args.rounds} rounds"
    data = {"started": started, "label": args.label, "rows": rows}
    if args.json_only:
        args.json_only.write_text(json.dumps(data, indent=1) + "\n")
        return
    out = ROOT / "benchmarks" / "reports"
    baseline = json.loads(args.baseline.read_text()) if args.baseline else None
    (out / "example_scenes.json").write_text(json.dumps(data, indent=1) + "\n")
    (out / "example_scenes.md").write_text(report(rows, started, baseline))
    print(f"wrote {out / 'example_scenes.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
