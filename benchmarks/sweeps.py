"""Sweeps on all cores, on Dask, and batched: the figures of docs/sweeps.md.

Three measurements, on this machine (2 cores):

A. **Executors on a large model.** 200 members of the 1 N m rotating beam (examples/rotating_beam, 305
   unknowns, t_end 0.5 s), the torque amplitude ``drive.T0`` from 0.5 to 1.5 N m, the summary output the
   peak tip deflection: ``serial``, then ``processes`` (2 workers), then ``dask`` on a LocalCluster of 2
   single-threaded workers, the same members back to back. The times are of ``scene.sweep`` (the
   scene compiled before), worker start-up and the model's transfer included; dask once with the
   LocalCluster started inside the sweep (``--executor dask`` without a scheduler) and once on one
   already running (a cluster a user has).
B. **Batched small models.** 1,000 members of the DC motor (examples/dc_motor.toml, 11 unknowns, t_end
   10 s, 1001 output times, rtol 1e-6, atol 1e-8): ``Ra.R`` normal 5 %, ``J.I`` uniform +- 20 %, Latin
   hypercube, seed 1. Per member: the batched sweep in this process (``executor="serial", batch="on"``,
   the sweep's own bookkeeping included), separate in-process runs of bondflow (compiled once; per
   member ``set_param`` and ``solve``), and separate runs of SUNDIALS IDA (scikit-sundae) on the same
   equations (the compiled model's residual on floats, its dense iteration matrix, the same
   tolerances; consistent initial values from bondflow, inside the timing). Accuracy: the speed
   ``J.port.f`` at the 1001 output times against a reference (bondflow at rtol 1e-11, atol 1e-14) for
   100 of the members, as the largest error relative to the largest speed.
C. **Overhead per member.** 2,000 members that do (almost) nothing (a source on a resistor, no state,
   2 output times; ~0.1 ms of solver work), one at a time (no batching), through each executor.

Run ``python -m benchmarks.sweeps`` (about 3 minutes; ``--quick`` for a smaller check) when the machine is
quiet: it records the load average before and after. Writes benchmarks/reports/sweeps.json, the figure
docs/img/sweeps.png and docs/sweeps.md; ``--report-only`` rewrites the report from the JSON.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:  # run from a checkout without installing the core
    import bondflow  # noqa: F401
except ImportError:  # pragma: no cover
    sys.path.insert(0, str(ROOT / "core"))

REPORT_JSON = ROOT / "benchmarks" / "reports" / "sweeps.json"
REPORT_MD = ROOT / "docs" / "sweeps.md"
FIGURE = ROOT / "docs" / "img" / "sweeps.png"
BEAM = ROOT / "examples" / "rotating_beam" / "rotating_beam.toml"
MOTOR = ROOT / "examples" / "dc_motor.toml"
TRIVIAL = """
[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
r = { type = "R", R = "1 ohm" }
[connections]
bonds = ["src.port -> r.port"]
[simulation]
t_end = "1 ms"
points = 2
[outputs]
record = ["r.port.f"]
"""
TARGETS = {"processes": 1.7, "dask": 1.5, "batch_vs_bondflow": 5.0, "batch_vs_ida": 5.0}



class _QuietWorkers:
    """dask's configuration for the clusters made here: bondflow's settings for sweep workers
    (``bondflow.sweeps.executors.DASK_WORKER_CONFIG``)."""

    def __enter__(self):
        import dask

        from bondflow.sweeps.executors import DASK_WORKER_CONFIG

        self._cm = dask.config.set(DASK_WORKER_CONFIG)
        return self._cm.__enter__()

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


QUIET_WORKERS = _QuietWorkers()

def load() -> list[float]:
    return list(os.getloadavg())


#: per timed run: the CPU seconds this process and its children used, and those the whole machine used
USAGE: list[dict[str, float]] = []


def _machine_cpu() -> tuple[float, float]:
    """(busy, total) CPU seconds of the whole machine since boot, from /proc/stat (0, 0 elsewhere)."""
    try:
        with open("/proc/stat") as f:
            v = [float(x) for x in f.readline().split()[1:]]
    except OSError:
        return 0.0, 0.0
    hz = os.sysconf("SC_CLK_TCK")
    idle = v[3] + (v[4] if len(v) > 4 else 0.0)
    return (sum(v) - idle) / hz, sum(v) / hz


def _our_cpu() -> float:
    """CPU seconds [s] of this process, its finished children and its live descendants (the workers of a
    LocalCluster started here, which os.times counts only once they have ended)."""
    total = sum(os.times()[:4])
    try:
        import psutil  # (a dependency of dask.distributed)
    except ImportError:
        return total
    for p in psutil.Process().children(recursive=True):
        try:
            c = p.cpu_times()
            total += c.user + c.system
        except psutil.Error:
            pass
    return total


def timed(fn: Any) -> tuple[float, Any]:
    """Wall time [s] of fn(), and its result; appends to USAGE how much CPU went to us and to the others."""
    gc.collect()
    c0, m0 = _our_cpu(), _machine_cpu()
    t = time.perf_counter()
    out = fn()
    wall = time.perf_counter() - t
    c1, m1 = _our_cpu(), _machine_cpu()
    ours = c1 - c0
    USAGE.append({"wall_s": wall, "ours_cpu_s": ours, "machine_busy_s": m1[0] - m0[0],
                  "machine_total_s": m1[1] - m0[1]})
    return wall, out


def others_share() -> float:
    """The last timed run's share of the machine's CPU that went to other processes (0 .. 1)."""
    u = USAGE[-1]
    return max(0.0, u["machine_busy_s"] - u["ours_cpu_s"]) / u["machine_total_s"] if u["machine_total_s"] else 0.0


# ----- A ---------------------------------------------------------------------------------------------------
def executors_on_the_beam(members: int, out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Without ``out``: serial and processes; with the first call's ``out``: the dask runs (last of the whole
    benchmark: a closed Dask client leaves threads behind, and a process with threads starts its worker
    processes by forkserver, not fork: ~1.5 s more)."""
    import bondflow.scenes as scenes

    scene = scenes.load(BEAM)
    scene.compile()
    vary = {"drive.T0": f"0.5 .. 1.5, {members}"}
    kw = dict(t_end=0.5, summary={"peak_tip": "peak(tip_deflection)"}, plot=False)
    if out is None:
        out = {"members": members}
        cpu = time.process_time()
        t, serial = timed(lambda: scene.sweep(vary, executor="serial", **kw))
        out["serial_s"] = t
        # the share of a core the serial run got: below 1 when other processes ran on the machine too
        out["serial_cpu_share"] = (time.process_time() - cpu) / t
        out["others_during_serial"] = others_share()
        t, procs = timed(lambda: scene.sweep(vary, executor="processes", workers=2, **kw))
        out["processes_s"] = t
        out["others_during_processes"] = others_share()
        out["_serial"], out["_procs"] = serial["peak_tip"].tolist(), procs["peak_tip"].tolist()
        out["steps_median"] = float(np.median(serial.steps))
        out["serial_per_member_s"] = out["serial_s"] / members
        out["ok"] = {name: r.counts for name, r in (("serial", serial), ("processes", procs))}
        return out
    t, dask1 = timed(lambda: scene.sweep(vary, executor="dask", workers=2, **kw))
    out["dask_with_start_s"] = t
    out["others_during_dask"] = others_share()
    import distributed

    t0 = time.perf_counter()
    with QUIET_WORKERS:
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    out["local_cluster_start_s"] = time.perf_counter() - t0
    try:
        t, dask2 = timed(lambda: scene.sweep(vary, executor="dask", client=client, **kw))
        out["others_during_dask_running"] = others_share()
    finally:
        client.close()
        cluster.close()
    out["dask_running_s"] = t
    ref = np.array(out.pop("_serial"))
    out["max_rel_diff"] = {name: float(np.max(np.abs(np.asarray(r) - ref) / np.abs(ref)))
                           for name, r in (("processes", out.pop("_procs")), ("dask", dask1["peak_tip"]),
                                           ("dask_running", dask2["peak_tip"]))}
    out["ok"]["dask"] = dask1.counts
    return out


# ----- B ---------------------------------------------------------------------------------------------------
def batched_motor(members: int, accuracy_members: int) -> dict[str, Any]:
    import bondflow.scenes as scenes
    from bondflow.solver import solve
    from bondflow.solver.initial import consistent_values
    from bondflow.solver.linear import DenseIterationMatrix

    scene = scenes.load(MOTOR)
    dae = scene.compile()
    st = scene.settings()
    kw = dict(st)
    t_end = kw.pop("t_end")
    t_eval = kw["t_eval"]
    vary = {"Ra.R": "normal 5 %", "J.I": "uniform 20 %"}
    opts = dict(samples=members, sampling="lhs", seed=1, executor="serial", series=True,
                summary={"w_end": "final(J.port.f)"}, plot=False)
    out: dict[str, Any] = {"members": members}
    scene.sweep(vary, **{**opts, "samples": 16}, batch="on")  # (warm: the stacked kernels' first calls)
    t, batched = timed(lambda: scene.sweep(vary, batch="on", **opts))
    out["batch_s"] = t
    out["batch_steps"] = int(batched.steps[0])
    R, J = batched["Ra.R"], batched["J.I"]
    w_col = batched.names.index("J.port.f")
    nominal = (dae.param("Ra.R"), dae.param("J.I"))
    w = dae.lookup("J.port.f")[0]

    def set_member(m: int) -> None:
        dae.set_param("Ra.R", float(R[m]))
        dae.set_param("J.I", float(J[m]))

    solve(dae, t_end, **kw)  # (warm: the specialised stepper's module)

    def separate() -> tuple[list[np.ndarray], list[int]]:
        ws, steps = [], []
        for m in range(members):
            set_member(m)
            r = solve(dae, t_end, **kw)
            ws.append(r.y[:, w])
            steps.append(r.stats["steps"])
        return ws, steps

    t, (sep_w, sep_steps) = timed(separate)
    out["separate_s"] = t
    out["separate_steps_median"] = float(np.median(sep_steps))
    ida = _ida_runs(dae, set_member, members, t_end, t_eval, kw["rtol"], kw["atol"], w, consistent_values,
                    DenseIterationMatrix)
    out.update({k: v for k, v in ida.items() if k != "w"})
    # accuracy against a reference for the first members
    errs: dict[str, list[float]] = {"batch": [], "separate": [], "ida": []}
    for m in range(accuracy_members):
        set_member(m)
        ref = solve(dae, t_end, rtol=1e-11, atol=1e-14, t_eval=t_eval).y[:, w]
        scale = np.max(np.abs(ref))
        errs["batch"].append(float(np.max(np.abs(batched.series(m)[1][:, w_col] - ref)) / scale))
        errs["separate"].append(float(np.max(np.abs(sep_w[m] - ref)) / scale))
        if ida["w"][m] is not None:
            errs["ida"].append(float(np.max(np.abs(ida["w"][m] - ref)) / scale))
    out["error_median"] = {k: float(np.median(v)) for k, v in errs.items() if v}
    out["error_max"] = {k: float(np.max(v)) for k, v in errs.items() if v}
    out["accuracy_members"] = accuracy_members
    dae.set_param("Ra.R", nominal[0])
    dae.set_param("J.I", nominal[1])
    return out


def _ida_runs(dae: Any, set_member: Any, members: int, t_end: float, t_eval: np.ndarray, rtol: float, atol: float,
              w: int, consistent_values: Any, DenseIterationMatrix: Any) -> dict[str, Any]:
    """Separate runs of SUNDIALS IDA (scikit-sundae) on the compiled model's equations."""
    try:
        import sksundae
    except ImportError:
        return {"ida_s": None, "w": [None] * members, "ida_note": "scikit-sundae is not installed"}
    import warnings

    from bondflow.dae import DIFFERENTIAL, fast_paths

    n = dae.n
    alg = [int(i) for i in np.flatnonzero(dae.kinds != DIFFERENTIAL)]
    on_floats = fast_paths(dae).residual_floats
    dense = DenseIterationMatrix(dae)

    def resfn(t, y, yp, res):  # noqa: ANN001
        res[:] = on_floats(float(t), y.tolist(), yp.tolist())

    def jacfn(t, y, yp, res, cj, JJ):  # noqa: ANN001
        JJ[:, :] = dense(t, y, yp, cj)

    rt, at = np.full(n, rtol), np.full(n, atol)
    ws: list[Any] = []
    steps = []
    failed = 0

    def runs() -> None:
        nonlocal failed
        for m in range(members):
            set_member(m)
            y0, yp0, _ = consistent_values(dae, 0.0, dae.y0, dae.yp0, rt, at)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                solver = sksundae.ida.IDA(resfn, rtol=rtol, atol=atol, algebraic_idx=alg, linsolver="dense",
                                          jacfn=jacfn, max_num_steps=500_000)
                r = solver.solve(t_eval, y0, yp0)
            if not r.success:
                failed += 1
                ws.append(None)
                continue
            ws.append(np.asarray(r.y)[:, w])
            steps.append(int(getattr(r, "nsteps", 0) or 0))

    t, _ = timed(runs)
    return {"ida_s": t, "w": ws, "ida_failed": failed, "ida_version": getattr(sksundae, "__version__", "?")}


# ----- C ---------------------------------------------------------------------------------------------------
def overhead(members: int, out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Without ``out``: all but dask; with it, the dask run (as :func:`executors_on_the_beam` says why)."""
    import bondflow.scenes as scenes
    from bondflow.solver import solve

    scene = scenes.loads(TRIVIAL, file="trivial.toml")
    dae = scene.compile()
    vary = {"r.R": f"1 ohm .. 2 ohm, {members}"}
    kw2 = dict(batch="off", plot=False, summary=["final(r.port.f)"])
    if out is not None:
        import distributed

        with QUIET_WORKERS:
            cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                               dashboard_address=None)
        client = distributed.Client(cluster)
        try:
            scene.sweep({"r.R": "1 ohm .. 2 ohm, 4"}, executor="dask", client=client, **kw2)  # (workers warm)
            t, _ = timed(lambda: scene.sweep(vary, executor="dask", client=client, **kw2))
            out["dask_per_member_s"] = t / members
        finally:
            client.close()
            cluster.close()
        return out
    st = scene.settings()
    kw = dict(st)
    t_end = kw.pop("t_end")
    solve(dae, t_end, **kw)
    t, _ = timed(lambda: [solve(dae, t_end, **kw) for _ in range(200)])
    out = {"members": members, "solve_alone_s": t / 200}
    for name, extra in (("serial", {}), ("processes", {"workers": 2})):
        t, _ = timed(lambda name=name, extra=extra: scene.sweep(vary, executor=name, **kw2, **extra))
        out[f"{name}_per_member_s"] = t / members

    import tempfile

    with tempfile.TemporaryDirectory() as d:
        t, _ = timed(lambda: scene.sweep(vary, executor="serial", out=Path(d) / "o", **kw2))
        out["serial_with_outputs_per_member_s"] = t / members
    t, _ = timed(lambda: scene.sweep(vary, executor="serial", batch="on", plot=False,
                                     summary=["final(r.port.f)"]))
    out["batched_per_member_s"] = t / members
    return out


# ----- the report ----------------------------------------------------------------------------------------
def figure(rec: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    a = rec["beam"]
    names = ["serial", "processes\n2 workers", "dask, cluster\nstarted in the sweep", "dask, cluster\nrunning"]
    vals = [a["serial_s"], a["processes_s"], a["dask_with_start_s"], a["dask_running_s"]]
    bars = axes[0].bar(names, vals, color=["#888", "#1f77b4", "#ff7f0e", "#ffbb78"])
    for b, v in zip(bars, vals):
        axes[0].text(b.get_x() + b.get_width() / 2, v, f"{v:.1f} s\n{a['serial_s'] / v:.2f}x", ha="center",
                     va="bottom", fontsize=8)
    axes[0].set_ylabel("wall time [s]")
    axes[0].set_title(f"A. {a['members']} rotating-beam members (305 unknowns)", fontsize=10)
    axes[0].tick_params(axis="x", labelsize=8)
    axes[0].set_ylim(0, max(vals) * 1.25)
    b = rec["motor"]
    names = ["batched\n(bondflow)", "separate runs\n(bondflow)", "separate runs\n(IDA)"]
    vals = [b["batch_s"], b["separate_s"], b.get("ida_s") or np.nan]
    per = [v / b["members"] * 1e3 for v in vals]
    bars = axes[1].bar(names, per, color=["#2ca02c", "#888", "#9467bd"])
    for bb, v, e in zip(bars, per, ("batch", "separate", "ida")):
        err = b["error_max"].get(e)
        axes[1].text(bb.get_x() + bb.get_width() / 2, v, f"{v:.2f} ms\nerr {err:.1e}" if err else f"{v:.2f} ms",
                     ha="center", va="bottom", fontsize=8)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("wall time per member [ms]")
    axes[1].set_title(f"B. {b['members']} DC-motor members (11 unknowns)", fontsize=10)
    axes[1].set_ylim(min(per) / 2, max(per) * 4)
    c = rec["overhead"]
    names = ["serial", "processes\n2 workers", "dask\n2 workers", "serial, with\noutputs on disk", "batched"]
    vals = [c["serial_per_member_s"], c["processes_per_member_s"], c["dask_per_member_s"],
            c["serial_with_outputs_per_member_s"], c["batched_per_member_s"]]
    per = [v * 1e3 for v in vals]
    bars = axes[2].bar(names, per, color=["#888", "#1f77b4", "#ff7f0e", "#aaa", "#2ca02c"])
    for bb, v in zip(bars, per):
        axes[2].text(bb.get_x() + bb.get_width() / 2, v, f"{v:.2f} ms", ha="center", va="bottom", fontsize=8)
    axes[2].axhline(c["solve_alone_s"] * 1e3, color="k", lw=0.8, ls="--")
    axes[2].text(4.4, c["solve_alone_s"] * 1e3, "its solve alone", ha="right", va="bottom", fontsize=7)
    axes[2].set_yscale("log")
    axes[2].set_ylabel("wall time per member [ms]")
    axes[2].set_title(f"C. {c['members']} members that do nothing", fontsize=10)
    axes[2].tick_params(axis="x", labelsize=8)
    axes[2].set_ylim(min(per + [c["solve_alone_s"] * 1e3]) / 2, max(per) * 4)
    fig.suptitle(f"bondflow sweeps on {rec['machine']['cores']} cores (load average {rec['load_before'][0]:.2f} "
                 f"before, {rec['load_after'][0]:.2f} after)", fontsize=10)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=100)
    plt.close(fig)


def ratios(rec: dict[str, Any]) -> dict[str, float | None]:
    a, b = rec["beam"], rec["motor"]
    return {"processes": a["serial_s"] / a["processes_s"], "dask": a["serial_s"] / a["dask_with_start_s"],
            "dask_running": a["serial_s"] / a["dask_running_s"],
            "batch_vs_bondflow": b["separate_s"] / b["batch_s"],
            "batch_vs_ida": (b["ida_s"] / b["batch_s"]) if b.get("ida_s") else None}


def report(rec: dict[str, Any]) -> str:
    from bondflow.sweeps.executors import TASK_S

    a, b, c = rec["beam"], rec["motor"], rec["overhead"]
    r = ratios(rec)
    m = rec["machine"]

    def row(what: str, key: str, measured: float | None) -> str:
        target = TARGETS[key if key in TARGETS else "dask"]
        met = "met" if measured is not None and measured >= target else "**not met**"
        shown = f"{measured:.2f}x" if measured is not None else "n/a"
        return f"| {what} | >= {target:g}x | {shown} | {met} |"

    lines = [
        "# Sweeps: executors and batched small models",
        "",
        "Measured by `python -m benchmarks.sweeps` (the script's docstring says exactly what runs); the records "
        "are in `benchmarks/reports/sweeps.json`. How to run sweeps: the user guide, section 10.",
        "",
        "## Setup",
        "",
        f"- Machine: {m['cores']} cores ({m['processor'] or m['machine']}), Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, dask.distributed {m['distributed']}, scikit-sundae {b.get('ida_version', '-')}; "
        f"`OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '')}`.",
        f"- The machine is shared with other engineers' test runs: load average (1, 5, 15 min) "
        f"{', '.join(f'{x:.2f}' for x in rec['load_before'])} before the run and "
        f"{', '.join(f'{x:.2f}' for x in rec['load_after'])} after; run on {rec['date']}, took "
        f"{rec['wall_s']:.0f} s.",
        f"- A: {a['members']} members of `examples/rotating_beam/rotating_beam.toml` (305 unknowns, index 2, sparse "
        f"LU) to t_end 0.5 s, `drive.T0` 0.5 .. 1.5 N m, summary `peak(tip_deflection)`; a member takes "
        f"{a['serial_per_member_s'] * 1e3:.0f} ms ({a['steps_median']:.0f} steps) in this process, which had "
        f"{100 * a.get('serial_cpu_share', float('nan')):.0f} % of a core while it ran serially (the CPU time it "
        f"got over the wall time: the rest went to the other processes on the machine). Times of "
        f"`scene.sweep(...)` with the scene compiled before, worker start-up and the model's transfer included. "
        f"Other processes took {100 * a.get('others_during_serial', float('nan')):.0f} % of the machine's CPU "
        f"during the serial run, {100 * a.get('others_during_processes', float('nan')):.0f} % during the "
        f"processes run, {100 * a.get('others_during_dask', float('nan')):.0f} % and "
        f"{100 * a.get('others_during_dask_running', float('nan')):.0f} % during the dask runs (/proc/stat).",
        f"- B: {b['members']} members of `examples/dc_motor.toml` (11 unknowns) to 10 s at rtol 1e-6, atol 1e-8, "
        f"1001 output times; `Ra.R` normal 5 %, `J.I` uniform +- 20 %, Latin hypercube. Accuracy: the speed at "
        f"the 1001 output times against bondflow at rtol 1e-11 for {b['accuracy_members']} members, the largest "
        f"error relative to the largest speed.",
        f"- C: {c['members']} members of a source on a resistor (no state, 2 output times; its solve alone "
        f"{c['solve_alone_s'] * 1e3:.2f} ms), not batched: the parallel executors make tasks of about "
        f"{TASK_S:g} s of members as they go (the user guide, section 10).",
        "",
        "![Sweep timings](img/sweeps.png)",
        "",
        "## The targets",
        "",
        "| ratio | target | measured | |",
        "| --- | --- | --- | --- |",
        row(f"A: `processes` (2 workers) against `serial`, {a['members']} beam members", "processes",
            r["processes"]),
        row("A: `dask` on a 2-worker LocalCluster (started by the sweep) against `serial`", "dask", r["dask"]),
        row("A: `dask` on a 2-worker LocalCluster already running against `serial`", "dask", r["dask_running"]),
        row("B: batched against separate in-process bondflow runs, per member", "batch_vs_bondflow",
            r["batch_vs_bondflow"]),
        row("B: batched against separate IDA (scikit-sundae) runs, per member", "batch_vs_ida", r["batch_vs_ida"]),
        "",
        "## The numbers",
        "",
        "| | wall time | per member |",
        "| --- | --- | --- |",
        f"| A: serial | {a['serial_s']:.2f} s | {a['serial_s'] / a['members'] * 1e3:.1f} ms |",
        f"| A: processes, 2 workers | {a['processes_s']:.2f} s | {a['processes_s'] / a['members'] * 1e3:.1f} ms |",
        f"| A: dask, LocalCluster started by the sweep | {a['dask_with_start_s']:.2f} s | "
        f"{a['dask_with_start_s'] / a['members'] * 1e3:.1f} ms |",
        f"| A: dask, LocalCluster running (its start: {a['local_cluster_start_s']:.1f} s) | {a['dask_running_s']:.2f} s "
        f"| {a['dask_running_s'] / a['members'] * 1e3:.1f} ms |",
        f"| B: batched ({b['batch_steps']} shared steps) | {b['batch_s']:.2f} s | "
        f"{b['batch_s'] / b['members'] * 1e3:.3f} ms |",
        f"| B: separate bondflow runs (median {b['separate_steps_median']:.0f} steps) | {b['separate_s']:.2f} s | "
        f"{b['separate_s'] / b['members'] * 1e3:.2f} ms |",
        "| B: separate IDA runs | " + (f"{b['ida_s']:.2f} s | {b['ida_s'] / b['members'] * 1e3:.2f} ms |"
                                       if b.get("ida_s") else "not run | |"),
        f"| C: serial | | {c['serial_per_member_s'] * 1e3:.2f} ms |",
        f"| C: processes, 2 workers | | {c['processes_per_member_s'] * 1e3:.2f} ms |",
        f"| C: dask, 2 workers (cluster running) | | {c['dask_per_member_s'] * 1e3:.2f} ms |",
        f"| C: serial, each member's directory written (`--out`) | | "
        f"{c['serial_with_outputs_per_member_s'] * 1e3:.2f} ms |",
        f"| C: batched | | {c['batched_per_member_s'] * 1e3:.3f} ms |",
        "",
        "Accuracy in B (largest error of the speed relative to its largest value; median and worst of "
        f"{b['accuracy_members']} members): "
        + ", ".join(f"{k} {b['error_median'][k]:.1e} / {b['error_max'][k]:.1e}" for k in b["error_median"]) + ".",
        f"The members of A agree across executors to {max(a['max_rel_diff'].values()):.1e} (relative).",
        "",
        "## Reading them",
        "",
    ]
    lines += rec.get("notes", []) or _notes(rec)
    return "\n".join(lines) + "\n"


def _notes(rec: dict[str, Any]) -> list[str]:
    a, b, c = rec["beam"], rec["motor"], rec["overhead"]
    out = [
        f"- **Processes.** Two workers cannot give more than 2x; the rest goes to starting them (forked: "
        f"milliseconds), sending the compiled model once to each and the summary rows back, and to the parent, "
        f"which shares the 2 cores with the workers while it collects results. A worker runs its tasks on a "
        f"thread of their own: on the stack it inherits from the fork, CPython would map and unmap a chunk of "
        f"frame memory at every call of the model's generated residual, a tenth of a beam member's time. At load "
        f"{rec['load_before'][0]:.1f} the other engineers' processes take part of the two cores too, which "
        f"lowers every parallel ratio.",
        f"- **Dask.** A LocalCluster of two worker processes starts in {a['local_cluster_start_s']:.1f} s (a "
        f"scheduler, two nannies, two workers, each importing bondflow): started by the sweep itself that is "
        f"{a['local_cluster_start_s'] / a['serial_s'] * 100:.0f} % of the serial time; on a cluster already "
        f"running it is not paid; the sweep returns while the cluster it started shuts down (0.2-0.3 s, on a "
        f"thread the interpreter waits for before it exits). Each worker imports bondflow and the scene's plugins and unpickles the "
        f"model on its first task (about 0.6 s here), and each task costs the scheduler's round trip, shared by "
        f"the members it holds ({c['dask_per_member_s'] * 1e3:.2f} ms a member in C). Both clusters' workers run "
        f"with bondflow's settings for sweep workers (`bondflow.sweeps.executors.DASK_WORKER_CONFIG`), as those "
        f"of the LocalCluster bondflow starts do: no statistical profiler (sampling every thread's stack each "
        f"10 ms, it takes about a third of a worker's time on pure-Python members) and the event loop's "
        f"periodic checks once a second (4 % of a member's time); on a cluster of your own, set them in the "
        f"workers' dask configuration.",
        f"- **Batched.** {b['members']} members share {b['batch_steps']} steps (a separate run takes "
        f"{b['separate_steps_median']:.0f}: the shared sequence follows whichever member needs the smaller step), "
        f"but each step is a few dozen numpy calls on (1000, 11) arrays and one kernel call per component type, "
        f"instead of a step in Python per member; the accuracy is the separate runs' or better, since every "
        f"member's error is within its own tolerance at every shared step.",
        "- **Overhead.** Serial: setting the member's values, the integrator's set-up, the summary; processes "
        "and dask add the round trip of a task, shared by its members, and run on two cores; writing a member's "
        "directory (its manifest twice, with fsync, "
        "and member.json) adds about a millisecond. Batching removes nearly all of it for models it applies to.",
    ]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--quick", action="store_true", help="fewer members (a check of the script, not the figures)")
    args = ap.parse_args(argv)
    if args.report_only:
        rec = json.loads(REPORT_JSON.read_text())
    else:
        import distributed
        import scipy

        t0 = time.perf_counter()
        rec = {"load_before": load(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
               "machine": {"cores": os.cpu_count(), "processor": platform.processor(), "machine": platform.machine(),
                           "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
                           "distributed": distributed.__version__}}
        q = args.quick
        # (every dask run last: see executors_on_the_beam)
        rec["beam"] = executors_on_the_beam(20 if q else 200)
        rec["motor"] = batched_motor(100 if q else 1000, 20 if q else 100)
        print("B", json.dumps(rec["motor"], indent=1), flush=True)
        rec["overhead"] = overhead(200 if q else 2000)
        executors_on_the_beam(20 if q else 200, rec["beam"])
        print("A", json.dumps(rec["beam"], indent=1), flush=True)
        overhead(200 if q else 2000, rec["overhead"])
        print("C", json.dumps(rec["overhead"], indent=1), flush=True)
        rec["load_after"] = load()
        rec["wall_s"] = time.perf_counter() - t0
        if q:
            print(json.dumps(ratios(rec), indent=1))
            return 0
        REPORT_JSON.parent.mkdir(parents=True, exist_ok=True)
        REPORT_JSON.write_text(json.dumps(rec, indent=1, default=float))
    figure(rec)
    REPORT_MD.write_text(report(rec))
    print(json.dumps(ratios(rec), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
