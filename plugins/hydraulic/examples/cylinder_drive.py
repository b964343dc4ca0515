"""A 4/3 valve driving a double-acting cylinder that pushes a mass: out, hold, back.

Run: ``python plugins/hydraulic/examples/cylinder_drive.py`` (needs bondflow-mechanical).
"""

from bondflow import Model
from bondflow.signals import Expression, Step
from bondflow.solver import solve
from bondflow_hydraulic import DirectionalValve43, DoubleActingCylinder, PressureSource, Tank
from bondflow_mechanical import Damper, Fixed, Mass

model = Model("drive")
model.add("supply", PressureSource(p="100 bar"))
model.add("tank", Tank())
model.add("valve", DirectionalValve43(A_max="10 mm**2"))
# command: extend for 0.3 s, hold for 0.2 s, retract
model.add("hold", Step(offset=1.0, height=-1.0, t0=0.3))
model.add("back", Step(height=-1.0, t0=0.5))
model.add("cmd", Expression(expr="u1 + u2", inputs=2))
model.connect(model.hold.y, model.cmd.u1)
model.connect(model.back.y, model.cmd.u2)
model.add("cyl", DoubleActingCylinder(A_a="10 cm**2", A_b="5 cm**2", effects=["compliance"]))
model.add("load", Mass(m="20 kg"))
model.add("guide", Damper(d="200 N*s/m"))
model.add("ground", Fixed())
model.connect(model.cmd.y, model.valve.u)
model.node(model.supply.port, model.valve.P)
model.node(model.tank.port, model.valve.T)
model.node(model.valve.A, model.cyl.a)
model.node(model.valve.B, model.cyl.b)
model.node(model.ground.flange, model.guide.a)
model.node(model.cyl.rod, model.load.flange, model.guide.b)
res = solve(model.compile(), 0.8, rtol=1e-6, atol=1e-9, t_eval=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
print(res.message)
for t, x, v in zip(res.t, res["cyl.x"], res["load.v"]):
    print(f"t = {t:.1f} s  x = {x * 1e3:7.2f} mm  v = {v:7.4f} m/s")
