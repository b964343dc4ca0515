"""The test set's two-stage transistor amplifier built from library components,
compared with the published reference at t = 0.2 s.

    PYTHONPATH=core:testset/src:plugins/electrical/src python plugins/electrical/examples/transistor_amplifier.py [rtol]
"""

import sys
import time

import numpy as np

from bondflow.solver import solve
from bondflow_electrical.examples import TRANSISTOR_NODE_PROBES, transistor_amplifier
from bondflow_testset.transistor import TRANSISTOR_REFERENCE

tol = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-5
clock = time.perf_counter()
dae = transistor_amplifier().compile()
build = time.perf_counter() - clock
res = solve(dae, 0.2, rtol=tol, atol=tol, t_eval=[0.2])
u = np.array([s * res.y[-1, i] for i, s in (dae.lookup(n) for n in TRANSISTOR_NODE_PROBES)])
err = np.abs(u - TRANSISTOR_REFERENCE.y) / (1 + np.abs(TRANSISTOR_REFERENCE.y))
print(f"{dae.n} unknowns, build {build:.2f} s, {res.message}; steps {res.stats['steps']}, "
      f"failed {res.stats['failed_steps']}, time {res.stats['time_s']:.1f} s")
for k, (a, b) in enumerate(zip(u, TRANSISTOR_REFERENCE.y), start=1):
    print(f"U{k} = {a: .10f}   reference {b: .10f}")
print(f"mixed error max |U - Uref| / (1 + |Uref|) = {err.max():.2e}  (mescd {-np.log10(err.max()):.2f})")
