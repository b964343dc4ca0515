"""docs/benchmarks.md and its diagrams, from the records the benchmarks saved.

Pure formatting: every number comes from a JSON record in benchmarks/reports/ (the work-precision
sweep, its check with a new interpreter per run, the flexible sweep, the scaling run, the example
scenes, the paper examples, the modes, the solver core), so the report is rebuilt without running
anything (``python -m benchmarks --report-only``). A section whose records do not exist is left out.
The report is for a user: how to read it, then per problem its setup, one diagram and one table of
the ratios the project states as targets. Every run's row goes to benchmarks/reports/workprecision.md
(and the JSON), not into the report, which stays under :data:`MAX_BYTES`.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
IMG = DOCS / "img"
REPORTS = ROOT / "benchmarks" / "reports"
#: The size the report must stay under (a user reads it in minutes).
MAX_BYTES = 30 * 1024

#: Plot styles per solver key: (colour, marker, line style).
STYLE = {
    "bondflow": ("C0", "o", "-"), "bondflow-o2": ("C0", "s", "--"), "bondflow-scale": ("C0", "^", ":"),
    "bondflow-filter": ("C5", "o", "--"),
    "bondflow-compiled": ("C9", "D", "-."), "ida": ("C1", "v", "-"), "casadi": ("C2", "P", "-"),
    "scipy-bdf": ("C3", "x", "-"), "scipy-radau": ("C4", "*", "-"),
    "bondflow-nofilter": ("C0", "s", "--"), "ida-o2": ("C1", "^", "--"),  # benchmarks/flexible_problems.py
}

#: The ratios bondflow BDF / peer at equal scd that the project states targets for, on the three
#: problems it names: (peer, metric, heading, target, comparison). Other problems show the same
#: ratios without a target.
TARGETS: tuple[tuple[str, str, str, float, str], ...] = (
    ("casadi", "wall", "time / CasADi IDAS", 3.0, "<="),
    ("ida", "wall", "time / scikit-sundae", 1.0, "<"),
    ("ida", "steps", "steps / IDA", 1.0, "<="),
    ("ida", "nlu", "LUs / IDA", 1.0, "<="),
)
TARGET_PROBLEMS = ("robertson", "pendulum", "transistor")
#: Why a target can be missed (shown beside a missed one; the measured figures are in its section).
WHY_MISSED = {
    "casadi": "CasADi evaluates compiled expressions; bondflow's step is interpreted Python, whose cost a step "
              "sets the ratio on a problem of a few unknowns",
    "ida": "IDA's C loop and bondflow call the same Python residual and matrices; what is left is the cost of "
           "bondflow's interpreted step against IDA's compiled one",
    "ida-count": "bondflow's step-size, order and matrix-reuse rules take more steps or LU factorisations than "
                 "IDA's on this problem",
    "busy": "a run whose linear algebra is not held to one BLAS thread waits for a core the busy process holds",
    "against": "this code's step costs more than the earlier code's on this problem",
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


def _load(name: str) -> Any:
    path = REPORTS / name
    return json.loads(path.read_text()) if path.exists() else None


# ---------------------------------------------------------------------------------------
# equal-accuracy comparisons
# ---------------------------------------------------------------------------------------
def _value(r: dict[str, Any], metric: str, round_: int | None) -> Any:
    """A row's ``metric``; for ``wall`` in round ``round_``, that round's figure (a run measured in
    fewer rounds, being over the budget or failed, gives its last)."""
    if metric == "wall" and round_ is not None and r.get("walls"):
        return r["walls"][min(round_, len(r["walls"]) - 1)]
    return r.get(metric)


def at_equal_scd(rows: list[dict[str, Any]], problem: str, solver: str, peer: str, metric: str,
                 round_: int | None = None) -> list[float]:
    """Ratios solver / peer of ``metric`` at equal scd: for each successful run of ``solver``, the
    peer's metric at the same scd by linear interpolation of log(metric) in scd between the peer's
    runs (no extrapolation). ``round_``: the times of that round only (see :func:`_value`)."""
    mine = [r for r in rows if r["problem"] == problem and r["solver"] == solver and _ok(r)
            and _value(r, metric, round_)]
    theirs = sorted(((r["scd"], _value(r, metric, round_)) for r in rows if r["problem"] == problem
                     and r["solver"] == peer and _ok(r) and _value(r, metric, round_)), key=lambda p: p[0])
    if len(theirs) < 2:
        return []
    s = np.array([p[0] for p in theirs])
    m = np.log(np.array([p[1] for p in theirs], dtype=float))
    # scd is not always monotone in tolerance; keep the running best accuracy
    keep = np.r_[True, np.diff(np.maximum.accumulate(s)) > 0]
    s, m = s[keep], m[keep]
    return [float(_value(r, metric, round_)) / float(np.exp(np.interp(r["scd"], s, m)))
            for r in mine if s[0] <= r["scd"] <= s[-1]]


def ratio(rows: list[dict[str, Any]], problem: str, solver: str, peer: str, metric: str) -> dict[str, Any] | None:
    """:func:`at_equal_scd`'s median over the runs, the range over the runs, and for times the
    same median computed round by round (``rounds``: its lowest and highest)."""
    rs = at_equal_scd(rows, problem, solver, peer, metric)
    if not rs:
        return None
    out: dict[str, Any] = {"median": float(np.median(rs)), "lo": min(rs), "hi": max(rs), "runs": len(rs)}
    if metric == "wall":
        n = max((len(r.get("walls", [])) for r in rows if r["problem"] == problem), default=0)
        per = [float(np.median(x)) for x in (at_equal_scd(rows, problem, solver, peer, metric, k) for k in range(n)) if x]
        if len(per) > 1:
            out["rounds"] = (min(per), max(per))
    return out


def _cell(q: dict[str, Any] | None, target: float | None = None, cmp: str = "<=") -> str:
    if q is None:
        return "no overlap"
    met = ""
    if target is not None:
        ok = q["median"] <= target if cmp == "<=" else q["median"] < target
        met = " met" if ok else " **missed**"
    spread = f" (rounds {q['rounds'][0]:.2f}-{q['rounds'][1]:.2f})" if "rounds" in q else ""
    return f"**{q['median']:.2f}**{met}{spread}, runs {q['lo']:.2f}-{q['hi']:.2f} (n = {q['runs']})"


# ---------------------------------------------------------------------------------------
# diagrams
# ---------------------------------------------------------------------------------------
def plot_problem(rows: list[dict[str, Any]], problem: str, title: str, path: Path) -> None:
    """Work-precision: scd against time, one line per solver; failed runs as crosses on the axis."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(7.2, 4.4))
    for sk in _solvers_of(rows, problem):
        rs = [r for r in rows if r["problem"] == problem and r["solver"] == sk]
        good = [r for r in rs if _ok(r) and r.get("wall")]
        col, mk, ls = STYLE.get(sk, ("k", ".", "-"))
        label = rs[0]["label"]
        nfail = sum(1 for r in rs if r["status"] == "failed")
        if nfail:
            label += f" ({nfail} failed)"
        ax.plot([r["wall"] for r in good], [min(r["scd"], 16.0) for r in good], color=col, marker=mk, ls=ls,
                label=label, ms=5, lw=1.2)
        fx = [r["wall"] for r in rs if r["status"] == "failed" and r.get("wall")]
        if fx:
            ax.plot(fx, [0.0] * len(fx), ls="none", marker="x", color=col, ms=8, alpha=0.6)
    ax.set_xscale("log")
    ax.set_xlabel("time of a solve [s] (median of the rounds' fresh-process bests)")
    ax.set_ylabel("scd (significant correct digits)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title + "\n(up and to the left is better; x on the axis: a failed run)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_scaling(scal: dict[str, Any], path: Path) -> None:
    """Total time and peak RSS growth against N, per series (medians of the rounds); BondGraphTools and the
    published totals of other tools on the time panel, dotted."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    med = scal["summary"]["medians"]
    styles = {"floor": ("C3", "x", "--"), "casadi": ("C2", "P", "--"), "python": ("C0", "o", "-"),
              "full": ("C9", "D", "-"), "scene": ("C1", "s", "-")}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10.5, 5.2))
    for key, label in scal["labels"].items():
        ns = [n for n in scal["sizes"] if (med.get(key, {}).get(str(n)) or {}).get("total")]
        if not ns:
            continue
        col, mk, ls = styles.get(key, ("k", ".", "-"))
        ax1.plot(ns, [med[key][str(n)]["total"] for n in ns], color=col, marker=mk, ls=ls, label=label)
        ax2.plot(ns, [max(med[key][str(n)]["rss_growth"] or 0.0, 0.5) for n in ns], color=col, marker=mk, ls=ls,
                 label=label)
    bgt = [(p["N"], p["total"]) for p in scal.get("bondgraphtools", []) if p.get("total") is not None]
    if bgt:
        ax1.plot(*zip(*bgt), color="C5", marker="s", ls=":", label="BondGraphTools 0.4.6 (derivation only)")
    for i, (tool, pts) in enumerate(scal.get("published", {}).items()):
        ax1.plot([p[0] for p in pts], [p[1] for p in pts], ls=":", marker="d", color=f"C{6 + i}", alpha=0.7,
                 label=f"{tool} (published)")
    ax1.set(xscale="log", yscale="log", xlabel="N (cells of the RC ladder)",
            ylabel="total: build + compile + solve [s]", title="time (down is better)")
    ax2.set(xscale="log", yscale="log", xlabel="N (cells of the RC ladder)", ylabel="peak RSS growth [MiB]",
            title="memory of the run (0.5: under 1 MiB)")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.legend(*ax1.get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=6.5, frameon=False)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# pieces of text
# ---------------------------------------------------------------------------------------
def _solvers_of(rows: list[dict[str, Any]], problem: str) -> list[str]:
    """The solver keys with records for ``problem``, in the order of the solver table."""
    from .workprecision import SOLVERS  # noqa: PLC0415

    order = {k: i for i, k in enumerate(SOLVERS)}
    keys = dict.fromkeys(r["solver"] for r in rows if r["problem"] == problem)
    return sorted(keys, key=lambda k: order.get(k, len(order)))


def _loads(rows: list[dict[str, Any]]) -> str:
    ls = [r["load1"] for r in rows if r.get("load1") is not None]
    return f"{min(ls):.1f}-{max(ls):.1f} (median {statistics.median(ls):.1f})" if ls else "?"


def _span(rows: list[dict[str, Any]]) -> str:
    ts = sorted(r["ran_at"] for r in rows if r.get("ran_at"))
    return f"{ts[0]} to {ts[-1][-5:]} UTC" if ts else "?"


def _threads(rows: list[dict[str, Any]]) -> str:
    """What threadpoolctl reported inside the runs, in short: BLAS threads (and how many libraries), OpenMP."""
    th = next((r["threads"] for r in rows if r.get("threads")), None)
    if not th:
        return "threads not recorded"
    blas = [t.rsplit(": ", 1)[1] for t in th if "openblas" in t.lower()]
    other = [t for t in th if "openblas" not in t.lower()]
    out = f"BLAS threads {'/'.join(sorted(set(blas)))} ({len(blas)} OpenBLAS libraries)" if blas else ""
    return ", ".join([x for x in [out] + other if x])


def _rtols(rs: list[dict[str, Any]]) -> str:
    """A list of tolerances in short: the first and last and how many."""
    ts = sorted((r["rtol"] for r in rs), reverse=True)
    return f"{ts[0]:.1e}" if len(ts) == 1 else f"{ts[0]:.1e} to {ts[-1]:.1e} ({len(ts)} runs)"


def _setup_line(m: dict[str, Any]) -> str:
    peers = ", ".join(f"{k} {m.get(k, '?')}" for k in ("scikit-sundae", "SUNDIALS (scikit-sundae)", "casadi", "scipy",
                                                        "numpy", "threadpoolctl"))
    return (f"{m.get('cpu', '?')}, {m.get('cpus')} cores, {m.get('platform')}; Python {m.get('python')}, "
            f"bondflow {m.get('bondflow', '?')}, {peers}; OPENBLAS_NUM_THREADS={m.get('OPENBLAS_NUM_THREADS')}, "
            f"OPENBLAS_CORETYPE={m.get('OPENBLAS_CORETYPE')}")


def _versions_of(m: dict[str, Any]) -> str:
    """What ran the flexible sweep's solvers, in one phrase."""
    return (f"Versions: bondflow {m.get('bondflow', '?')}, scikit-sundae {m.get('scikit-sundae', '?')} (SUNDIALS "
            f"{m.get('SUNDIALS (scikit-sundae)', '?')})")


def _failures(rows: list[dict[str, Any]], problem: str) -> str:
    parts = []
    for sk in _solvers_of(rows, problem):
        rs = [r for r in rows if r["problem"] == problem and r["solver"] == sk]
        bad = [r for r in rs if r["status"] == "failed"]
        notrun = [r for r in rs if r["status"] == "not run"]
        label = rs[0]["label"]
        if bad:
            parts.append(f"{label} failed at rtol {_rtols(bad)} ({bad[0]['message'].strip().splitlines()[-1][-80:]})")
        if notrun:
            parts.append(f"{label} not run from rtol {notrun[0]['rtol']:.1e} on (a looser run was over the budget)")
    return "; ".join(parts) if parts else "none"


def _ratio_table(rows: list[dict[str, Any]], problem: str, peers: list[tuple[str, str]],
                 targets: bool) -> list[str]:
    """bondflow / each peer at equal scd: time, steps, LUs (targets in the cells where stated)."""
    tmap = {(p, m): (t, c) for p, m, _, t, c in TARGETS} if targets else {}
    out = ["| bondflow BDF / peer, at equal scd | time | steps | LU factorisations |", "|---|---|---|---|"]
    for peer, label in peers:
        cells = []
        for metric in ("wall", "steps", "nlu"):
            if metric != "wall" and not any(r["problem"] == problem and r["solver"] == peer and r.get(metric)
                                            for r in rows):
                cells.append("not reported")
                continue
            t = tmap.get((peer, metric))
            q = ratio(rows, problem, "bondflow", peer, metric)
            cells.append(_cell(q, *(t or (None,))) + (f" (target {t[1]} {t[0]:g})" if t else ""))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
def glance(wp: dict[str, Any] | None, scal: dict[str, Any] | None, core: dict[str, Any] | None,
           fourbar: dict[str, Any] | None = None) -> list[str]:
    """The targets the project states, measured, in one table."""
    out = ["## The targets at a glance", "",
           "Each figure is explained in its section below. \"met\" compares the median with the target; "
           "a missed one says why.", "",
           "| figure | target | measured | |", "|---|---|---|---|"]

    def verdict(ok: bool, why: str) -> str:
        return "met" if ok else f"**missed**: {WHY_MISSED[why]}"

    if wp:
        rows = wp["rows"]
        for pk in TARGET_PROBLEMS:
            for peer, metric, head, target, cmp in TARGETS:
                q = ratio(rows, pk, "bondflow", peer, metric)
                if q is None:
                    continue
                ok = q["median"] <= target if cmp == "<=" else q["median"] < target
                spread = f" (rounds {q['rounds'][0]:.2f}-{q['rounds'][1]:.2f})" if "rounds" in q else ""
                out.append(f"| {pk}: {head} at equal scd | {cmp} {target:g} | {q['median']:.2f}{spread} | "
                           f"{verdict(ok, peer if metric == 'wall' else 'ida-count')} |")
    if scal and scal.get("summary"):
        out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in ladder_targets(scal)]
    if fourbar:
        out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in fourbar_targets(fourbar)]
    if core:
        from .solver_core import AGAINST_TARGET, BUSY_TARGET  # noqa: PLC0415

        if core.get("busy"):
            w = max(r["busy_over_quiet"] for r in core["busy"] if r["threads_limited"])
            out.append(f"| solver core: busy / quiet beside one busy process, largest | <= {BUSY_TARGET:g} | {w:.2f} | "
                       f"{verdict(w <= BUSY_TARGET, 'busy')} |")
        if core.get("against"):
            for key in dict.fromkeys(r["problem"] for r in core["against"]):
                x = statistics.median(r["ratio"] for r in core["against"] if r["problem"] == key)
                out.append(f"| solver core: {key}, time / the code before its redesign | <= {AGAINST_TARGET:g} | "
                           f"{x:.3f} | {verdict(x <= AGAINST_TARGET, 'against')} |")
    return out + [""]


def how_to_read(wp: dict[str, Any] | None, spawn: dict[str, Any] | None) -> list[str]:
    out = ["## How to read this", "",
           "- **scd** (significant correct digits) = -log10 of the largest relative error at the end time over "
           "the reference's components; **mescd** weighs the error with atol/rtol. Both are the scores of the "
           "Test Set for IVP Solvers (Mazzia and Magherini, release 2.4, section I.3); 4 scd is four correct digits.",
           "- **At equal scd.** Solvers reach different accuracy at the same tolerance, so a ratio compares them "
           "where they reach the same scd: for each bondflow run, the peer's time (or steps, or LU "
           "factorisations) at that scd, interpolated in log scale between the peer's two runs that bracket it "
           "(no extrapolation; bondflow runs outside the peer's scd range do not count).",
           "- **A ratio** is bondflow BDF's figure over the peer's: below 1, bondflow is cheaper. A cell gives the "
           "median over bondflow's runs, then \"rounds\": the same median from each round's times alone (how "
           "much a re-run moves it), then the range over the runs and their number. Steps and LUs are counts and "
           "do not depend on the machine; times do.",
           "- **Diagrams** plot scd against the time of a solve, one line per solver: up and to the left is better.",
           ""]
    out += ["## How the times were measured", "",
            "- Every time is the integration alone (a model's build and CasADi's symbolic build and code "
            "generation are not in it), measured by `benchmarks/timing.py`:",
            "  - **fresh processes**: every run of a solver at a tolerance is a process that has run nothing "
            "before; it solves once untimed (its warm-up: generated code, caches), then "
            + (f"{wp['policy']['min_repeats']}-{wp['policy']['max_repeats']} more times, the best kept "
               f"(a warm-up over {wp['policy']['long_run']:g} s is the measurement itself)"
               if wp and wp.get("policy") else "a few more times, the best kept") + ";",
            "  - **paired and alternating**: at each tolerance the solvers' processes run back to back, "
            + (f"{wp.get('rounds', '?')} rounds" if wp else "several rounds")
            + ", the order rotated from round to round, so a change of the machine's load weighs on all of "
            "them alike; a time is the median over the rounds;",
            "  - **BLAS threads**: where bondflow holds BLAS to one thread (dense runs, up to 150 unknowns) every "
            "solver's runs are held to one thread too (threadpoolctl); above that none is. The thread counts "
            "the libraries reported are in each problem's setup.",
            "- The processes are forked from a server that has imported the libraries and run nothing "
            "(milliseconds to start instead of a second of imports)."]
    if spawn and wp:
        cmp = []
        for pk in dict.fromkeys(r["problem"] for r in spawn["rows"]):
            a, b = ratio(wp["rows"], pk, "bondflow", "casadi", "wall"), ratio(spawn["rows"], pk, "bondflow", "casadi",
                                                                               "wall")
            if a and b:
                cmp.append(f"{pk} {b['median']:.2f} (forked: {a['median']:.2f})")
        if cmp:
            out[-1] += (" As a check, the same time / CasADi IDAS ratios measured with a new interpreter for every "
                        f"run (`python -m benchmarks --check-spawn`, {_span(spawn['rows'])}): " + ", ".join(cmp) + ".")
    if wp:
        m = wp["machine"]
        out += [f"- Machine: {_setup_line(m)}.",
                f"- The sweep ran {_span(wp['rows'])}; the 1-minute load average during its runs was "
                f"{_loads(wp['rows'])} on 2 cores shared with other work (a load above 1 means another process "
                "competed for the second core; times carry that, counts and scd do not).",
                "- Peers: **IDA** (SUNDIALS, through scikit-sundae) calls the same Python residual and analytic "
                "Jacobians as bondflow, assembled into the same dense matrix below 100 unknowns; it runs as one "
                "`solve` in scikit-sundae's compiled loop; its index-2 variables get atol = 1e10 (scikit-sundae has no "
                "`IDASetSuppressAlg`). **CasADi IDAS** evaluates the residual compiled from CasADi expressions, "
                "with suppress_algebraic on index-2 forms. **scipy BDF** runs the problem's explicit ODE form (a "
                "different, smaller system) where it has one. Tolerances: rtol from 1e-2 to 1e-10 in half "
                "decades, atol = rtol (Robertson: atol = rtol x (1e-4, 1e-10, 1e-4), the test set's weights). "
                f"A solver stops tightening after a run slower than {wp.get('budget', '?'):g} s.",
                "- Every run's counters, scd and times: [benchmarks/reports/workprecision.md]"
                "(../benchmarks/reports/workprecision.md) (and the JSON beside it).", ""]
    return out


def problem_section(rows: list[dict[str, Any]], pk: str, plots: bool = True,
                    m: dict[str, Any] | None = None) -> list[str]:
    from .workprecision import PROBLEMS, SOLVERS  # noqa: PLC0415

    spec = PROBLEMS[pk]
    rs = [r for r in rows if r["problem"] == pk]
    img = IMG / f"wp_{pk}.png"
    if plots:
        plot_problem(rows, pk, spec.title, img)
    solvers = _solvers_of(rows, pk)
    peers = [(k, SOLVERS[k].label) for k in ("ida", "casadi", "scipy-bdf", "scipy-radau") if k in solvers]
    tols = sorted({r["rtol"] for r in rs})
    out = [f"### {spec.title}", "",
           f"Setup: {spec.n:,} unknowns; rtol {tols[-1]:.0e} to {tols[0]:.0e}; solvers: "
           + ", ".join(SOLVERS[k].label for k in solvers)
           + f"; {'BLAS held to one thread for every solver' if spec.n <= 150 else 'BLAS threads not held'} "
           f"({_threads(rs)}); load {_loads(rs)}. Failures: {_failures(rows, pk)}.", "",
           f"![work-precision, {spec.title}](img/{img.name})", ""]
    out += _ratio_table(rows, pk, peers, targets=pk in TARGET_PROBLEMS)
    if "bondflow-compiled" in solvers:
        q = ratio(rows, pk, "bondflow-compiled", "bondflow", "wall")
        out += ["", "The same ladder built from bond-graph components and compiled (5N + 1 unknowns), against the "
                f"hand-written DAE (N unknowns), both by bondflow: time {_cell(q)}."]
    return out + [""]


def flexible_section(flex: dict[str, Any], plots: bool = True) -> list[str]:
    from .flexible_problems import CRAWL_MAX_STEPS, IDA_MAX_STEPS, RTOL_RANGE, SPECS  # noqa: PLC0415

    rows = flex["rows"]
    refs = _load("flexible_reference.json") or {}
    out = ["## The source paper's flexible examples", "",
           "Two compiled bond-graph models with beam elements (plugins bondflow-joint and bondflow-beam), index 2: "
           "the rotating beam (hub, ten co-rotational elements, tip mass, torque 7 N m sin(2 pi t / 2 s)) and the "
           "four-bar with flexible links (1 / 6 / 4 elements). Neither has a published reference solution: the "
           "reference is bondflow's own BDF at a tight tolerance, checked by a run one decade looser, so scd here "
           "measures convergence to bondflow's tight answer, not against an independent solution. Peers: IDA "
           "on the same compiled residual and iteration matrix (dense LU), at its default max order 5 and at "
           f"max order 2, at most {IDA_MAX_STEPS:,} steps; bondflow also without its filtered error estimate "
           f"(at most {CRAWL_MAX_STEPS:,} steps). CasADi and scipy need a symbolic residual or an ODE form, "
           "which a compiled model does not offer. Every solver starts from the same consistent values (bondflow "
           "with `initialize=False`). atol = rtol on every unknown. "
           + _versions_of(flex.get("machine", {})) + ".", ""]
    for key, spec in SPECS.items():
        rs = [r for r in rows if r["problem"] == key]
        if not rs:
            continue
        ref = refs.get(key, {})
        img = IMG / f"wp_{key}.png"
        if plots:
            plot_problem(rows, key, spec.title, img)
        lo, hi = RTOL_RANGE[key]
        out += [f"### {spec.title}", "",
                f"Setup: scored at t = {spec.t_end:g} s on " + ", ".join(f"`{o}`" for o in spec.outputs)
                + f"; rtol {hi:.0e} to {lo:.0e}; reference rtol {ref.get('rtol', float('nan')):g}, its check agrees "
                f"to scd {ref.get('check_scd', float('nan')):.1f} (higher scores are not meaningful); load "
                f"{_loads(rs)}, BLAS threads not held ({_threads(rs)}). Failures: {_failures(rows, key)}.", "",
                f"![work-precision, {spec.title}](img/{img.name})", ""]
        peers = [(k, next(r["label"] for r in rs if r["solver"] == k)) for k in ("ida", "ida-o2", "bondflow-nofilter")
                 if any(r["solver"] == k for r in rs)]
        out += _ratio_table(rows, key, peers, targets=False) + [""]
    return out


def _ladder(scal: dict[str, Any], series: str, n: int) -> dict[str, Any]:
    """The medians of ``series`` at ``n`` cells ({} where not measured)."""
    return scal["summary"]["medians"].get(series, {}).get(str(n)) or {}


def _ladder_ratio(scal: dict[str, Any], name: str, n: int) -> tuple[float | None, str]:
    """A ratio of the medians at ``n`` cells, and its range over the rounds as text ("" if one round)."""
    r = scal["summary"]["ratios"].get(str(n), {}).get(name) or {}
    lo_hi = r.get("rounds")
    return r.get("ratio"), (f" ({lo_hi[0]:.2f}-{lo_hi[1]:.2f})" if lo_hi and lo_hi[0] != lo_hi[1] else "")


def ladder_targets(scal: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """The scaling targets, measured: (figure, target, measured, verdict) rows for the targets table."""
    from .scaling import target_rows  # noqa: PLC0415

    out = []
    for t in target_rows(scal):
        name, n, target, x = t["name"], t["N"], t["target"], t["ratio"]
        if x is None:
            continue
        p, f, sc = _ladder(scal, "python", n), _ladder(scal, "floor", n), _ladder(scal, "scene", n)
        _, spread = _ladder_ratio(scal, name, n)
        if name == "python/floor":
            fig = f"RC ladder N = {n:,}: total / floor, default compile"
            why = (f"build {p['build']:.2f} s + compile {p['compile']:.2f} s, interpreted Python per component and "
                   f"bond, against the floor's whole {f['total']:.2f} s (the solve: {p['solve']:.2f} s)")
        elif name == "scene/python":
            fig = f"RC ladder N = {n:,}: flat scene / Python API, total"
            parse = f"tomllib's parse alone {sc['parse']:.2f} s" if sc.get("parse") else "tomllib"
            why = (f"reading the file {sc['read']:.2f} s ({parse}; the shape check) and constructing the model "
                   f"{sc['build']:.2f} s, against the Python API's whole {p['total']:.2f} s")
        else:
            fig = f"RC ladder N = {n:,}: peak RSS growth / floor's, default compile"
            why = (f"{p['rss_growth']:.0f} MiB against {f['rss_growth']:.0f} MiB: the model's and the compile's "
                   f"arrays per component and bond")
        ok = x <= target
        out.append((fig, f"<= {target:g}", f"{x:.2f}{spread}", "met" if ok else f"**missed**: {why}"))
    out.append(("RC ladder: a section with these ratios, RSS and growth with N, fresh processes", "stated",
                f"N = {scal['sizes'][0]:,}-{scal['sizes'][-1]:,}", "met"))
    return out


def _fourbar_figures(fb: dict[str, Any]) -> dict[str, Any]:
    """The four-bar record's figures by name: the timed runs' medians, the diagnoses (``scene``: with the
    scene's passes of the error filter, ``one``: one pass), the reference."""
    s, diag = fb["summary"], {(d["flexible"], d["error_filter"]): d for d in fb["diagnosis"]}
    scene, one = diag[(True, None)], diag.get((True, 1))
    rigid = next(d for d in fb["diagnosis"] if not d["flexible"])
    ref = fb["reference"]
    per_step, rigid_per_step = s["flexible"]["wall"] / s["flexible"]["steps"], s["rigid"]["wall"] / s["rigid"]["steps"]
    return {"steps": s["flexible"]["steps"], "wall": s["flexible"]["wall"], "rigid_wall": s["rigid"]["wall"],
            "rigid_steps": s["rigid"]["steps"], "ratio": s["wall_ratio"], "ratio_rounds": s["wall_ratio_rounds"],
            "total_ratio": s.get("total_ratio"), "scene": scene, "one": one, "rigid": rigid, "ref": ref,
            "da1": abs(s["flexible"]["a1"] - ref["a1"]), "dW": abs(s["flexible"]["W"] - ref["W"]) / abs(ref["W"]),
            "n": s["flexible"]["unknowns"], "n_rigid": s["rigid"]["unknowns"], "per_step": per_step,
            "step_cost": per_step / rigid_per_step, "passes": scene["error_filter_passes"]}


def _held_by(d: dict[str, Any], count: int = 3) -> str:
    """The variables that held a run's step most often, with their shares of its steps."""
    return ", ".join(f"`{name}` {share:.0%}" for name, share in d["limiting"][:count])


def _step_cost(f: dict[str, Any]) -> str:
    """What a flexible step costs: its residuals and its passes of the error filter."""
    d = f["scene"]
    return (f"a step ({f['per_step'] * 1e6:.0f} us) makes {d['nre'] / d['steps']:.1f} residual evaluations of "
            f"{d['residual_s'] * 1e6:.0f} us (the 11 beam elements' equations in Python floats) and "
            f"{f['passes']} passes of the error filter of {d['filter_pass_s'] * 1e6:.0f} us (a sparse solve each)")


def fourbar_targets(fb: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """The flexible multibody target, measured: (figure, target, measured, verdict) rows."""
    f, t = _fourbar_figures(fb), fb["targets"]
    ok_steps, ok_wall = f["steps"] <= t["steps"], f["ratio"] <= t["wall_ratio"]
    why_steps = (f"held by {_held_by(f['scene'], 2)} at order 2 (the beam elements' cap): median step "
                 f"{f['scene']['h_median'] * 1e3:.2g} ms")
    why_wall = (f"{f['steps'] / f['rigid_steps']:.0f}x the rigid model's steps, each {f['step_cost']:.1f}x as "
                f"costly ({f['n']} unknowns against {f['n_rigid']}; its section says where a step's time goes)")
    lo, hi = f["ratio_rounds"]
    return [("flexible four-bar, 12 s at rtol 1e-6: steps", f"<= {t['steps']:,}", f"{f['steps']:,}",
             "met" if ok_steps else f"**missed**: {why_steps}"),
            ("flexible four-bar, 12 s: solve time / the rigid four-bar's", f"<= {t['wall_ratio']:g}",
             f"{f['ratio']:.0f} ({lo:.0f}-{hi:.0f})", "met" if ok_wall else f"**missed**: {why_wall}")]


def fourbar_section(fb: dict[str, Any]) -> list[str]:
    """The flexible four-bar over 12 s against its target: its setup, a paragraph of figures and the table of
    the error filter's passes."""
    f, t = _fourbar_figures(fb), fb["targets"]
    timed = [r for rs in fb["timed"].values() for r in rs]
    loads = [x for r in timed for x in (r.get("load1_start"), r.get("load1_end")) if x is not None]
    sc, rig, ref = f["scene"], f["rigid"], f["ref"]
    order5 = rig["orders"].get("5", 0.0)
    out = ["### The flexible four-bar over 12 s", "",
           f"Setup: `{fb['scene']}` with its links flexible (crank 1, rod 6, follower 4 elements, {f['n']} unknowns, "
           f"{f['passes']} passes of the error filter as the scene asks) and `{fb['rigid_scene']}` ({f['n_rigid']} "
           f"unknowns), each `Scene.run(t_end={fb['t_end']:g})` at rtol {_tol(sc['rtol'])}, atol {_tol(sc['atol'])}, "
           f"alternating in new interpreters, {fb['rounds']} rounds, medians; load {min(loads):.1f}-{max(loads):.1f}. Accuracy: the crank angle "
           f"and the torque's work at {fb['t_end']:g} s against the same scene at rtol {_tol(ref['rtol'])} "
           f"({ref['steps']:,} steps). Held by: the variable of largest weighted error, by share of the steps.", "",
           f"The flexible run takes **{f['steps']:,} steps** (target <= {t['steps']:,}) and its solve "
           f"{f['wall']:.2f} s, **{f['ratio']:.0f} times** the rigid run's {f['rigid_wall'] * 1e3:.0f} ms for "
           f"{f['rigid_steps']:,} steps (target <= {t['wall_ratio']:g}). Its crank angle is within {f['da1']:.1e} rad and its work within "
           f"{f['dW']:.1e} (relative) of the reference. The beam elements cap the order at 2 (BDF above 2 "
           f"is not A-stable): the median step is {sc['h_median'] * 1e3:.2g} ms, the rigid "
           f"model's {rig['h_median'] * 1e3:.2g} ms with {order5:.0%} of its steps at order 5; {_step_cost(f)}."]
    if f["ratio"] > t["wall_ratio"]:
        out[-1] += (f" The time is missed by {f['ratio'] / t['wall_ratio']:.1f}x: {f['steps'] / f['rigid_steps']:.0f} "
                    f"times the steps at {f['step_cost']:.1f} times a rigid step's cost.")
    passes = fb.get("passes")
    if passes:
        out += ["", "**The passes of the error filter.** Each pass divides a mode's share of the estimate by "
                "|1 - i h omega / alpha_s| once more: resolved modes stay, those the step damps go. With one pass the "
                "rod's end rotation rates hold the step: P maps the position errors of the short elements' "
                "half-resolved axial modes into them. Up to five passes remove that at the same accuracy; beyond, "
                "the crank angle's error grows:", "",
                "| passes | steps | crank angle error [rad] | work error (relative) | held by |", "|---|---|---|---|---|"]
        out += [f"| {r['error_filter']} | {r['steps']:,} | {abs(r['da1']):.1e} | {abs(r['dW']):.1e} | "
                f"{_held_by(r, 1)} |" for r in passes["fourbar"]]
        beam = passes["beam"]
        out += ["", f"On the rotating beam at 7 N m ({passes['beam_t_end']:g} s, rtol {_tol(passes['beam_rtol'])}, "
                f"atol {_tol(passes['beam_atol'])}; largest error of hub angle and tip against rtol "
                f"{_tol(passes['beam_reference_rtol'])}) the half-resolved modes carry the solution: "
                + "; ".join(f"{r['error_filter']}: {r['steps']:,} steps, {r['error']:.1e}" for r in beam)
                + ". So the beam elements ask for one pass, the four-bar scene for five."]
    return out + [""]


def holders_section(h: dict[str, Any]) -> list[str]:
    """What holds the step in the rotating beam and the spin-up beam: a row a run, its last phase."""
    out = ["### What holds the step in the rotating beam and in a spin-up", "",
           "Setup: untimed runs (`flexible_problems.flexible_holders`): the rotating beam at 7 N m over 3 s, and "
           "the 10-element beam of Kane, Ryan & Banerjee (J. Guidance 10, 1987: L = 10 m, spun up to 6 rad/s over "
           "15 s by a prescribed angle, `bondflow_beam.examples.spin_up`) over 20 s. Its accuracy: the mean tip "
           "stretch after 15 s against the closed form rho A Omega^2 L^3 / (3 EA) = 0.514 mm. \"At the end\": "
           "the beam's free vibration from 2 s, the spin-up at 6 rad/s from 15 s.", "",
           "| model | rtol, atol | steps | at the end: median step [ms], held by | spin-up: steps a revolution, stretch error |",
           "|---|---|---|---|---|"]
    for r in h["runs"]:
        ph = r["phases"][-1]
        spin = (f"{r['steps_per_rev']:,.0f}, {abs(r['stretch_error']):.1e}" if "stretch_error" in r else "-")
        out.append(f"| {r['case']} | {_tol(r['rtol'])}, {r['atol']} | {r['steps']:,} | {ph['h_median'] * 1e3:.2g}, "
                   f"{_held_by(ph, 1)} | {spin} |")
    spins = [r for r in h["runs"] if "stretch_error" in r]
    beam = next(r for r in h["runs"] if "stretch_error" not in r)
    tight = [r for r in spins if r["atol"] == "1e-8"]
    late = tight[0]["phases"][-1]
    out += ["", "- **With its test's atol** the spin-up at full speed follows the tip's circular motion at order 2.",
            f"- **With atol 1e-8 on every unknown** the step at full speed is held by `{late['limiting'][0][0]}`, the "
            "rotation rate of the tip's cross-section. That is the free end's local bending mode, about 2,200 rad/s "
            "for elements 1 m long, left in the estimate by one pass of the filter. Five passes take "
            f"{tight[-1]['steps'] / tight[0]['steps']:.0%} of the steps for the same stretch.",
            f"- **The 7 N m beam** spreads its steps over its node velocities (`{beam['limiting'][0][0]}` holds the "
            f"most, {beam['limiting'][0][1]:.0%}).", ""]
    return out


def _tol(x: float) -> str:
    """A tolerance as 1e-6 (not 1e-06)."""
    k = round(math.log10(x))
    return f"1e{k}" if math.isclose(x, 10.0 ** k) else f"{x:g}"


def scaling_section(scal: dict[str, Any], plots: bool = True) -> list[str]:
    img = IMG / "scaling_rc_ladder.png"
    if plots:
        plot_scaling(scal, img)
    from .scaling import CASADI_MAX, SCENE_MAX  # noqa: PLC0415

    m = scal.get("machine", {})
    procs = [r for by_n in scal["runs"].values() for rs in by_n.values() for r in rs]
    loads = [x for r in procs for x in (r.get("load1_start"), r.get("load1_end")) if x is not None]
    rounds: dict[int, list[int]] = {}
    for n, r in scal["rounds"].items():
        rounds.setdefault(r, []).append(int(n))
    rounds_txt = "; ".join(f"{min(ns):,}" + (f" to {max(ns):,}" if len(ns) > 1 else "") + f": {r}"
                           for r, ns in rounds.items())
    g = scal["summary"]["growth"]
    out = ["## Scaling: the RC ladder to 100,000 cells", "",
           "A 1 V, 0.05 Hz sine source drives N cells of a 1 Ohm resistor and a 1 F capacitor, t in [0, 10] s, "
           f"rtol {_tol(scal['rtol'])}, atol {_tol(scal['atol'])}. The **floor** (the targets' denominator): the "
           "ladder written by hand as N capacitor voltages, scipy's BDF with its sparse Jacobian; beside it the same "
           f"ODE in CasADi IDAS (build and solve, to {CASADI_MAX:,} cells). bondflow: the **Python API**, "
           "`rc_ladder_model(N).compile()` (the default `eliminate=\"auto\"`: N + 1 unknowns), `simulate`, "
           "capacitor 1's voltage read by name; the same with `eliminate=False` (5N + 1 unknowns); the same model as "
           f"a **flat scene** (a line per component and bond), `bondflow.scenes.load(path).run()`, to {SCENE_MAX:,} "
           "cells. A total runs from the first line to the answer.", "",
           f"Setup: each measurement a new interpreter (one BLAS thread): a warm-up run at N = {scal['warm_up']}, "
           "then one timed run at N and the growth of its peak RSS; the series alternate in rotated order, every "
           f"round through every N; rounds {rounds_txt}. A time is the median of its rounds, a ratio the median of "
           f"its rounds' ratios (range in brackets). Load {min(loads):.1f}-{max(loads):.1f} (median "
           f"{statistics.median(loads):.1f}), {scal['started']} to {scal['finished'][-5:]} UTC; {m.get('cpu', '?')}, "
           f"{m.get('cpus')} cores; cold first compile (N = 10, kernels derived): {_fmt(scal.get('cold_compile'))} s.",
           "",
           f"![RC ladder scaling: time and memory](img/{img.name})", "",
           "| N | floor [s] | Python API / floor | eliminate=False / floor | CasADi / floor | scene / Python API "
           "| RSS growth [MiB]: floor, Python API, scene | RSS Python API / floor (floor's >= 5 MiB) |",
           "|---|---|---|---|---|---|---|---|"]

    def cell(name: str, n: int, spread: bool = False) -> str:
        x, lo_hi = _ladder_ratio(scal, name, n)
        return "-" if x is None else f"{x:.2f}" + (lo_hi if spread else "")

    for n in scal["sizes"]:
        f, p, sc = _ladder(scal, "floor", n), _ladder(scal, "python", n), _ladder(scal, "scene", n)
        rss = ", ".join("-" if d.get("rss_growth") is None else f"{d['rss_growth']:.0f}" for d in (f, p, sc))
        rss_ratio = cell("RSS python/floor", n, True) if (f.get("rss_growth") or 0) >= 5 else "-"
        big = n >= 10_000  # (the ranges where the targets are)
        out.append(f"| {n:,} | {_fmt(f.get('total'))} | {cell('python/floor', n, big)} | {cell('full/floor', n)} | "
                   f"{cell('casadi/floor', n)} | {cell('scene/python', n, big)} | {rss} | {rss_ratio} |")
    fits = [(k, g[k]["fit_from_1000"], g[k]["sizes"]) for k in ("floor", "python", "full", "scene", "casadi")
            if g.get(k, {}).get("fit_from_1000") is not None]
    names = {"floor": "floor", "python": "Python API", "full": "eliminate=False", "scene": "flat scene",
             "casadi": "CasADi"}
    out += ["",
            "- **Growth with N**: the total grows as N^k, k fitted from 1,000 cells on: " + ", ".join(
                f"{names[k]} {x:.2f}" + (f" (to {ns[-1]:,})" if ns[-1] != scal["sizes"][-1] else "")
                for k, x, ns in fits) + "; from 10,000 to 100,000 cells: " + ", ".join(
                f"{names[k]} {g[k]['from_10000']:.2f}" for k in ("floor", "python", "full")
                if g.get(k, {}).get("from_10000") is not None) + "."]
    for n in (10_000, 100_000):
        p, f, sc = _ladder(scal, "python", n), _ladder(scal, "floor", n), _ladder(scal, "scene", n)
        if p.get("total"):
            out.append(f"- **{n:,} cells**: Python API build {p['build']:.3f} s, compile {p['compile']:.3f} s, "
                       f"solve {p['solve']:.3f} s ({p['steps']:.0f} steps; the floor {f['total']:.3f} s, "
                       f"{f['steps']:.0f} steps)"
                       + (f"; flat scene read {sc['read']:.3f} s"
                          + (f" (tomllib's parse alone {sc['parse']:.3f} s)" if sc.get("parse") else "")
                          + f", construct {sc['build']:.3f} s, compile "
                          f"{sc['compile']:.3f} s, solve {sc['solve']:.3f} s" if sc.get("total") else "") + ".")
    bgt = [p for p in scal.get("bondgraphtools", []) if p.get("total") is not None]
    if bgt:
        out += ["- BondGraphTools 0.4.6 deriving the equations only (its `simulate` needs scikits.odes, which does "
                "not build): " + ", ".join(f"N = {p['N']}: {p['total']:.3g} s" for p in bgt)
                + next((f"; N = {p['N']}: {p['note']}" for p in scal["bondgraphtools"] if p.get("total") is None), "")
                + "."]
    if scal.get("published"):
        out += ["- Dotted: published totals (other machines) of " + ", ".join(scal["published"]) + "."]
    return out + [""]


def scenes_section(data: dict[str, Any]) -> list[str]:
    from .example_scenes import section  # noqa: PLC0415

    m = data.get("machine", {})
    loads = [r["load1"] for r in data["rows"] if r.get("load1") is not None]
    out = ["## The bundled example scenes", "",
           "Every scene of examples/ and plugins/*/examples/, solved with its own settings: the solve time, the "
           "time a step, and what the generated float code of small models buys (\"generated / grouped\": the "
           "same model with that code switched off, each component type's kernel called by group; \"same run\": "
           "the same steps and bits)"
           + (f"; \"now / before\": this code against {data['label']}, a new interpreter per run" if data.get("label")
              else "") + ".", "",
           f"Setup: per scene the ways alternate in fresh processes, {data.get('rounds', '?')} rounds, each process "
           "the best of 3-15 solves after a warm-up; load "
           + (f"{min(loads):.1f}-{max(loads):.1f}" if loads else "?")
           + (f"; {m.get('cpu', '?')}, Python {m.get('python')}, numpy {m.get('numpy')}." if m else "."), ""]
    return out + section(data) + [""]


def paper_section(data: Any) -> list[str]:
    rows = data["rows"] if isinstance(data, dict) else data
    intro = ("The rigid and flexible four-bar over a crank revolution (11 s) and the rotating beam over its 2 s torque "
             "pulse and 1 s of free vibration, at rtol 1e-4, 1e-6, 1e-8 (atol = rtol / 100), by "
             "`benchmarks/paper_examples.py` (accuracy measures in its docstring and in "
             "[paper-examples.md](paper-examples.md)). One solve each in one process: the times are indicative.")
    if isinstance(data, dict):
        intro += f" Load {data.get('load_start', ['?'])[0]:.1f} at the start."
    out = ["## The source paper's examples over their whole runs", "", intro, "",
           "| example | rtol | solve [s] | steps | failed steps | accuracy |", "|---|---|---|---|---|---|"]
    out += [f"| {r['example']} | {r['rtol']:g} | {r['solve']:.2f} | {r['steps']:,} | {r['failed']:,} | "
            f"{_short_accuracy(r['accuracy'])} |" for r in rows]
    return out + [""]


def _short_accuracy(text: str) -> str:
    """A paper example's accuracy without what every row of its example repeats (the beam's largest tip
    deflection, the four-bar's revolutions)."""
    import re  # noqa: PLC0415

    return re.sub(r" \(max tip deflection [^)]*\)|; [0-9.]+ rev\b", "", text)


def workprecision_md(wp: dict[str, Any], flex: dict[str, Any] | None) -> str:
    """benchmarks/reports/workprecision.md: every run's row."""
    from .flexible_problems import SPECS  # noqa: PLC0415
    from .workprecision import PROBLEMS  # noqa: PLC0415

    lines = ["# Every run of the work-precision sweeps", "",
             "Generated by `python -m benchmarks` with docs/benchmarks.md (which explains the columns). time: the "
             "median over the rounds of each fresh process's best; \"rounds\": the rounds run; \"solves\": timed "
             "solves a process after its warm-up (0: the warm-up was the measurement).", ""]
    head = ["rtol", "steps", "failed", "nre", "nje", "nlu", "scd", "mescd", "time [s]", "rounds", "solves", "result"]
    for data, titles in ((wp, {k: v.title for k, v in PROBLEMS.items()}),
                         (flex, {k: v.title for k, v in SPECS.items()})):
        if not data:
            continue
        rows = data["rows"]
        for pk in dict.fromkeys(r["problem"] for r in rows):
            lines += [f"## {titles.get(pk, pk)}", ""]
            for sk in _solvers_of(rows, pk):
                rs = [r for r in rows if r["problem"] == pk and r["solver"] == sk]
                lines += [f"### {rs[0]['label']}", "", "| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
                for r in rs:
                    if r["status"] == "not run":
                        lines.append(f"| {r['rtol']:.1e} | " + " | ".join(["-"] * 10) + f" | {r['message']} |")
                        continue
                    cells = [f"{r['rtol']:.1e}"] + [_fmt(r.get(c)) for c in ("steps", "failed_steps", "nre", "nje",
                                                                            "nlu", "scd", "mescd", "wall")]
                    cells += [str(len(r.get("walls", []))), str(r.get("repeats", "-")),
                              "ok" if r["status"] == "ok" else f"FAILED: {r['message'][:140]}"]
                    lines.append("| " + " | ".join(cells) + " |")
                lines.append("")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------
def build(plots: bool = True) -> tuple[str, str | None]:
    """The report's text and the every-run page's, from the saved records (the diagrams written
    into docs/img/ unless ``plots`` is False)."""
    from .workprecision import PROBLEMS  # noqa: PLC0415

    wp, spawn, flex = _load("workprecision.json"), _load("workprecision_spawn.json"), _load(
        "workprecision_flexible.json")
    scal, scenes, paper = _load("scaling.json"), _load("example_scenes.json"), _load("paper_examples.json")
    modes, core, fourbar = _load("modes.json"), _load("solver_core.json"), _load("flexible_fourbar_12s.json")
    if scal and scal.get("runs"):
        from .scaling import summarise  # noqa: PLC0415

        scal["summary"] = summarise(scal)  # (the figures of the runs as the code reads them now)
    lines = ["# Benchmarks: what accuracy costs in time", "",
             "bondflow's BDF solver against SUNDIALS IDA (through scikit-sundae), CasADi's IDAS and scipy on "
             "published test problems, the cost of large and flexible models, and the solver on a busy "
             "machine. Generated by `python -m benchmarks` (`--all` runs every benchmark it reads, "
             "`--report-only` rebuilds it from the records in benchmarks/reports/): do not edit by hand.", ""]
    lines += glance(wp, scal, core, fourbar) + how_to_read(wp, spawn)
    if wp:
        lines += ["## Work-precision on the reference problems", "",
                  "Published DAE test problems with reference solutions (`bondflow_testset`): Robertson, the "
                  "index-2 pendulum and the transistor amplifier are the three with targets; the slider crank and "
                  "the car axis come from the IVP Test Set, the RC ladder is the scaling problem at N = 1,000.", ""]
        for pk in [p for p in PROBLEMS if any(r["problem"] == p for r in wp["rows"])]:
            lines += problem_section(wp["rows"], pk, plots, wp.get("machine"))
    if flex and flex.get("rows"):
        lines += flexible_section(flex, plots)
    if fourbar:
        lines += fourbar_section(fourbar)
    holders = _load("flexible_holders.json")
    if holders:
        lines += holders_section(holders)
    if scal and scal.get("summary"):
        lines += scaling_section(scal, plots)
    if scenes:
        lines += scenes_section(scenes)
    if paper:
        lines += paper_section(paper)
    if modes:
        from .modes import section as modes_section  # noqa: PLC0415

        lines += ["## Modes of large and flexible models", ""] + modes_section(modes)
    if core and (core.get("busy") or core.get("against")):
        from .solver_core import section as core_section  # noqa: PLC0415

        lines += ["## The solver core on a busy machine, and against its earlier code", "",
                  f"Robertson, the pendulum and the transistor, bondflow alone ({core.get('machine', {}).get('cpu', '?')}; "
                  f"load {core['load'][0]:.1f} at the start; every tolerance's row: benchmarks/reports/solver_core.md).", ""]
        lines += core_section(core, details=False)
    text = "\n".join(lines).rstrip() + "\n"
    return text, (workprecision_md(wp, flex) if wp else None)


def write(path: Path = DOCS / "benchmarks.md", plots: bool = True) -> Path:
    """Write the report, its diagrams and the every-run page from the saved records."""
    text, runs = build(plots)
    path.write_text(text)
    if runs is not None:
        (REPORTS / "workprecision.md").write_text(runs)
    return path
