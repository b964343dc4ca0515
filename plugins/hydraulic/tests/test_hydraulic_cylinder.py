"""Cylinders: extension speed Q / A and pressure from the load F / A."""

import numpy as np
import pytest

from bondflow import Model
from bondflow.solver import solve
from bondflow_hydraulic import DoubleActingCylinder, FlowSource, PressureSensor, SingleActingCylinder, Tank
from bondflow_mechanical import ConstantForce, Damper, Fixed, Mass


def lift(Q, A, F, m, effects=(), d=0.0, **cyl):
    """A flow source into a single-acting cylinder lifting a mass against a constant force."""
    model = Model("lift")
    model.add("pump", FlowSource(Q=Q))
    model.add("cyl", SingleActingCylinder(A=A, effects=list(effects), **cyl))
    model.add("load", Mass(m=m))
    model.add("weight", ConstantForce(F=-F))
    model.add("gauge", PressureSensor())
    model.node(model.pump.port, model.cyl.a, model.gauge.port)
    if d:
        model.add("damper", Damper(d=d))
        model.add("ground", Fixed())
        model.node(model.ground.flange, model.damper.a)
        model.node(model.cyl.rod, model.load.flange, model.weight.flange, model.damper.b)
    else:
        model.node(model.cyl.rod, model.load.flange, model.weight.flange)
    return model


def test_ideal_single_acting_cylinder_extends_at_Q_over_A_with_pressure_F_over_A():
    Q, A, F, m = 2e-4, 2e-3, 1e4, 50.0
    res = solve(lift(Q, A, F, m).compile(), 1.0, rtol=1e-8, atol=1e-10)
    assert res.success, res.message
    assert np.allclose(res["load.v"], Q / A, rtol=1e-9)
    assert res["cyl.x"][-1] == pytest.approx(Q / A * 1.0, rel=1e-9)
    # constant speed: the chamber pressure carries the load exactly. The pressure is an index-2
    # variable (it follows dv/dt), out of the error test: after the first step (h ~ 1e-9 s) it carries
    # the velocity's Newton error over h, m dv / (h A) (0.45 % seen, with dv = 1e-12 m/s); then 1e-7
    p = res["gauge.y"]
    assert abs(p[1] / (F / A) - 1) < 1e-2
    assert np.allclose(p[2:], F / A, rtol=1e-7)


def test_compressible_cylinder_settles_to_Q_over_A_and_F_over_A():
    # the chamber's stiffness beta A^2 / V with the load mass makes a damped oscillator; after it
    # the speed is Q / A and the pressure F / A + d (Q/A) / A
    Q, A, F, m, d = 2e-4, 2e-3, 1e4, 50.0, 2e4
    model = lift(Q, A, F, m, effects=["compliance"], d=d, V0=2e-4, p=F / A)
    res = solve(model.compile(), 2.0, rtol=1e-8, atol=1e-10)
    assert res.success, res.message
    v_end = res["load.v"][-1]
    assert v_end == pytest.approx(Q / A, rel=1e-6)
    assert res["cyl.a.e"][-1] == pytest.approx((F + d * Q / A) / A, rel=1e-6)
    # with compressibility the rod starts from rest, so it lags the ideal stroke Q t / A
    assert res["cyl.x"][-1] < Q / A * 2.0
    assert res["load.v"][0] == 0.0


def test_double_acting_cylinder_extension_and_retraction_speeds():
    A_a, A_b, Q, F = 2e-3, 1.2e-3, 3e-4, 5e3
    for direction in (+1, -1):
        model = Model("dac")
        model.add("pump", FlowSource(Q=Q))
        model.add("tank", Tank())
        model.add("cyl", DoubleActingCylinder(A_a=A_a, A_b=A_b))
        model.add("load", Mass(m=20.0))
        model.add("force", ConstantForce(F=-F * direction))  # always opposing the motion
        if direction > 0:
            model.node(model.pump.port, model.cyl.a)
            model.node(model.tank.port, model.cyl.b)
        else:
            model.node(model.pump.port, model.cyl.b)
            model.node(model.tank.port, model.cyl.a)
        model.node(model.cyl.rod, model.load.flange, model.force.flange)
        res = solve(model.compile(), 0.5, rtol=1e-8, atol=1e-10)
        assert res.success, res.message
        if direction > 0:
            assert res["load.v"][-1] == pytest.approx(Q / A_a, rel=1e-9)
            assert res["cyl.a.e"][-1] == pytest.approx(F / A_a, rel=1e-7)
            # the rod side returns A_b / A_a of the supply to the tank
            assert res["tank.V"][-1] == pytest.approx(Q * A_b / A_a * 0.5, rel=1e-9)
        else:
            assert res["load.v"][-1] == pytest.approx(-Q / A_b, rel=1e-9)
            assert res["cyl.b.e"][-1] == pytest.approx(F / A_b, rel=1e-7)
