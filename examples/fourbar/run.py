"""Seed example 2: the four-bar mechanism, rigid or flexible (crank 1, rod 6, follower 4 elements).

Geometry (the original's is not available): ground pivots O2 = (0, 0), O4 = (1, 0) m; link data of
Damić, Cohodar & Kulenović 2011; torque T = T0 (1 - exp(-(t/tau)^2)), T0 = 0.01 N m, tau = 1 s; no gravity. Run from the
repository root:

    PYTHONPATH=core:plugins/joint/src:plugins/beam/src python examples/fourbar/run.py [rigid|flexible] [t_end]

Switching rigid <-> flexible is the one argument ``flexible=`` of ``fourbar`` below, i.e. the link
effect "flexible".
"""

import sys

import numpy as np

from bondflow.solver import solve
from bondflow_beam.examples.fourbar import crank_angle, fourbar
from bondflow_joint import energy_balance, energy_terms, joint_drift

FLEXIBLE = len(sys.argv) > 1 and sys.argv[1] == "flexible"
T_END = float(sys.argv[2]) if len(sys.argv) > 2 else 12.0

model = fourbar(flexible=FLEXIBLE)          # <- the one line: rigid or flexible links
dae = model.compile()
res = solve(dae, T_END, rtol=1e-6, atol=1e-8)  # flexible links cap the order at 2 themselves
print(res)
W = energy_terms(dae, res)["work"]
print(f"crank angle at {T_END} s: {crank_angle(res, FLEXIBLE)[-1]:.4f} rad")
print(f"energy balance: max |W - (T + U)| = {np.abs(energy_balance(dae, res)).max():.2e} J of W = {W[-1]:.4e} J")
print("loop-closure drift [m]:", {k: f"{v.max():.1e}" for k, v in joint_drift(model, dae, res).items()})
