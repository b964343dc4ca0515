"""Seed example 1: torque-driven hub with a flexible beam (10 co-rotational elements) and tip mass.

Torque law (the original is not available): T = T0 sin(2 pi t / Tp) for t < Tp, 0 after; Tp = 2 s,
T0 = 1 N m and 7 N m. Run from the repository root:

    PYTHONPATH=core:plugins/joint/src:plugins/beam/src python examples/rotating_beam/run.py [T0] [t_end] [out_dir]

Prints the hub angle and tip deflection at t_end, the energy balance and solver statistics, and
writes rotating_beam_T0.png into out_dir (default: the current directory, never the source tree) when
matplotlib is installed.
"""

import sys
from pathlib import Path

import numpy as np

from bondflow.solver import solve
from bondflow_beam.examples.rotating_beam import rigid_hub_angle, rotating_beam, tip_deflection
from bondflow_joint import energy_balance, energy_terms

T0 = float(sys.argv[1]) if len(sys.argv) > 1 else 7.0
T_END = float(sys.argv[2]) if len(sys.argv) > 2 else 4.0
OUT = Path(sys.argv[3]) if len(sys.argv) > 3 else Path.cwd()

dae = rotating_beam(T0).compile()
res = solve(dae, T_END, rtol=1e-6, atol=1e-8)  # the beam elements cap the order at 2 and ask for the filtered estimate
print(res)
d = tip_deflection(res)
W = energy_terms(dae, res)["work"]
print(f"hub angle at {T_END} s: {res['hub.theta'][-1]:.5f} rad (rigid body: {rigid_hub_angle(T_END, T0):.5f})")
print(f"tip deflection at {T_END} s: {d[-1]:.5f} m, largest {np.abs(d).max():.5f} m")
print(f"energy balance: max |W - (T + U)| = {np.abs(energy_balance(dae, res)).max():.2e} J of W = {W.max():.4f} J")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(0)
fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
ax[0].plot(res.t, res["hub.theta"], label="flexible")
ax[0].plot(res.t, rigid_hub_angle(res.t, T0), "k:", label="rigid")
ax[0].set(xlabel="t [s]", ylabel="hub angle [rad]")
ax[0].legend()
ax[1].plot(res.t, d)
ax[1].set(xlabel="t [s]", ylabel="tip deflection [m]")
fig.tight_layout()
OUT.mkdir(parents=True, exist_ok=True)
png = OUT / f"rotating_beam_{T0:g}.png"
fig.savefig(png, dpi=100)
print(f"wrote {png}")
