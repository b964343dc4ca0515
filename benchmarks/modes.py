"""Modes of large and flexible models: shift-invert ``eigs`` for the lowest 10 against scipy's dense ``eig``.

Cases: the 10-element rotating beam of the source paper (examples/rotating_beam/, the hub free and the
hub locked) and the RC ladder of the reference problems (R = 1 ohm, C = 1 F, default compile: 5N + 1
unknowns) at N = 10, 100, 1,000, 10,000. For each:

- ``eigs``: :func:`bondflow.analysis.modes` with ``method="sparse"``, the lowest 10 by shift-invert Arnoldi
  (ARPACK through scipy.sparse.linalg.eigs) on the sparse descriptor pencil; no dense matrix is formed;
- ``dense``: ``method="dense"``, the state space reduced by the compiler's structure
  (:meth:`DescriptorSystem.state_space`) and every eigenvalue of its A by scipy.linalg.eig, where that A
  fits (N <= 1,000: 1,000 states);
- ``QZ``: scipy.linalg.eig(A, E) of the whole dense pencil (what bondflow_beam.modal did before), up to
  ``--qz-max`` unknowns (default 1,501; the ladder at N = 1,000 has 5,001: two dense 200 MB matrices and
  minutes of QZ, run with ``--qz-max 5001``).

The lowest 10 of each way are compared with each other and with the closed forms: the ladder's
-4 sin^2((2j - 1) pi / (2 (2N + 1))), the locked cantilever's 0.5513, 3.5310, 10.0325 Hz.

Run: ``python -m benchmarks.modes`` (writes benchmarks/reports/modes.md and modes.json, which the
benchmark report's section reads (:func:`section`), and the user guide's figures
docs/img/modes_cantilever.png and docs/img/bode_dc_motor.png). ``--report-only`` rewrites modes.md from
the saved JSON. Times are one process's (medians of 3 runs); the figure of this benchmark is each
way's accuracy and whether it fits in memory, not a ratio to a peer.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any
from collections.abc import Callable

import numpy as np
import scipy.linalg as sla

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "benchmarks" / "reports"
RECORDS_JSON = REPORTS / "modes.json"
REPORT_MD = REPORTS / "modes.md"
IMG = ROOT / "docs" / "img"
COUNT = 10
LADDER_SIZES = (10, 100, 1000, 10000)
DENSE_MAX_STATES = 1000
CANTILEVER_HZ = np.array([0.5513, 3.5310, 10.0325])


def _timed(fn: Callable[[], Any], repeats: int = 1) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        gc.collect()
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _load1() -> float | None:
    try:
        return os.getloadavg()[0]
    except OSError:
        return None


def _qz_lowest(lin: Any, count: int, zero_hz: float, n_zero: int) -> tuple[float, np.ndarray]:
    """scipy.linalg.eig of the dense pencil (A, E): the lowest ``count`` finite eigenvalues, one of each
    conjugate pair, after the ``n_zero`` least (the zero modes the dense way counted: QZ computes a
    defective zero, the free hub's rotation, as +-sqrt(eps)-sized values) and those below zero_hz."""
    A, E = lin.A.toarray(), lin.E.toarray()
    t = time.perf_counter()
    lam = sla.eig(A, E, right=False)
    dt = time.perf_counter() - t
    lam = lam[np.isfinite(lam)]
    lam = lam[np.argsort(np.abs(lam), kind="stable")][n_zero:]
    lam = lam[(np.abs(lam) >= 2 * np.pi * zero_hz) & (lam.imag >= -1e-9 * np.abs(lam))]
    # (QZ's infinite eigenvalues of the index-2 part come out huge but finite: far above the lowest)
    return dt, lam[np.argsort(np.abs(lam))][:count]


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    n = min(len(a), len(b))
    return float(np.max(np.abs(a[:n] - b[:n]) / np.abs(b[:n]))) if n else float("nan")


def run_case(name: str, make: Callable[[], Any], *, zero_hz: float, qz_max: int, repeats: int) -> dict[str, Any]:
    from bondflow.analysis import linearize, modes

    t_build, dae = _timed(make)
    t_lin, lin = _timed(lambda: linearize(dae), repeats)
    n_diff = int((np.asarray(lin.kinds) == 0).sum())
    rec: dict[str, Any] = {"case": name, "n": lin.n, "differential": n_diff, "build_s": t_build, "linearize_s": t_lin,
                           "load1_start": _load1()}
    t_eigs, ms = _timed(lambda: modes(lin, count=COUNT, method="sparse", zero_hz=zero_hz), repeats)
    rec.update(eigs_s=t_eigs, eigs_lambda=[[z.real, z.imag] for z in ms.eigenvalues], n_zero=ms.n_zero,
               eigs_hz=ms.frequency_hz.tolist())
    lam_s = ms.eigenvalues
    if n_diff <= DENSE_MAX_STATES:
        def dense():
            fresh = linearize(dae, at=lin.point)  # (the state space is cached on a descriptor: reduce anew)
            return fresh, modes(fresh, count=COUNT, method="dense", zero_hz=zero_hz)
        t_dense, (fresh, md) = _timed(dense, max(1, repeats if lin.n < 2000 else 1))
        ss = fresh.state_space()
        rec.update(dense_s=t_dense, states=len(ss.states), dense_lambda=[[z.real, z.imag] for z in md.eigenvalues],
                   dense_n_zero=md.n_zero,
                   dense_vs_eigs=_rel(md.eigenvalues, lam_s) if len(md) else None,
                   dense_matrix_mb=len(ss.states) ** 2 * 8 / 2 ** 20)
    else:
        rec.update(dense_s=None, states=None, dense_matrix_mb=n_diff ** 2 * 8 / 2 ** 20)
    rec["pencil_mb"] = 2 * lin.n ** 2 * 8 / 2 ** 20
    if lin.n <= qz_max:
        t_qz, lam_q = _qz_lowest(lin, COUNT, zero_hz, rec.get("dense_n_zero", 0))
        rec.update(qz_s=t_qz, qz_vs_eigs=_rel(lam_q, lam_s))
    else:
        rec["qz_s"] = None
    rec["load1_end"] = _load1()
    return rec


def ladder_exact(N: int) -> np.ndarray:
    j = np.arange(1, COUNT + 1)
    return -4.0 * np.sin((2 * j - 1) * np.pi / (2 * (2 * N + 1))) ** 2


def run_all(qz_max: int, sizes: tuple[int, ...] = LADDER_SIZES) -> dict[str, Any]:
    import bondflow.scenes as scenes
    from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

    rows = []
    for label, scene_file in (("rotating beam, hub locked (10 elements)", "rotating_beam_locked.toml"),
                              ("rotating beam, hub free (10 elements)", "rotating_beam.toml")):
        path = ROOT / "examples" / "rotating_beam" / scene_file
        rec = run_case(label, lambda path=path: scenes.load(path).compile(), zero_hz=1e-6, qz_max=qz_max, repeats=3)
        if "locked" in scene_file:
            rec["exact_err"] = _rel(np.array(rec["eigs_hz"][:3]), CANTILEVER_HZ)
        rows.append(rec)
        print(_row_text(rec), flush=True)
    for N in sizes:
        rec = run_case(f"RC ladder N = {N:,}", lambda N=N: rc_ladder_model(N).compile(), zero_hz=0.0,
                       qz_max=qz_max, repeats=3 if N <= 1000 else 1)
        lam = np.array([complex(*z) for z in rec["eigs_lambda"]])
        rec["exact_err"] = _rel(lam.real, ladder_exact(N))
        if rec.get("dense_lambda"):
            rec["dense_exact_err"] = _rel(np.array([z[0] for z in rec["dense_lambda"]]), ladder_exact(N))
        rows.append(rec)
        print(_row_text(rec), flush=True)
    from .timing import machine, now  # noqa: PLC0415

    return {"machine": {**machine(), "ran_at": now()}, "count": COUNT, "qz_max": qz_max, "rows": rows}


def _row_text(r: dict[str, Any]) -> str:
    return (f"{r['case']}: n = {r['n']}, eigs {r['eigs_s']:.3g} s, dense {r.get('dense_s')}, qz {r.get('qz_s')}, "
            f"err {r.get('exact_err')}")


def _f(x: Any, fmt: str = ".3g") -> str:
    return "-" if x is None else format(x, fmt)


def section(records: dict[str, Any] | None = None) -> list[str]:
    """The report's markdown lines: how the modes were found, and the table."""
    if records is None:
        records = json.loads(RECORDS_JSON.read_text()) if RECORDS_JSON.exists() else None
    if not records:
        return ["Not run yet: `python -m benchmarks.modes`.", ""]
    m = records["machine"]
    loads = [x for r in records["rows"] for x in (r.get("load1_start"), r.get("load1_end")) if x is not None]
    out = [f"Setup: {m.get('cpu', '?')}, {m['cpus']} cores, Python {m['python']}, numpy {m['numpy']}, scipy "
           f"{m['scipy']} (OPENBLAS_CORETYPE={m.get('OPENBLAS_CORETYPE') or m.get('openblas_coretype') or 'unset'}, "
           f"OPENBLAS_NUM_THREADS={m.get('OPENBLAS_NUM_THREADS', 'unset')}); 1-minute load "
           f"{min(loads):.1f} to {max(loads):.1f}; one process, medians of 3 runs (1 at N = 10,000 and for QZ).", "",
           f"The lowest {records['count']} modes of each model, linearised at its initial state (at rest). "
           "**eigs**: `bondflow.analysis.modes(..., method=\"sparse\")`, shift-invert Arnoldi (ARPACK through "
           "`scipy.sparse.linalg.eigs`) on the sparse pencil, shift 0 (just below 0 where the model has zero "
           "modes); nothing dense is formed. **dense**: `method=\"dense\"`, the state space reduced with the "
           "compiler's structure and every eigenvalue of its A by `scipy.linalg.eig` "
           f"(up to {DENSE_MAX_STATES:,} states). **QZ**: `scipy.linalg.eig(A, E)` of the whole dense pencil "
           f"(up to {records['qz_max']:,} unknowns). Errors: the largest relative difference over the lowest 10 "
           "eigenvalues; *exact* is the ladder's closed form -4 sin^2((2j - 1) pi / (2 (2N + 1))) and, for the "
           "locked cantilever with its tip mass, the first three frequencies 0.5513, 3.5310, 10.0325 Hz of the "
           "Euler-Bernoulli frequency equation.", "",
           "| model | unknowns | states | linearise [s] | eigs [s] | dense eig [s] | QZ [s] "
           "| eigs vs dense | eigs vs QZ | eigs vs exact | dense A / pencil [MB] |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records["rows"]:
        out.append(f"| {r['case']} | {r['n']:,} | {r['states'] if r.get('states') is not None else '-'} | "
                   f"{_f(r['linearize_s'])} | {_f(r['eigs_s'])} | {_f(r.get('dense_s'))} | {_f(r.get('qz_s'))} | "
                   f"{_f(r.get('dense_vs_eigs'), '.1e')} | {_f(r.get('qz_vs_eigs'), '.1e')} | "
                   f"{_f(r.get('exact_err'), '.1e')} | {r['dense_matrix_mb']:.3g} / {r['pencil_mb']:.4g} |")
    out.append("")
    for r in records["rows"]:
        if "beam" in r["case"]:
            out.append(f"- {r['case']}: lowest natural frequencies {', '.join(f'{f:.6g}' for f in r['eigs_hz'][:5])} "
                       f"Hz ...; zero modes left out: {r.get('dense_n_zero', '-')} (dense, by rank), "
                       f"{r['n_zero']} met by eigs near its shift.")
    return out + [""]


def write_report(records: dict[str, Any]) -> None:
    REPORT_MD.write_text("# Modes of large and flexible models\n\n"
                         f"Written by `python -m benchmarks.modes`, {records['machine'].get('ran_at', '?')} UTC.\n\n"
                         + "\n".join(section(records)).strip() + "\n")


def figures() -> list[Path]:
    """The user guide's figures: the locked cantilever's first three mode shapes, the DC motor's Bode plot."""
    import bondflow.scenes as scenes
    from bondflow.analysis import bode_plot, frequency_response, linearize, modes
    from bondflow.analysis.frequency import log_frequencies
    from bondflow.analysis.shapes import mode_shape_plot

    IMG.mkdir(parents=True, exist_ok=True)
    lin = linearize(scenes.load(ROOT / "examples" / "rotating_beam" / "rotating_beam_locked.toml"))
    shapes = mode_shape_plot(modes(lin, count=3), lin.dae, IMG / "modes_cantilever.png",
                             title="hub-locked cantilever with tip mass: first three modes")
    motor = linearize(scenes.load(ROOT / "examples" / "dc_motor.toml"), inputs=["supply"], outputs=["J.port.f"])
    bode = IMG / "bode_dc_motor.png"
    bode_plot(frequency_response(motor, log_frequencies(0.01, 1000.0, 200)), bode,
              title="DC motor: shaft speed per supply voltage")
    return [p for p in (shapes, bode) if p is not None]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.modes", description=__doc__.splitlines()[0])
    ap.add_argument("--qz-max", type=int, default=1501, help="largest pencil (unknowns) for the dense QZ")
    ap.add_argument("--sizes", type=int, nargs="+", default=list(LADDER_SIZES), help="RC ladder sizes N")
    ap.add_argument("--report-only", action="store_true", help="rewrite the report from benchmarks/reports/modes.json")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    if args.report_only:
        write_report(json.loads(RECORDS_JSON.read_text()))
        return 0
    records = run_all(args.qz_max, tuple(args.sizes))
    REPORTS.mkdir(parents=True, exist_ok=True)
    RECORDS_JSON.write_text(json.dumps(records, indent=1))
    write_report(records)
    if not args.no_figures:
        for p in figures():
            print(f"wrote {p}")
    print(f"wrote {REPORT_MD}, {RECORDS_JSON} (python -m benchmarks --report-only puts them in docs/benchmarks.md)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
