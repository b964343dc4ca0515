"""Two plugins in one model: an electrical DC motor drives a mechanical inertia on its shaft.

The motor's rotor and the load inertia turn as one (dependent inertias: an index-2 DAE); the speed
must follow the two-state linear ODE  L i' = V - R i - k w,  (J + J_L) w' = k i - b w.
"""

import numpy as np
from scipy.linalg import expm

from bondflow import Model
from bondflow.plugins import get_component
from bondflow.solver import solve


def test_dc_motor_spins_up_an_inertia_from_another_plugin():
    R, L, k, J, b, JL, V = 1.0, 1e-3, 0.05, 1e-4, 1e-5, 4e-4, 12.0
    m = Model("drive")
    m.add("src", get_component("ConstantVoltage")(V=f"{V} V"))
    m.add("gnd", get_component("ElectricalGround")())
    m.add("motor", get_component("DCMotor")(R=R, L=L, k=k, J=J, b=b))
    m.add("load", get_component("Inertia")(J=f"{JL} kg*m^2"))
    m.connect(m.src.p, m.motor.p)
    m.node(m.src.n, m.motor.n, m.gnd.p)
    m.connect(m.motor.flange, m.load.flange)  # two flanges: one shaft, a point of common speed
    dae = m.compile()
    assert dae.index == 2
    res = solve(dae, 0.2, rtol=1e-8, atol=1e-10, t_eval=np.linspace(0, 0.2, 41))
    assert res.status == "success", res.message
    A = np.array([[-R / L, -k / L], [k / (J + JL), -b / (J + JL)]])
    x_inf = np.linalg.solve(A, [-V / L, 0.0])
    w = np.array([(x_inf - expm(A * t) @ x_inf)[1] for t in res.t])
    assert np.abs(res["load.w"] - w).max() < 1e-5 * x_inf[1]
    assert np.abs(res["motor.w"] - res["load.w"]).max() < 1e-9 * x_inf[1]
