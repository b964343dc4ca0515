"""Series RLC step response from Python, against the closed form.

    PYTHONPATH=core:plugins/electrical/src python plugins/electrical/examples/rlc_step.py
"""

import numpy as np

from bondflow.solver import solve
from bondflow_electrical.examples import series_rlc

dae = series_rlc(V="1 V", R="2 ohm", L="0.5 H", C="0.1 F").compile()
t = np.linspace(0.0, 5.0, 11)
res = solve(dae, 5.0, rtol=1e-8, atol=1e-10, t_eval=t)
exact = 1 - np.exp(-2 * t) * (np.cos(4 * t) + 0.5 * np.sin(4 * t))
print(res.message)
for tt, v, ve in zip(t, res["c.v"], exact):
    print(f"t = {tt:4.1f} s   v_C = {v: .9f} V   closed form {ve: .9f} V")
print(f"max error {np.max(np.abs(res['c.v'] - exact)):.2e} V")
