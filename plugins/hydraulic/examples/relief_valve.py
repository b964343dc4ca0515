"""A pump filling a closed line protected by a relief valve: the pressure rises at beta Q / V,
the valve cracks at its set pressure and holds p_set + Q / G.

Run: ``python plugins/hydraulic/examples/relief_valve.py``.
"""

from bondflow import Model
from bondflow.solver import solve
from bondflow_hydraulic import Chamber, FlowSource, ReliefValve, Tank

model = Model("relief")
model.add("pump", FlowSource(Q="6 L/min"))
model.add("line", Chamber(V="0.2 L"))
model.add("relief", ReliefValve(p_set="100 bar", G="2e-9 m**3/s/Pa", G_leak=0.0))
model.add("tank", Tank())
model.node(model.pump.port, model.line.port, model.relief.a)
model.node(model.relief.b, model.tank.port)
res = solve(model.compile(), 0.05, rtol=1e-9, atol=1e-12)
print(res.message)
print(f"cracked at t = {res.events[0].t * 1e3:.4f} ms (expected {1e7 * 2e-4 / (1.5e9 * 1e-4) * 1e3:.4f} ms)")
print(f"final pressure {res['line.port.e'][-1] / 1e5:.3f} bar (expected {(1e7 + 1e-4 / 2e-9) / 1e5:.3f} bar)")
