"""docs/benchmarks.md and its PNG plots, from the records of the sweep and the scaling run.

Pure formatting: the numbers come from :mod:`benchmarks.workprecision` and
:mod:`benchmarks.scaling` (saved as JSON in benchmarks/reports/), so the
report can be rebuilt without running anything (``python -m benchmarks --report-only``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
IMG = DOCS / "img"
ANALYSIS = Path(__file__).resolve().parent / "reports" / "analysis.md"

#: Plot styles per solver key: (colour, marker, line style).
STYLE = {
    "bondflow": ("C0", "o", "-"), "bondflow-o2": ("C0", "s", "--"), "bondflow-scale": ("C0", "^", ":"),
    "bondflow-filter": ("C5", "o", "--"),
    "bondflow-compiled": ("C9", "D", "-."), "ida": ("C1", "v", "-"), "casadi": ("C2", "P", "-"),
    "scipy-bdf": ("C3", "x", "-"), "scipy-radau": ("C4", "*", "-"),
    "bondflow-nofilter": ("C0", "s", "--"), "ida-o2": ("C1", "^", "--"),  # benchmarks/flexible_problems.py
}


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v) or abs(v) >= 1e299:
            return "inf" if v > 0 else "-inf"
        return f"{v:.{digits}g}"
    return str(v)


def _ok(r: dict[str, Any]) -> bool:
    return r.get("status") == "ok" and r.get("scd") is not None


# ---------------------------------------------------------------------------------------
# equal-accuracy comparisons
# ---------------------------------------------------------------------------------------
def at_equal_scd(rows: list[dict[str, Any]], problem: str, solver: str, peer: str, metric: str) -> list[float]:
    """Ratios solver/peer of ``metric`` at equal scd: for each successful run of
    ``solver``, the peer's metric at the same scd by linear interpolation of
    log(metric) in scd between the peer's runs (no extrapolation)."""
    mine = [r for r in rows if r["problem"] == problem and r["solver"] == solver and _ok(r) and r.get(metric)]
    theirs = sorted(((r["scd"], r[metric]) for r in rows if r["problem"] == problem and r["solver"] == peer
                     and _ok(r) and r.get(metric)), key=lambda p: p[0])
    if len(theirs) < 2:
        return []
    s = np.array([p[0] for p in theirs])
    m = np.log(np.array([p[1] for p in theirs], dtype=float))
    # scd is not always monotone in tolerance; keep the running best accuracy
    keep = np.r_[True, np.diff(np.maximum.accumulate(s)) > 0]
    s, m = s[keep], m[keep]
    out = []
    for r in mine:
        if s[0] <= r["scd"] <= s[-1]:
            out.append(float(r[metric]) / float(np.exp(np.interp(r["scd"], s, m))))
    return out


def _ratio_cell(ratios: list[float]) -> str:
    if not ratios:
        return "no overlap"
    return f"{np.median(ratios):.2f} (range {min(ratios):.2f}-{max(ratios):.2f}, {len(ratios)} runs)"


# ---------------------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------------------
def plot_problem(rows: list[dict[str, Any]], problem: str, title: str, path: Path) -> None:
    """Two panels: scd against median time, and scd against steps; one line per solver;
    failed runs as grey crosses on the bottom axis."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    solvers = _solvers_of(rows, problem)
    for sk in solvers:
        rs = [r for r in rows if r["problem"] == problem and r["solver"] == sk]
        good = [r for r in rs if _ok(r)]
        col, mk, ls = STYLE.get(sk, ("k", ".", "-"))
        label = rs[0]["label"]
        nfail = sum(1 for r in rs if r["status"] == "failed")
        if nfail:
            label += f" ({nfail} failed)"
        for ax, key in zip(axes, ("wall", "steps")):
            xs = [r[key] for r in good if r.get(key)]
            ys = [min(r["scd"], 16.0) for r in good if r.get(key)]
            ax.plot(xs, ys, color=col, marker=mk, ls=ls, label=label, ms=5, lw=1.2)
            fx = [r[key] for r in rs if r["status"] == "failed" and r.get(key)]
            if fx:
                ax.plot(fx, [0.0] * len(fx), ls="none", marker="x", color=col, ms=8, alpha=0.6)
    for ax, xl in zip(axes, ("median time of repeated runs [s]", "steps")):
        ax.set_xscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel("scd (significant correct digits)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title("error against time")
    axes[1].set_title("error against steps")
    axes[1].legend(fontsize=7, loc="best")
    fig.suptitle(title + "  (x on the axis: failed runs)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scaling(scal: dict[str, Any], path: Path) -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(7.5, 5))
    styles = {"bondflow": ("C0", "o", "-"), "bondgraphtools": ("C5", "s", "-"), "floor-scipy": ("C3", "x", "--"),
              "floor-casadi": ("C2", "P", "--")}
    for key, series in scal["series"].items():
        pts = [(p["N"], p["total"]) for p in series["points"] if p.get("total") is not None]
        if not pts:
            continue
        col, mk, ls = styles.get(key, ("k", ".", "-"))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=col, marker=mk, ls=ls, label=series["label"])
    for i, (tool, pts) in enumerate(scal.get("published", {}).items()):
        ax.plot([p[0] for p in pts], [p[1] for p in pts], ls=":", marker="d", color=f"C{6 + i}", alpha=0.7,
                label=f"{tool} (published, another machine)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (stages of the RC ladder)")
    ax.set_ylabel("total time: build + compile + solve [s]")
    ax.set_title("RC ladder scaling (rtol 1e-6)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# markdown
# ---------------------------------------------------------------------------------------
COLS = ["rtol", "steps", "failed_steps", "nre", "nje", "nlu", "scd", "mescd", "wall"]
HEAD = ["rtol", "steps", "failed steps", "nre", "nje", "nlu", "scd", "mescd", "median time [s]", "runs", "result"]


def table(rows: list[dict[str, Any]], problem: str, solver: str) -> list[str]:
    rs = [r for r in rows if r["problem"] == problem and r["solver"] == solver]
    out = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    for r in rs:
        if r["status"] == "not run":
            out.append(f"| {r['rtol']:.1e} | " + " | ".join(["-"] * 9) + f" | {r['message']} |")
            continue
        cells = [f"{r['rtol']:.1e}"] + [_fmt(r.get(c)) for c in COLS[1:]]
        cells.append(str(len(r.get("walls", []))))
        cells.append("ok" if r["status"] == "ok" else f"**FAILED**: {r['message'][:160]}")
        out.append("| " + " | ".join(cells) + " |")
    return out


def targets_section(rows: list[dict[str, Any]], problems: list[str]) -> list[str]:
    """Issue 3's targets, measured at equal scd."""
    out = ["| problem | steps / IDA's | nlu / IDA's | time / scikit-sundae's | time / CasADi IDAS's "
           "| bondflow failures | IDA failures |", "|---|---|---|---|---|---|---|"]
    for pk in problems:
        fails_b = sum(1 for r in rows if r["problem"] == pk and r["solver"] == "bondflow" and r["status"] == "failed")
        fails_i = sum(1 for r in rows if r["problem"] == pk and r["solver"] == "ida" and r["status"] == "failed")
        out.append(f"| {pk} | {_ratio_cell(at_equal_scd(rows, pk, 'bondflow', 'ida', 'steps'))} "
                   f"| {_ratio_cell(at_equal_scd(rows, pk, 'bondflow', 'ida', 'nlu'))} "
                   f"| {_ratio_cell(at_equal_scd(rows, pk, 'bondflow', 'ida', 'wall'))} "
                   f"| {_ratio_cell(at_equal_scd(rows, pk, 'bondflow', 'casadi', 'wall'))} | {fails_b} | {fails_i} |")
    return out


def scaling_section(scal: dict[str, Any]) -> list[str]:
    out = ["| N | " + " | ".join(s["label"] for s in scal["series"].values()) + " |",
           "|---|" + "---|" * len(scal["series"])]
    Ns = sorted({p["N"] for s in scal["series"].values() for p in s["points"]})
    for N in Ns:
        cells = []
        for s in scal["series"].values():
            p = next((q for q in s["points"] if q["N"] == N), None)
            if p is None:
                cells.append("-")
            elif p.get("total") is None:
                cells.append(p.get("note", "-"))
            else:
                extra = f" ({p['note']})" if p.get("note") else ""
                cells.append(f"{p['total']:.3g}{extra}")
        out.append(f"| {N:,} | " + " | ".join(cells) + " |")
    return out


def write(wp: dict[str, Any] | None, scal: dict[str, Any] | None, path: Path = DOCS / "benchmarks.md") -> Path:
    """Write the report (and its plots) from the saved records."""
    from .workprecision import PROBLEMS  # noqa: PLC0415

    lines = ["# Benchmarks: what accuracy costs in time", "",
             "Generated by `python -m benchmarks` (or `nox -s bench`) from benchmarks/workprecision.py, "
             "benchmarks/scaling.py and the peer adapters of benchmarks/peers.py; the raw records are in "
             "benchmarks/reports/*.json. Do not edit by hand: edit benchmarks/reports/analysis.md (included below) "
             "or the generator.", ""]
    if wp:
        m = wp["machine"]
        lines += ["## Machine", "",
                  f"- {m.get('cpu', '?')}, {m.get('cpus')} cores, {m.get('platform')}",
                  f"- Python {m.get('python')}, numpy {m.get('numpy')}, scipy {m.get('scipy')}, "
                  f"scikit-sundae {m.get('sksundae')}, CasADi {m.get('casadi')}; bondflow at commit "
                  f"{m.get('commit', '?')}",
                  f"- sweep runs between {_span(wp['rows'])} UTC; 1-minute load average during the runs "
                  f"{_load_range(wp['rows'])} (2 cores: above 2 means runs shared the cores)",
                  f"- {wp.get('shared_note', '')}", ""]
    if ANALYSIS.exists():
        lines += [ANALYSIS.read_text().rstrip(), ""]
    if wp:
        rows = wp["rows"]
        problems = [p for p in PROBLEMS if any(r["problem"] == p for r in rows)]
        lines += ["## Targets of issue 3, measured", "",
                  "Ratios bondflow BDF / peer at equal scd (the peer's value interpolated in log scale between its "
                  "two runs that bracket bondflow's scd; median and range over bondflow's runs inside the peer's "
                  "scd range). Targets: steps and nlu <= 1 against IDA, time < 1 against scikit-sundae (both call "
                  "the same Python residual), time <= 3 against CasADi's compiled IDAS.", ""]
        lines += targets_section(rows, problems) + [""]
        lines += ["## Protocol", "",
                  "- rtol from 1e-2 to 1e-10 in half decades; atol = rtol except Robertson "
                  "(atol = rtol * (1e-4, 1e-10, 1e-4), the test set's weights).",
                  "- scd = -log10 of the largest relative error at the end time over the reference components; "
                  "mescd with the weights atol/rtol (shared/REFERENCES.md).",
                  "- time: the integration only (wall clock, median of the repeated runs; the run count is in the "
                  "table; a problem's solvers run interleaved, every solver once at each tolerance and the repeats "
                  "in rounds, so that a change of load weighs on all of them). CasADi's symbolic build and code generation are excluded (see `build` in the JSON). "
                  "IDA through scikit-sundae and bondflow call the same Python residual and analytic Jacobians of "
                  "the reference problem, assembled into the same dense matrix below 100 unknowns; IDA runs as one "
                  "scikit-sundae `solve` (its compiled one-step loop, not a Python loop of steps); CasADi IDAS evaluates compiled SX expressions; scipy BDF/Radau run the "
                  "problem's explicit ODE form where it has one (a different, smaller system).",
                  "- IDA (scikit-sundae 1.2) has no IDASetSuppressAlg: index-2 variables get atol = 1e10, which "
                  "excludes them from its error test; CasADi IDAS runs with suppress_algebraic on index-2 forms.",
                  f"- a (problem, solver) sweep stops tightening once a run takes more than "
                  f"{wp.get('budget', '?')} s; those rows say 'not run'.", ""]
        for pk in problems:
            spec = PROBLEMS[pk]
            img = IMG / f"wp_{pk}.png"
            plot_problem(rows, pk, spec.title, img)
            lines += [f"## {spec.title}", "", f"![work-precision, {pk}](img/{img.name})", ""]
            for sk in _solvers_of(rows, pk):
                label = next(r["label"] for r in rows if r["problem"] == pk and r["solver"] == sk)
                lines += [f"### {label}", ""] + table(rows, pk, sk) + [""]
    if scal:
        img = IMG / "scaling_rc_ladder.png"
        plot_scaling(scal, img)
        lines += ["## Scaling: the RC ladder from N = 10 to 10,000", "", f"![scaling](img/{img.name})", "",
                  scal.get("description", ""), "", "Total time [s] (build + compile + solve, rtol 1e-6; "
                  "median of repeated runs where stated):", ""]
        lines += scaling_section(scal) + [""]
        if scal.get("published"):
            lines += ["Published totals, other machines (shared/REFERENCES.md): " + "; ".join(
                f"{tool}: " + ", ".join(f"N = {n:,}: {t:g} s" for n, t in pts)
                for tool, pts in scal["published"].items()), ""]
        for note in scal.get("notes", []):
            lines += [f"- {note}"]
        lines += [""]
    # the flexible examples' section (benchmarks/flexible_problems.py): its own records, kept in place
    from .flexible_problems import section as flexible_section  # noqa: PLC0415

    lines += [""] + flexible_section()
    # the modes section (benchmarks/modes.py): its own records, kept in place too
    from .modes import section as modes_section  # noqa: PLC0415

    lines += [""] + modes_section()
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def _solvers_of(rows: list[dict[str, Any]], problem: str) -> list[str]:
    """The solver keys with records for ``problem``, in the order of the solver table (bondflow's
    variants first), whatever order the records were merged in."""
    from .workprecision import SOLVERS  # noqa: PLC0415

    order = {k: i for i, k in enumerate(SOLVERS)}
    keys = dict.fromkeys(r["solver"] for r in rows if r["problem"] == problem)
    return sorted(keys, key=lambda k: order.get(k, len(order)))


def _span(rows: list[dict[str, Any]]) -> str:
    ts = sorted(r["ran_at"] for r in rows if r.get("ran_at"))
    return f"{ts[0]} and {ts[-1]}" if ts else "?"


def _load_range(rows: list[dict[str, Any]]) -> str:
    ls = [r["load1"] for r in rows if r.get("load1") is not None]
    return f"{min(ls):.1f} to {max(ls):.1f} (median {float(np.median(ls)):.1f})" if ls else "?"
