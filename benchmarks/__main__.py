"""``python -m benchmarks``: the work-precision sweep, the scaling run and the report.

Writes benchmarks/reports/workprecision.json, benchmarks/reports/scaling.json (the RC ladder to 100,000
cells, :mod:`benchmarks.scaling`), docs/benchmarks.md and docs/img/*.png; every timing comes from
:mod:`benchmarks.timing` (fresh processes, paired and alternating). Runs of some problems or solvers only (``--problems``,
``--solvers``) replace those pairs in the saved records and keep the others, so a long sweep can be
done in parts. ``--check-spawn`` measures the headline problems again with a new interpreter per run
(the independent check of the fork server's figures, shown in the report). ``--all`` also runs the
other benchmarks the report reads (flexible problems and the flexible four-bar over 12 s, example scenes,
solver core, modes, paper examples), each its own script. ``--report-only`` rebuilds the report from the saved records.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

try:  # run from a checkout without installing the core and the test set
    import bondflow  # noqa: F401
    import bondflow_testset  # noqa: F401
except ImportError:  # pragma: no cover
    for _p in ("core", "testset/src"):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / _p))

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "benchmarks" / "reports"
WP_JSON = REPORTS / "workprecision.json"
SPAWN_JSON = REPORTS / "workprecision_spawn.json"
SCALING_JSON = REPORTS / "scaling.json"
#: The check of the fork server: these problems and solvers again, a new interpreter per run.
SPAWN_CHECK = (("robertson", "pendulum"), ("bondflow", "casadi"))
#: The other scripts of ``--all``, in the order they run (each writes the records the report reads).
OTHERS: tuple[tuple[str, ...], ...] = (
    ("-m", "benchmarks.flexible_problems", "--sweep"),
    ("-m", "benchmarks.flexible_problems", "--fourbar-12s"),
    ("-m", "benchmarks.flexible_problems", "--holders"),
    ("benchmarks/example_scenes.py",),
    ("-m", "benchmarks.modes"),
    ("benchmarks/paper_examples.py",),
    ("-m", "benchmarks.solver_core"),
)


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.exists() else None


def _save(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float))
    tmp.replace(path)


def run_sweep(records: Path, problems: list[str], solvers: list[str], tols: tuple[float, ...], *, rounds: int,
              budget: float, mode: str) -> None:
    """The sweep of ``problems`` x ``solvers``, merged into ``records`` pair by pair."""
    from . import timing, workprecision as wp  # noqa: PLC0415

    old = _load(records) or {"rows": []}
    pairs = {(p, s) for p in problems for s in solvers}
    kept = [r for r in old["rows"] if (r["problem"], r["solver"]) not in pairs]
    data = {"machine": timing.machine(), "started": timing.now(), "load_start": list(os.getloadavg()),
            "budget": budget, "rounds": rounds, "mode": mode, "policy": dataclasses.asdict(timing.Policy()),
            "tolerances": list(tols), "rows": kept}

    def sink(rows: list[dict[str, Any]]) -> None:
        data["finished"], data["load_end"] = timing.now(), list(os.getloadavg())
        # merge into what is on disk now: another sweep may be writing other pairs
        disk = _load(records) or {"rows": []}
        others = [r for r in disk["rows"] if (r["problem"], r["solver"]) not in pairs]
        _save(records, {**data, "rows": others + rows})

    with timing.Runner(mode) as runner:
        wp.sweep(problems, solvers, tols, runner=runner, rounds=rounds, budget=budget, sink=sink)


def main(argv: list[str] | None = None) -> int:
    from . import report, scaling, workprecision as wp  # noqa: PLC0415

    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", choices=list(wp.PROBLEMS), default=list(wp.PROBLEMS))
    ap.add_argument("--solvers", nargs="+", choices=list(wp.SOLVERS), default=list(wp.DEFAULT_SOLVERS))
    ap.add_argument("--quick", action="store_true", help="whole decades 1e-2..1e-8, one round (a smoke test)")
    ap.add_argument("--rounds", type=int, default=wp.ROUNDS, help="rounds of fresh processes per tolerance")
    ap.add_argument("--mode", choices=("fork", "spawn"), default="fork",
                    help="how each run gets its fresh process (benchmarks/timing.py)")
    ap.add_argument("--budget", type=float, default=wp.RUN_BUDGET,
                    help="seconds; a slower run ends the sweep of its (problem, solver) pair")
    ap.add_argument("--skip-workprecision", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--check-spawn", action="store_true",
                    help="also time the headline problems with a new interpreter per run (the report shows both)")
    ap.add_argument("--all", action="store_true", help="also run the other benchmarks the report reads")
    ap.add_argument("--report-only", action="store_true", help="rebuild docs/benchmarks.md from the saved JSON")
    ap.add_argument("--records", type=Path, default=WP_JSON,
                    help="JSON file of the sweep records (merged into, pair by pair)")
    args = ap.parse_args(argv)

    if not args.report_only:
        tols = tuple(10.0 ** -k for k in range(2, 9)) if args.quick else wp.TOLERANCES
        rounds = 1 if args.quick else args.rounds
        if not args.skip_workprecision:
            run_sweep(args.records, args.problems, args.solvers, tols, rounds=rounds, budget=args.budget,
                      mode=args.mode)
        if args.check_spawn:
            run_sweep(SPAWN_JSON, list(SPAWN_CHECK[0]), list(SPAWN_CHECK[1]), tols, rounds=rounds,
                      budget=args.budget, mode="spawn")
        if not args.skip_scaling:  # (a new interpreter per measurement whatever --mode says: it measures RSS)
            _save(SCALING_JSON, scaling.run(rounds={n: 1 for n in scaling.SIZES} if args.quick else None))
        if args.all:
            for cmd in OTHERS:
                print("running", " ".join(cmd), flush=True)
                t = time.perf_counter()
                subprocess.run([sys.executable, *cmd], cwd=ROOT, check=True)
                print(f"  {time.perf_counter() - t:.0f} s", flush=True)
    out = report.write()
    print(f"wrote {out} ({out.stat().st_size / 1024:.1f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
