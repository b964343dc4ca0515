"""The source paper's two examples: build time, solve time, steps and accuracy at rtol 1e-4, 1e-6, 1e-8.

Run: ``PYTHONPATH=core:plugins/joint/src:plugins/beam/src python benchmarks/paper_examples.py``
Writes benchmarks/reports/paper_examples.md (the table) and docs/img/paper_*.png (the plots).

Accuracy measures (each independent of the solver's own error estimate):
- rigid four-bar: max over the run of |theta4 - Freudenstein(theta2)| [rad] (exact kinematics),
  and the energy error max |W - (T - T0)| / W_end;
- rotating beam: |hub angle - reference| and |tip deflection - reference| at t_end, the reference
  being the same model at rtol = 1e-8 (the 1e-8 row itself has only its energy error), and the
  energy error max |W - (T + U)| / W_max;
- flexible four-bar: energy error, loop-closure drift, the distance of joint B from the rtol = 1e-8
  run's at t_end (the 1e-8 row: from the rigid solution's, the flexibility itself).
Build time is the first compile in a fresh process (it includes deriving the kernels) and a rebuild.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in ("core", "plugins/joint/src", "plugins/beam/src", ""):
    sys.path.insert(0, str(ROOT / p))

from bondflow.solver import solve  # noqa: E402
from bondflow_beam.examples import fourbar as fb  # noqa: E402
from bondflow_beam.examples import rotating_beam as rb  # noqa: E402
from bondflow_joint import energy_balance, energy_terms, joint_drift, port_position  # noqa: E402
from bondflow_joint.examples.fourbar import freudenstein  # noqa: E402

RTOLS = (1e-4, 1e-6, 1e-8)
#: when the run started (UTC) and the load averages then, for the records
STARTED = (time.strftime("%Y-%m-%d %H:%M", time.gmtime()), list(os.getloadavg()))
T_BEAM, T_FOURBAR = 3.0, 11.0  # the 2 s torque pulse and 1 s of free vibration; a full crank revolution
MAX_STEPS = 400_000


def timed_build(make):
    t = time.perf_counter()
    make().compile()
    first = time.perf_counter() - t
    t = time.perf_counter()
    model2 = make()
    dae2 = model2.compile()
    return model2, dae2, first, time.perf_counter() - t


def run(dae, t_end, rtol, max_steps=MAX_STEPS, **kw):
    t = time.perf_counter()
    res = solve(dae, t_end, rtol=rtol, atol=rtol * 1e-2, max_steps=max_steps, **kw)
    return res, time.perf_counter() - t


def wrap(a):
    return np.angle(np.exp(1j * a))


def rotating(T0, rows, plots):
    model, dae, first, rebuild = timed_build(lambda: rb.rotating_beam(T0))
    ref = None
    for rtol in sorted(RTOLS):  # the tightest first: it is the reference of the others
        res, ts = run(dae, T_BEAM, rtol)
        W = energy_terms(dae, res)["work"]
        th, d = float(res["hub.theta"][-1]), float(rb.tip_deflection(res)[-1])
        if ref is None:
            ref = (th, d)
            vs = "reference of the rows above"
        else:
            vs = f"hub angle {abs(th - ref[0]):.1e} rad, tip {abs(d - ref[1]):.1e} m"
        rows.append(dict(example=f"rotating beam, T0 = {T0:g} N m", rtol=rtol, build_first=first, build=rebuild,
                         solve=ts, steps=res.stats["steps"], failed=res.stats["failed_steps"], status=res.status,
                         accuracy=f"{vs}; energy {np.abs(energy_balance(dae, res)).max() / max(W.max(), 1e-30):.1e}"
                                  f" (max tip deflection {np.abs(rb.tip_deflection(res)).max():.3f} m)"))
        print(rows[-1], flush=True)
        if rtol == 1e-6:
            plots[f"beam{T0:g}"] = (res.t, res["hub.theta"], rb.tip_deflection(res))


def rigid_fourbar(rows, plots):
    model, dae, first, rebuild = timed_build(lambda: fb.fourbar(flexible=False))
    for rtol in RTOLS:
        res, ts = run(dae, T_FOURBAR, rtol)
        t4, _ = freudenstein(res["crank.body.theta"])
        W = energy_terms(dae, res)["work"]
        drift = max(d.max() for d in joint_drift(model, dae, res).values())
        rows.append(dict(example="four-bar, rigid", rtol=rtol, build_first=first, build=rebuild, solve=ts,
                         steps=res.stats["steps"], failed=res.stats["failed_steps"], status=res.status,
                         accuracy=f"theta4 {np.abs(wrap(res['follower.body.theta'] - t4)).max():.1e} rad, energy "
                                  f"{np.abs(energy_balance(dae, res)).max() / W[-1]:.1e}, drift {drift:.1e} m"))
        print(rows[-1], flush=True)
        if rtol == 1e-6:
            xb, yb = port_position(dae, res, model["rod"].b)
            plots["rigid"] = (res.t, res["crank.body.theta"], xb, yb)
    return model, dae


def flexible_fourbar(rows, plots, rigid):
    rmodel, rdae = rigid
    rres, _ = run(rdae, T_FOURBAR, 1e-8, t_eval=[T_FOURBAR])
    xr, yr = (float(v[-1]) for v in port_position(rdae, rres, rmodel["rod"].b))
    model, dae, first, rebuild = timed_build(lambda: fb.fourbar(flexible=True))
    ref = None
    for rtol in sorted(RTOLS):
        res, ts = run(dae, T_FOURBAR, rtol)
        W = energy_terms(dae, res)["work"]
        drift = max(d.max() for d in joint_drift(model, dae, res).values())
        xb, yb = port_position(dae, res, model["rod"].b)
        if ref is None:
            ref = (float(xb[-1]), float(yb[-1]))
            vs = f"B {math.hypot(ref[0] - xr, ref[1] - yr):.1e} m from rigid"
        else:
            vs = f"B {math.hypot(xb[-1] - ref[0], yb[-1] - ref[1]):.1e} m from 1e-8"
        turned = (fb.crank_angle(res, True)[-1] - fb.crank_angle(res, True)[0]) / (2 * math.pi)
        rows.append(dict(example="four-bar, flexible (1/6/4 elements)", rtol=rtol, build_first=first, build=rebuild,
                         solve=ts, steps=res.stats["steps"], failed=res.stats["failed_steps"], status=res.status,
                         accuracy=f"{vs}; energy {np.abs(energy_balance(dae, res)).max() / max(W[-1], 1e-30):.1e}, "
                                  f"drift {drift:.1e} m; {turned:.2f} rev; smallest step "
                                  f"{np.diff(res.t)[res.t[1:] > 0.1].min():.1e} s"))
        print(rows[-1], flush=True)
        if rtol == 1e-6:
            plots["flexible"] = (res.t, fb.crank_angle(res, True), xb, yb)


def write(rows, plots):
    out = ROOT / "benchmarks" / "reports"
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# Paper examples: build, solve, steps, accuracy", "",
             "Written by benchmarks/paper_examples.py (see its docstring for the accuracy measures).", "",
             "| example | rtol | build, first [s] | build, again [s] | solve [s] | steps | failed | status | accuracy |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['example']} | {r['rtol']:g} | {r['build_first']:.2f} | {r['build']:.2f} | {r['solve']:.2f} "
                     f"| {r['steps']} | {r['failed']} | {r['status']} | {r['accuracy']} |")
    (out / "paper_examples.md").write_text("\n".join(lines) + "\n")
    from benchmarks.timing import machine, now  # noqa: PLC0415

    (out / "paper_examples.json").write_text(json.dumps({"machine": machine(), "started": STARTED[0], "finished": now(),
                                                         "load_start": STARTED[1], "rows": rows}, indent=1))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    img = ROOT / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    if any(k.startswith("beam") for k in plots):
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        for k, val in plots.items():
            if k.startswith("beam"):
                t, th, d = val
                ax[0].plot(t, th, label=f"T0 = {k[4:]} N m")
                ax[1].plot(t, d, label=f"T0 = {k[4:]} N m")
        tt = np.linspace(0, max(v[0][-1] for k, v in plots.items() if k.startswith("beam")), 400)
        for T0 in (1.0, 7.0):
            ax[0].plot(tt, rb.rigid_hub_angle(tt, T0), "k:", lw=0.8)
        ax[0].set(xlabel="t [s]", ylabel="hub angle [rad]", title="hub angle (dotted: rigid body)")
        ax[1].set(xlabel="t [s]", ylabel="tip deflection [m]", title="tip deflection (hub frame)")
        _save(fig, ax, img / "paper_rotating_beam.png")
    if "rigid" in plots:
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        for k in ("rigid", "flexible"):
            if k in plots:
                t, th, xb, yb = plots[k]
                ax[0].plot(t, th, label=k)
                ax[1].plot(t, yb, label=k)
        ax[0].set(xlabel="t [s]", ylabel="crank angle [rad]", title="crank angle")
        ax[1].set(xlabel="t [s]", ylabel="y of joint B [m]", title="rod-follower joint B")
        _save(fig, ax, img / "paper_fourbar.png")


def _save(fig, ax, path: Path) -> None:
    for a in ax:
        a.legend()
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(which=("fourbar", "beam", "flexible")):
    rows, plots = [], {}
    rigid = rigid_fourbar(rows, plots) if "fourbar" in which or "flexible" in which else None
    write(rows, plots)
    if "beam" in which:
        for T0 in (1.0, 7.0):
            rotating(T0, rows, plots)
            write(rows, plots)
    if "flexible" in which:
        flexible_fourbar(rows, plots, rigid)
    write(rows, plots)


if __name__ == "__main__":
    main(tuple(sys.argv[1:]) or ("fourbar", "beam", "flexible"))
