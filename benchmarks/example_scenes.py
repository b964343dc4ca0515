"""What a step of the bundled example scenes costs, with the generated float code and without it.

Every scene of examples/*.toml and plugins/*/examples/*.toml is compiled and solved with its own
[simulation] settings, two ways:

- "generated": as bondflow runs it, a small model's residual, event functions and Jacobians as
  generated straight-line code on floats (:mod:`bondflow.compile.flat`);
- "grouped": the same model with that code switched off, each component type's kernel called by
  group (:meth:`bondflow.compile.system.Group.evaluate`, itself vectorised or on floats).

Both give the same values to roundoff (math's functions on floats, numpy's on arrays), so the runs
mostly take the same steps; the table says per scene whether they did ("same run": the same steps
and the same bits of the solution).

Times come from :mod:`benchmarks.timing`: per scene the two ways alternate in fresh processes,
``--rounds`` rounds, each process the best of up to :data:`POLICY`'s solves after a warm-up solve
(which makes the generated stepper and code, once per process); a figure is the median of the
rounds. The per-step time is the solve time over the accepted steps.

``--against DIR --label TEXT``: another checkout's core folder (``git archive <commit> core | tar -x
-C /tmp/old``, then ``/tmp/old/core``): each scene is also timed with that code and with this one,
a new interpreter per run (``PYTHONPATH`` set to each), alternating in the same rounds; "now /
before" is the median over the rounds of the two's ratio in a round.

Run: ``python benchmarks/example_scenes.py`` (writes benchmarks/reports/example_scenes.md and .json).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import bondflow
import bondflow.scenes as scenes
from bondflow.solver import solve

try:
    from benchmarks.timing import Job, Policy, Runner, alternate, machine, now, paired_ratios, summary
except ImportError:  # run as a script: benchmarks/ is on sys.path, not its parent
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.timing import Job, Policy, Runner, alternate, machine, now, paired_ratios, summary

ROOT = Path(__file__).resolve().parents[1]
#: the solves of a process (the best kept): scenes take 3-400 ms, and on a shared 2-core VM a median
#: of 5 moved by up to 1.4x between two runs of the same code, the best by a few per cent
POLICY = Policy(min_repeats=3, max_repeats=15, process_budget=1.0, long_run=2.0)
ROUNDS = 3
OFF = {"residual": None, "events": None, "matrix": None, "jacobians": None}


def scene_files() -> list[Path]:
    return sorted([*ROOT.glob("examples/*.toml"), *ROOT.glob("plugins/*/examples/*.toml")])


def solve_scene(path: str, generated: bool = True) -> dict:
    """One solve of a scene (:mod:`benchmarks.timing`'s job target), compiled once per process and
    not timed: ``wall`` [s], the counters, and a digest of the solution's bits. ``generated`` False
    switches the generated float code off (an earlier bondflow without it runs as it is)."""
    import hashlib  # noqa: PLC0415

    if path not in _COMPILED:
        sc = scenes.load(path)
        kw = sc.settings()
        t_end = kw.pop("t_end")
        dae = sc.compile()
        has_code = bool(getattr(dae, "_on_floats", lambda: False)())
        if not generated:
            dae._flat_fns = dict(OFF)
        _COMPILED[path] = (dae, t_end, kw, has_code)
    dae, t_end, kw, has_code = _COMPILED[path]
    with np.errstate(all="ignore"):
        t0 = time.perf_counter()
        res = solve(dae, t_end, **kw)
        wall = time.perf_counter() - t0
    st = res.stats
    return {"wall": wall, "success": res.status == "success", "status": res.status, "n": int(dae.n),
            "steps": st["steps"], "failed": st["failed_steps"], "nre": st["nre"], "nlu": st["nlu"],
            "events": st.get("events", 0), "stepper": st.get("stepper", "?"), "generated_code": has_code,
            "digest": hashlib.sha1(np.ascontiguousarray(res.y).tobytes()).hexdigest(),
            "core": str(Path(bondflow.__file__).resolve().parents[1])}


_COMPILED: dict[str, tuple] = {}


def run(against: Path | None = None, rounds: int = ROUNDS, mode: str = "fork") -> list[dict]:
    """Every scene's row (see the module docstring)."""
    rows = []
    mine = Path(bondflow.__file__).resolve().parents[1]
    with Runner(mode, policy=POLICY) as runner:
        for path in scene_files():
            target = "benchmarks.example_scenes:solve_scene"
            jobs = [Job("generated", target, {"path": str(path), "generated": True}),
                    Job("grouped", target, {"path": str(path), "generated": False})]
            if against is not None:
                jobs += [Job("before", target, {"path": str(path)}, env={"PYTHONPATH": str(against)}),
                         Job("now", target, {"path": str(path)}, env={"PYTHONPATH": str(mine)})]
            res = alternate(jobs, rounds, runner)
            s = {k: summary(v) for k, v in res.items()}
            if "error" in s["generated"] or "error" in s["grouped"]:
                raise RuntimeError(f"{path}: {s['generated'].get('error') or s['grouped'].get('error')}")
            f, g = s["generated"]["fields"], s["grouped"]["fields"]
            row = {"scene": str(path.relative_to(ROOT)), "n": f["n"], "generated_code": f["generated_code"],
                   "stepper": f["stepper"], "steps": f["steps"], "failed": f["failed"], "nre": f["nre"], "nlu": f["nlu"],
                   "events": f["events"], "status": f["status"], "solve_generated_s": s["generated"]["wall"],
                   "solve_grouped_s": s["grouped"]["wall"], "rounds_generated_s": s["generated"]["walls"],
                   "rounds_grouped_s": s["grouped"]["walls"],
                   "same_run": bool(g["steps"] == f["steps"] and g["digest"] == f["digest"]),
                   "load1": s["generated"]["load1"]}
            if against is not None:
                if "error" in s["before"]:
                    row["before"] = {"error": s["before"]["error"].strip().splitlines()[-1][:200]}
                else:
                    if Path(s["before"]["fields"]["core"]) != against.resolve():
                        raise RuntimeError(f"'before' imported bondflow from {s['before']['fields']['core']}")
                    row["before"] = {"solve_generated_s": s["before"]["wall"], "steps": s["before"]["fields"]["steps"],
                                     "now_s": s["now"]["wall"],
                                     "now_over_before": statistics.median(paired_ratios(res["now"], res["before"]))}
            rows.append(row)
            r = row
            print(f"{r['scene']:55s} n={r['n']:3d} steps {r['steps']:5d} {r['solve_generated_s'] * 1e3:8.1f} ms "
                  f"({r['solve_generated_s'] / r['steps'] * 1e6:5.0f} us/step) grouped {r['solve_grouped_s'] * 1e3:8.1f} ms "
                  f"same={r['same_run']}" + (f" now/before {r['before'].get('now_over_before', '-')}" if against else ""),
                  flush=True)
    return rows


def summary_ratios(rows: list[dict]) -> dict[str, list[float]]:
    """generated / grouped per scene, and now / before where the rows have it."""
    return {"generated_over_grouped": [r["solve_generated_s"] / r["solve_grouped_s"] for r in rows],
            "now_over_before": [r["before"]["now_over_before"] for r in rows
                                if "now_over_before" in r.get("before", {})]}


def section(data: dict, heading: str = "##") -> list[str]:
    """The markdown of a run's records (:func:`run`, saved as JSON): its table and medians."""
    rows = data["rows"]
    against = any("before" in r for r in rows)
    head = ("| scene | n | steps | events | solve [ms] | per step [us] | generated / grouped | same run |"
            + (" now / before | same steps |" if against else ""))
    out = [head, "|---" * head.count(" | ") + "|---|"]
    for r in rows:
        line = (f"| {r['scene']} | {r['n']} | {r['steps']} | {r['events']} | {r['solve_generated_s'] * 1e3:.1f} | "
                f"{r['solve_generated_s'] / max(r['steps'], 1) * 1e6:.0f} | "
                f"{r['solve_generated_s'] / r['solve_grouped_s']:.2f} | {'yes' if r['same_run'] else 'no'} |")
        if against:
            b = r.get("before", {})
            line += (f" {b['now_over_before']:.2f} | {'yes' if b['steps'] == r['steps'] else 'no'} |"
                     if "now_over_before" in b else f" - ({b.get('error', 'not run')[:60]}) | - |")
        out.append(line)
    rs = summary_ratios(rows)
    g = rs["generated_over_grouped"]
    out += ["", f"generated / grouped: median {statistics.median(g):.2f}, range {min(g):.2f}-{max(g):.2f} over "
                f"{len(g)} scenes."]
    if rs["now_over_before"]:
        nb = rs["now_over_before"]
        out.append(f"now / before: median {statistics.median(nb):.2f}, range {min(nb):.2f}-{max(nb):.2f} over "
                   f"{len(nb)} scenes.")
    return out


def report(data: dict) -> str:
    """benchmarks/reports/example_scenes.md."""
    m = data.get("machine", {})
    lines = ["# The bundled example scenes: solve time with the generated float code and without it", "",
             f"Written by benchmarks/example_scenes.py (see its docstring), {data['started']} UTC; {m.get('cpu', '?')}, "
             f"{m.get('cpus')} CPUs, Python {m.get('python')}, numpy {m.get('numpy')}; 1-minute load "
             f"{data.get('load_start', ['?'])[0]} at the start. Fresh processes, {data.get('rounds')} rounds; "
             "\"generated\" is how bondflow runs them, \"grouped\" the same model with the generated code off"
             + (f"; \"before\": {data['label']}" if data.get("label") else "") + ".", ""]
    return "\n".join(lines + section(data)) + "\n"


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--label", default="", help="what the other checkout of --against is")
    ap.add_argument("--against", type=Path, help="another checkout's core folder, timed scene by scene alternating "
                    "with this code's; --label says what it is")
    ap.add_argument("--rounds", type=int, default=ROUNDS, help="rounds of fresh processes per scene")
    ap.add_argument("--mode", choices=("fork", "spawn"), default="fork", help="how a run gets its fresh process")
    args = ap.parse_args()
    data = {"started": now(), "load_start": list(os.getloadavg()), "label": args.label, "rounds": args.rounds,
            "machine": machine()}
    data["rows"] = run(args.against, args.rounds, args.mode)
    data.update(finished=now(), load_end=list(os.getloadavg()))
    out = ROOT / "benchmarks" / "reports"
    (out / "example_scenes.json").write_text(json.dumps(data, indent=1) + "\n")
    (out / "example_scenes.md").write_text(report(data))
    print(f"wrote {out / 'example_scenes.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
