"""Half-wave rectifier with an ideal diode: the diode's switching events.

    PYTHONPATH=core:plugins/electrical/src python plugins/electrical/examples/half_wave_rectifier.py
"""

import numpy as np

from bondflow.solver import solve
from bondflow_electrical.examples import half_wave_rectifier

dae = half_wave_rectifier(V="10 V", f="50 Hz", phase=-0.5, Rs="1 ohm", C="100 uF", R="1 kohm").compile()
t = np.linspace(0, 0.06, 601)
res = solve(dae, 0.06, rtol=1e-8, atol=1e-10, t_eval=t)
print(res.message)
for k, ev in enumerate(res.events):
    print(f"event {k}: t = {ev.t * 1e3:9.5f} ms  diode turns {'on' if k % 2 == 0 else 'off'}")
late = t > 0.04
print(f"output ripple after 40 ms: {res['c.v'][late].min():.3f} V .. {res['c.v'][late].max():.3f} V")
