"""A block on a moving belt, held by a spring to a wall: the stick-slip cycle.

Run: ``python plugins/mechanical/examples/stick_slip_belt.py`` (prints the breakaway times,
the cycle period and the semi-analytic period it should equal).
"""

import math

from bondflow import Model
from bondflow.solver import solve
from bondflow_mechanical import ConstantVelocity, Fixed, Friction, Mass, Spring

m, k, Fc, Fs, vb = 1.0, 100.0, 1.0, 2.0, 0.1

model = Model("belt")
model.add("block", Mass(m=f"{m} kg", v=f"{vb} m/s"))
model.add("spring", Spring(k=f"{k} N/m"))
model.add("fric", Friction(Fc=f"{Fc} N", Fs=f"{Fs} N"))
model.add("wall", Fixed())
model.add("belt", ConstantVelocity(v=f"{vb} m/s"))
model.node(model.wall.flange, model.spring.a)
model.node(model.belt.flange, model.fric.a)
model.node(model.block.flange, model.spring.b, model.fric.b)

res = solve(model.compile(), 3.0, rtol=1e-8, atol=1e-10)
breakaways = [e.t for e in res.events if e.which == [1]]
w = math.sqrt(k / m)
period = (math.pi + 2 * math.atan2(vb / w, (Fs - Fc) / k)) / w + 2 * (Fs - Fc) / (k * vb)
print(res.message)
print("breakaways at", ", ".join(f"{t:.6f}" for t in breakaways), "s")
print(f"period {breakaways[1] - breakaways[0]:.6f} s, semi-analytic {period:.6f} s")
