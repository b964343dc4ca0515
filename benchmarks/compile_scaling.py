"""Build and compile time, peak memory, and total time (build + compile + solve) of the RC ladder, in-process.

The fresh-process figures against the floor, to 100,000 cells and with RSS, are benchmarks/scaling.py's.

The RC ladder of the reference problems (:class:`bondflow_testset.RCLadder`), built from elementary components
(:func:`bondflow_testset.rc_ladder_bond_graph.rc_ladder_model`), at
N = 10, 100, 1,000, 10,000. Times are medians of repeated runs in one process
("warm": the component kernels are derived once per process and cached; the
first, "cold" compile, which derives them, is reported apart). Peak memory is
tracemalloc's peak during one build + compile. The floor is the same ladder
written by hand as N capacitor voltages (bondflow_testset.RCLadder) solved
by scipy's BDF with its sparse Jacobian, rtol 1e-6.

Run: ``python benchmarks/compile_scaling.py`` (writes benchmarks/reports/compile_scaling.md).
"""

from __future__ import annotations

import gc
import os
import platform
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from bondflow.compile import kernels
from bondflow.solver import solve
from bondflow_testset import RCLadder
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

SIZES = (10, 100, 1000, 10000)
REPEATS = {10: 7, 100: 7, 1000: 5, 10000: 3}
RTOL, ATOL = 1e-6, 1e-8


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def floor_time(N: int) -> float:
    prob = RCLadder(N)
    ode = prob.ode_form()
    def run():
        sol = solve_ivp(ode.fun, (0.0, 10.0), ode.z0, method="BDF", jac=ode.jac, rtol=RTOL, atol=ATOL)
        assert sol.success
    times = []
    for _ in range(3):
        gc.collect()  # as before each bondflow run
        times.append(timed(lambda: (RCLadder(N).ode_form(), run()))[0])
    return statistics.median(times)


def _solve_and_read(dae):
    """Solve, and read capacitor 1's voltage by name (the floor's answer is an array at hand)."""
    res = solve(dae, 10.0, rtol=RTOL, atol=ATOL)
    res["c1.port.e"]
    return res


def measure(N: int, eliminate: bool | str, fl: float) -> tuple:
    b, c, s, steps = [], [], [], 0
    for _ in range(REPEATS[N]):
        gc.collect()
        tb, model = timed(lambda: rc_ladder_model(N))
        tc, dae = timed(lambda model=model: model.compile(eliminate=eliminate))
        ts, res = timed(lambda dae=dae: _solve_and_read(dae))
        assert res.status == "success", res.message
        b.append(tb), c.append(tc), s.append(ts)
        steps = res.stats["steps"]
    tracemalloc.start()
    rc_ladder_model(N).compile(eliminate=eliminate)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    row = (N, dae.n, statistics.median(b), statistics.median(c), peak / 2**20, statistics.median(s), steps, fl)
    print(("auto" if eliminate else "full"), row, flush=True)
    return row


def main() -> None:
    load0 = os.getloadavg()[0]
    kernels._CACHE.clear()
    os.environ["BONDFLOW_CACHE_DIR"] = "off"  # cold: derived, not read from the disk cache
    cold, _ = timed(lambda: rc_ladder_model(10).compile())
    rows: dict[bool | str, list] = {False: [], "auto": []}
    for N in SIZES:
        fl = floor_time(N)
        for eliminate in (False, "auto"):
            rows[eliminate].append(measure(N, eliminate, fl))
    lines = [
        "# RC ladder: build, compile, memory and total time",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}, "
        f"numpy {np.__version__}; {time.strftime('%Y-%m-%d %H:%M')} UTC. Script: benchmarks/compile_scaling.py.",
        f"Load average (1 min) at the start {load0:.1f}, at the end {os.getloadavg()[0]:.1f} (a shared machine: "
        f"times are medians of the runs stated in the script).",
        "",
        f"Cold compile of N = 10 (derives the R, C, MSE and Sine kernels once per process): {cold:.3f} s.",
        "Targets: compile N = 1,000 under 0.2 s and N = 10,000 under 2 s, growing linearly; "
        "total at N = 10,000 within 5x the floor.",
        "",
    ]
    head = ["| N | unknowns | build model [s] | compile [s] | peak memory [MiB] | solve rtol 1e-6, read c1.port.e [s] | steps "
            "| total [s] | floor: scipy BDF, hand-written ODE [s] | total / floor |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for eliminate, title, note in (
            (False, "## `model.compile(eliminate=False)`: alias elimination only",
             "Every port variable that alias elimination cannot remove stays (5N + 1 unknowns against the "
             "floor's N): efforts and flows of R and C are algebraic unknowns of the sparse Newton system. "
             "This was the default before the compiler chose elimination."),
            ("auto", "## `model.compile()` (the default, `eliminate=\"auto\"`): explicit algebraic elimination where it pays",
             "Above 150 unknowns the variables that one linear equation defines explicitly (each resistor's effort "
             "and flow, each capacitor's effort and flow, the junction balances) are substituted out "
             "(core/bondflow/compile/eliminate.py, choose_elimination): N + 1 unknowns (the N charges and the sine "
             "source's output); at most 150 unknowns (N <= 29) every unknown stays. Compile includes the "
             "elimination; the eliminated variables stay readable by name (`Results[name]`, `dae.value(name, y)`).")):
        lines += [title, "", note, "", *head]
        for N, n, tb, tc, mem, ts, steps, fl in rows[eliminate]:
            tot = tb + tc + ts
            lines.append(f"| {N} | {n} | {tb:.4f} | {tc:.4f} | {mem:.1f} | {ts:.4f} | {steps} | {tot:.3f} "
                         f"| {fl:.4f} | {tot / fl:.1f} |")
        lines.append("")
    out = Path(__file__).parent / "reports" / "compile_scaling.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main()
