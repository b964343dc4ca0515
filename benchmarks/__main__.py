"""``python -m benchmarks``: the work-precision sweep, the scaling run and the report.

Writes benchmarks/reports/workprecision.json, benchmarks/reports/scaling.json,
docs/benchmarks.md and docs/img/*.png. Runs of some problems or solvers only
(``--problems``, ``--solvers``) replace those pairs in the saved records and
keep the others, so a long sweep can be done in parts. ``--report-only``
rebuilds the report from the saved records.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

try:  # run from a checkout without installing the core
    import bondflow  # noqa: F401
except ImportError:  # pragma: no cover
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))

import os  # noqa: E402

REPORTS = Path(__file__).resolve().parent / "reports"
WP_JSON = REPORTS / "workprecision.json"
SCALING_JSON = REPORTS / "scaling.json"


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.exists() else None


def _save(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float))
    tmp.replace(path)


def _now() -> str:
    return time.strftime("%Y-%m-%d %H:%M", time.gmtime())


def main(argv: list[str] | None = None) -> int:
    from . import report, scaling, workprecision as wp  # noqa: PLC0415

    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", choices=list(wp.PROBLEMS), default=list(wp.PROBLEMS))
    ap.add_argument("--solvers", nargs="+", choices=list(wp.SOLVERS), default=list(wp.SOLVERS))
    ap.add_argument("--quick", action="store_true", help="whole decades 1e-2..1e-8, one run each (a smoke test)")
    ap.add_argument("--budget", type=float, default=wp.RUN_BUDGET,
                    help="seconds; a slower run ends the sweep of its (problem, solver) pair")
    ap.add_argument("--skip-workprecision", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--report-only", action="store_true", help="rebuild docs/benchmarks.md from the saved JSON")
    ap.add_argument("--records", type=Path, default=WP_JSON,
                    help="JSON file of the sweep records (merged into, pair by pair)")
    ap.add_argument("--shared-note", default="", help="a sentence on the load of the machine, for the report "
                    "(with --report-only: replaces the one saved with the records)")
    args = ap.parse_args(argv)

    if not args.report_only and not args.skip_workprecision:
        tols = tuple(10.0 ** -k for k in range(2, 9)) if args.quick else wp.TOLERANCES
        old = _load(args.records) or {"rows": []}
        pairs = {(p, s) for p in args.problems for s in args.solvers}
        kept = [r for r in old["rows"] if (r["problem"], r["solver"]) not in pairs]
        data = {"machine": wp.machine(), "started": _now(), "load_start": list(os.getloadavg()),
                "budget": args.budget, "tolerances": list(tols), "rows": kept,
                "shared_note": args.shared_note or old.get("shared_note", "")}

        def sink(rows: list[dict[str, Any]]) -> None:
            data["rows"] = kept + rows
            data["finished"] = _now()
            data["load_end"] = list(os.getloadavg())
            # merge into what is on disk now: another sweep may be writing other pairs
            disk = _load(args.records) or {"rows": []}
            others = [r for r in disk["rows"] if (r["problem"], r["solver"]) not in pairs]
            _save(args.records, {**data, "rows": others + rows})

        wp.sweep(args.problems, args.solvers, tols, budget=args.budget, max_repeats=1 if args.quick else 11,
                 sink=sink)
    if not args.report_only and not args.skip_scaling:
        _save(SCALING_JSON, scaling.run(log=print))
    records = _load(args.records)
    if args.report_only and args.shared_note and records is not None:
        # (a note written after the runs, e.g. once several partial sweeps are merged)
        records["shared_note"] = args.shared_note
        _save(args.records, records)
    out = report.write(records, _load(SCALING_JSON))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
