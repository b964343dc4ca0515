"""Example circuits, built from the library's components (used by the tests and
the scripts in ``plugins/electrical/examples/``). Each returns an uncompiled
:class:`bondflow.Model`; ``model.compile()`` and :func:`bondflow.solver.solve` run it.
"""

from __future__ import annotations

from typing import Any

from bondflow import Model
from bondflow.elements import SE

from .machines import DCMotor, DCMotorModel
from .passive import Capacitor, Ground, IdealTransformer, Inductor, Resistor
from .semiconductors import NPN, IdealDiode, IdealOpAmp
from .sources import ConstantVoltage, SineVoltage, StepVoltage


def series_rlc(V: Any = 1.0, R: Any = 2.0, L: Any = 0.5, C: Any = 0.1) -> Model:
    """A step of V at t = 0 into R, L and C in series; the capacitor voltage is ``c.v``."""
    m = Model("rlc")
    m.add("src", StepVoltage(V=V))
    m.add("r", Resistor(R=R))
    m.add("l", Inductor(L=L))
    m.add("c", Capacitor(C=C))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r.p)
    m.connect(m.r.n, m.l.p)
    m.connect(m.l.n, m.c.p)
    m.node(m.c.n, m.src.n, m.gnd.p, name="ref")
    return m


def transistor_amplifier() -> Model:
    """The two-stage transistor amplifier of the Test Set for IVP Solvers (problem
    "transamp", Mazzia & Magherini; Hairer, Lubich & Roche 1989). Node k of the
    test set is the node ``u<k>`` here; :data:`TRANSISTOR_NODE_PROBES` names a
    result variable equal to each node potential U1..U8.

    Circuit (from the test set's equations): U_e = 0.1 sin(200 pi t) V through R0
    into node 1; C1 from node 1 to 2; node 2: R1 to ground, R2 to U_b = 6 V, base of
    T1; node 3: emitter of T1, R3 and C2 to ground; node 4: collector of T1, R4 to
    U_b, C3 to node 5; node 5: R5 to ground, R6 to U_b, base of T2; node 6: emitter of
    T2, R7 and C4 to ground; node 7: collector of T2, R8 to U_b, C5 to node 8;
    node 8: R9 to ground. R0 = 1 kOhm, R1..R9 = 9 kOhm, C_k = k uF. The transistors
    are forward-active Ebers-Moll NPNs (effect ``reverse`` off) with I_ES = 1e-6 A,
    alpha_F = 0.99, V_t = 0.026 V: exactly the test set's currents
    I_C = alpha g, I_B = (1 - alpha) g, I_E = g, g = beta (exp(U_BE / U_F) - 1).
    Initial capacitor voltages follow the test set's consistent U(0).
    """
    ub, r1, r2, r5, r6 = 6.0, 9000.0, 9000.0, 9000.0, 9000.0
    u2 = ub / (r2 / r1 + 1.0)
    u5 = ub / (r6 / r5 + 1.0)
    m = Model("transamp")
    gnd = m.add("gnd", Ground())
    m.add("ue", SineVoltage(V="0.1 V", f="100 Hz"))
    m.add("ub", ConstantVoltage(V=f"{ub} V"))
    for k in range(10):
        m.add(f"r{k}", Resistor(R="1000 ohm" if k == 0 else "9000 ohm"))
    # initial capacitor voltages (p - n) from the test set's U(0) = (0, u2, u2, ub, u5, u5, ub, 0)
    m.add("c1", Capacitor(C="1 uF", v=0.0 - u2))
    m.add("c2", Capacitor(C="2 uF", v=u2))
    m.add("c3", Capacitor(C="3 uF", v=ub - u5))
    m.add("c4", Capacitor(C="4 uF", v=u5))
    m.add("c5", Capacitor(C="5 uF", v=ub - 0.0))
    for k in (1, 2):
        m.add(f"t{k}", NPN(IES="1e-6 A", alphaF=0.99, Vt="0.026 V", effects=[]))
    m.node(gnd.p, m.ue.n, m.ub.n, m.r1.n, m.r3.n, m.c2.n, m.r5.n, m.r7.n, m.c4.n, m.r9.n, name="u0")
    m.node(m.ub.p, m.r2.p, m.r4.p, m.r6.p, m.r8.p, name="supply")
    m.connect(m.ue.p, m.r0.n)
    m.node(m.r0.p, m.c1.p, name="u1")
    m.node(m.c1.n, m.r1.p, m.r2.n, m.t1.b, name="u2")
    m.node(m.t1.e, m.r3.p, m.c2.p, name="u3")
    m.node(m.t1.c, m.r4.n, m.c3.p, name="u4")
    m.node(m.c3.n, m.r5.p, m.r6.n, m.t2.b, name="u5")
    m.node(m.t2.e, m.r7.p, m.c4.p, name="u6")
    m.node(m.t2.c, m.r8.n, m.c5.p, name="u7")
    m.node(m.c5.n, m.r9.p, name="u8")
    return m


#: A result name whose value is the test set's U_k, k = 1..8 (node potentials).
TRANSISTOR_NODE_PROBES = ("r0.p.e", "r1.p.e", "r3.p.e", "r4.n.e", "r5.p.e", "r7.p.e", "r8.n.e", "r9.p.e")


def half_wave_rectifier(V: Any = 10.0, f: Any = 50.0, phase: Any = -0.5, Rs: Any = 1.0, C: Any = 100e-6,
                        R: Any = 1000.0) -> Model:
    """A sine source V sin(2 pi f t + phase) with inner resistance Rs feeding an ideal
    diode, then a smoothing capacitor C in parallel with the load R."""
    m = Model("rectifier")
    m.add("src", SineVoltage(V=V, f=f, phase=phase))
    m.add("rs", Resistor(R=Rs))
    m.add("d", IdealDiode())
    m.add("c", Capacitor(C=C))
    m.add("load", Resistor(R=R))
    m.add("gnd", Ground())
    m.connect(m.src.p, m.rs.p)
    m.connect(m.rs.n, m.d.p)
    m.node(m.d.n, m.c.p, m.load.p, name="out")
    m.node(m.src.n, m.c.n, m.load.n, m.gnd.p, name="ref")
    return m


def inverting_amplifier(V: Any = 0.5, R1: Any = 1e3, R2: Any = 4.7e3) -> Model:
    """A DC input V through R1 into the inverting input of an ideal op-amp with R2 as
    feedback; the gain is -R2 / R1 (output potential ``r2.n.e``)."""
    m = Model("inverting")
    m.add("src", ConstantVoltage(V=V))
    m.add("r1", Resistor(R=R1))
    m.add("r2", Resistor(R=R2))
    m.add("amp", IdealOpAmp())
    m.add("gnd", Ground())
    m.connect(m.src.p, m.r1.p)
    m.node(m.r1.n, m.r2.p, m.amp.in_n, name="sum")
    m.connect(m.r2.n, m.amp.out)
    m.node(m.src.n, m.amp.in_p, m.gnd.p, name="ref")
    return m


def transformer_load(V: Any = 230.0, n: Any = 10.0, R: Any = 50.0) -> Model:
    """A DC voltage V on the primary of an ideal transformer (ratio n), R on the secondary."""
    m = Model("transformer")
    m.add("src", ConstantVoltage(V=V))
    m.add("tr", IdealTransformer(n=n))
    m.add("load", Resistor(R=R))
    m.add("gnd", Ground())
    m.add("gnd2", Ground())
    m.connect(m.src.p, m.tr.p1)
    m.node(m.src.n, m.tr.n1, m.gnd.p, name="ref1")
    m.connect(m.tr.p2, m.load.p)
    m.node(m.tr.n2, m.load.n, m.gnd2.p, name="ref2")
    return m


def dc_motor_drive(V: Any = 12.0, load_torque: Any = 0.0, word_model: bool = False, **motor: Any) -> Model:
    """A step of V at t = 0 on a DC motor (parameters as :class:`DCMotor`; ``word_model``:
    the :class:`DCMotorModel` of library parts instead) whose flange carries a constant
    load torque (``load_torque`` [N*m], opposing positive speed)."""
    m = Model("drive")
    m.add("src", StepVoltage(V=V))
    m.add("motor", DCMotorModel(**motor) if word_model else DCMotor(**motor))
    m.add("gnd", Ground())
    m.add("load", SE(E=_si(load_torque, "N*m"), domain="rotational"))
    m.connect(m.src.p, m.motor.p)
    m.node(m.src.n, m.motor.n, m.gnd.p, name="ref")
    m.node(m.motor.flange, m.load.port, name="shaft")
    return m


def _si(value: Any, unit: str) -> float:
    from bondflow.units import to_si

    return to_si(value, unit, "load torque")


__all__ = ["series_rlc", "transistor_amplifier", "TRANSISTOR_NODE_PROBES", "half_wave_rectifier",
           "inverting_amplifier", "transformer_load", "dc_motor_drive"]
