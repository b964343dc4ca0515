"""A ball dropped on a floor with restitution e: rebounds at e**k of the first impact speed.

Run: ``python plugins/mechanical/examples/bouncing_ball.py``.
"""

import math

from bondflow import Model
from bondflow.solver import solve
from bondflow_mechanical import Fixed, HardStop, Mass

h, e = 1.0, 0.8
model = Model("ball")
model.add("ball", Mass(m="0.5 kg", x=f"{h} m", effects=["gravity"]))
model.add("floor", Fixed())
model.add("stop", HardStop(effects=["impact"], e=e, s=f"{h} m"))
model.node(model.floor.flange, model.stop.a)
model.node(model.ball.flange, model.stop.b)
res = solve(model.compile(), 3.0, rtol=1e-9, atol=1e-11, dense_output=True)
v0 = math.sqrt(2 * 9.80665 * h)
for j, ev in enumerate(x for x in res.events if x.which == [0]):
    after = res.sol(ev.t + 1e-6)[res.index("ball.v")]
    print(f"impact {j + 1} at t = {ev.t:.6f} s, rebound {after:.5f} m/s (e^{j + 1} v0 = {e ** (j + 1) * v0:.5f})")
