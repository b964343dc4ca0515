"""DC motor run-up: steady speed k V / (R b + k^2) and time constant J R / (R b + k^2).

    PYTHONPATH=core:plugins/electrical/src python plugins/electrical/examples/dc_motor.py
"""

import numpy as np

from bondflow.solver import solve
from bondflow_electrical.examples import dc_motor_drive

R, L, k, J, b, V = 1.0, 1e-3, 0.05, 1e-4, 1e-5, 12.0
for word_model in (False, True):
    dae = dc_motor_drive(V=V, word_model=word_model, R=R, L=L, k=k, J=J, b=b).compile()
    t = np.linspace(0, 0.8, 801)
    res = solve(dae, 0.8, rtol=1e-9, atol=1e-10, t_eval=t)
    w = res["motor.rotor.w"] if word_model else res["motor.w"]
    w_inf, tau = k * V / (R * b + k**2), J * R / (R * b + k**2)
    t63 = np.interp(1 - np.exp(-1), w / w_inf, t)
    print(f"{'word model' if word_model else 'component '}: w(0.8 s) = {w[-1]:.6f} rad/s "
          f"(k V / (R b + k^2) = {w_inf:.6f}); t63 = {t63 * 1e3:.3f} ms (J R / (R b + k^2) = {tau * 1e3:.3f} ms)")
