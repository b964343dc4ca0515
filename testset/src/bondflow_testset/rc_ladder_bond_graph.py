"""The RC ladder of the scaling benchmark built from elementary components.

The hand-written floor is :class:`bondflow_testset.RCLadder`; this is the
same circuit as a bond graph: a modulated effort source driven by a sine
block feeds node 0 (a 0-junction); stage k is a 1-junction (the series
current) carrying the resistor R_k and leading to node k, which carries the
capacitor C_k to ground.
"""

from __future__ import annotations

from bondflow.elements import C, MSE, R
from bondflow.junctions import One, Zero
from bondflow.models import Model
from bondflow.signals import Sine


def rc_ladder_model(N: int, R_ohm: float = 1.0, C_farad: float = 1.0, amplitude: float = 1.0,
                    frequency: float = 0.05) -> Model:
    """The ladder of N stages; capacitor k's charge is ``c<k>.q`` [C] and voltage ``c<k>.port.e`` [V]."""
    m = Model("ladder")
    src = m.add("src", MSE(domain="electrical"))
    sine = m.add("sine", Sine(amplitude=amplitude, frequency=frequency))
    m.connect(sine.y, src.u)
    prev = m.add("n0", Zero())
    m.connect(src.port, prev)
    for k in range(1, N + 1):
        s = m.add(f"s{k}", One())
        r = m.add(f"r{k}", R(R=R_ohm))
        node = m.add(f"n{k}", Zero())
        c = m.add(f"c{k}", C(C=C_farad))
        m.connect(prev, s)
        m.connect(s, r.port)
        m.connect(s, node)
        m.connect(node, c.port)
        prev = node
    return m
