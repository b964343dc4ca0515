"""Linearisation and state space of core models against closed forms (bondflow.analysis)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.signal

import bondflow.scenes as scenes
from bondflow import Model, One, Zero
from bondflow.analysis import (LinearizationError, OperatingPoint, OperatingPointError, linearize, modes,
                               parameter_derivative, steady_state)
from bondflow.elements import C, I, R, SE, SF
from bondflow.solver import solve

from ..helpers import series_rlc

ROOT = Path(__file__).resolve().parents[3]
R_, L_, C_ = 2.0, 0.5, 0.1  # series_rlc's defaults: alpha = R/2L = 2 1/s, w0^2 = 1/LC = 20 1/s^2


def rlc_tf(s):
    """v_C / E of the series RLC: 1 / (L C s^2 + R C s + 1)."""
    return 1.0 / (L_ * C_ * s ** 2 + R_ * C_ * s + 1.0)


@pytest.fixture(scope="module")
def rlc():
    return series_rlc().compile()


def test_rlc_state_space_has_the_analytic_poles_and_named_states(rlc):
    ss = linearize(rlc, inputs=["src"], outputs=["c.port.e", "r.port.f"]).state_space()
    assert ss.states == ["l.p", "c.q"]
    assert ss.state_units == ["Wb", "C"]  # flux linkage, charge: named SI units, as the model's
    assert [c.name for c in ss.inputs] == ["src.E"] and ss.inputs[0].unit == "V" and ss.inputs[0].source == "src"
    assert [c.unit for c in ss.outputs] == ["V", "A"]
    poles = np.sort_complex(ss.eigenvalues())
    # s^2 + (R/L) s + 1/(LC) = 0: s = -2 -+ 4j
    assert np.allclose(poles, [-2 - 4j, -2 + 4j], rtol=0, atol=1e-12), poles


def test_rlc_frequency_response_is_the_transfer_function(rlc):
    lin = linearize(rlc, inputs=["src"], outputs=["c.port.e", "r.port.f"])
    f = np.array([0.01, 0.3, 0.7118, 2.0, 50.0])  # Hz, through the resonance at sqrt(20)/2pi = 0.7118 Hz
    s = 2j * np.pi * f
    for system in (lin, lin.state_space()):  # the descriptor form and the reduced state space
        fr = system.frequency_response(f)
        assert np.allclose(fr.response("c.port.e"), rlc_tf(s), rtol=1e-12, atol=0)
        # the current: C s / (L C s^2 + R C s + 1)
        assert np.allclose(fr.response("r.port.f"), C_ * s * rlc_tf(s), rtol=1e-12, atol=0)
    assert fr.unit("c.port.e") == "" and fr.unit("r.port.f") == "A/V"


def test_scipy_state_space_gives_the_step_response(rlc):
    ss = linearize(rlc, inputs=["src"], outputs=["c.port.e"]).state_space()
    sys = ss.to_scipy()
    assert isinstance(sys, scipy.signal.StateSpace)
    t = np.linspace(0.0, 3.0, 301)
    _, v = scipy.signal.step(sys, T=t)
    # v_C = 1 - exp(-2t) (cos 4t + sin(4t)/2) (plugins/electrical/examples/rlc_step.toml)
    exact = 1 - np.exp(-2 * t) * (np.cos(4 * t) + 0.5 * np.sin(4 * t))
    assert np.max(np.abs(v - exact)) < 1e-9


def test_python_control_system_when_installed(rlc):
    control = pytest.importorskip("control")  # the optional extra: pip install bondflow[control]
    ss = linearize(rlc, inputs=["src"], outputs=["c.port.e"]).state_space()
    sys = ss.to_control()
    assert isinstance(sys, control.StateSpace)
    assert list(sys.state_labels) == ["l_p", "c_q"] and list(sys.input_labels) == ["src_E"]
    assert np.allclose(np.sort_complex(control.poles(sys)), [-2 - 4j, -2 + 4j], atol=1e-12)
    assert control.dcgain(sys) == pytest.approx(1.0, rel=1e-12)


def test_to_control_without_python_control_says_how_to_get_it(rlc, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_control(name, *args, **kw):
        if name == "control":
            raise ImportError("No module named 'control'")
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_control)
    ss = linearize(rlc, inputs=["src"], outputs=["c.port.e"]).state_space()
    with pytest.raises(ImportError, match="pip install control"):
        ss.to_control()


def test_a_reduced_compile_linearises_to_the_same_system():
    lin_full = linearize(series_rlc().compile(), inputs=["src"], outputs=["c.port.e"]).state_space()
    lin_red = linearize(series_rlc().compile(eliminate=True), inputs=["src"], outputs=["c.port.e"]).state_space()
    assert lin_red.states == lin_full.states
    for a, b in ((lin_red.A, lin_full.A), (lin_red.B, lin_full.B), (lin_red.C, lin_full.C), (lin_red.D, lin_full.D)):
        assert np.allclose(a, b, rtol=1e-13, atol=1e-15)


# ----- the DC motor: voltage to speed ------------------------------------------------------------------
K, RA, LA, J, B = 0.05, 1.0, 0.01, 0.002, 1e-4  # examples/dc_motor.toml


@pytest.fixture(scope="module")
def motor():
    scene = scenes.load(ROOT / "examples" / "dc_motor.toml")
    scene.compile()
    return scene


def test_dc_motor_voltage_to_speed_has_its_two_analytic_poles(motor):
    ss = linearize(motor, inputs=["supply"], outputs=["J.port.f"]).state_space()
    # the flux linkage and the rotor's angular momentum: one component type (I) in two domains, each
    # instance in its own units
    assert ss.states == ["La.p", "J.p"] and ss.state_units == ["Wb", "N*m*s"]
    # w / V = K / ((L s + R)(J s + b) + K^2): poles from L J s^2 + (L b + R J) s + (R b + K^2) = 0
    exact = np.sort(np.roots([LA * J, LA * B + RA * J, RA * B + K * K]).real)  # -98.7333, -1.3167 1/s
    assert np.allclose(np.sort(ss.eigenvalues().real), exact, rtol=1e-12)
    assert np.allclose(ss.eigenvalues().imag, 0.0)
    f = np.logspace(-2, 3, 11)
    s = 2j * np.pi * f
    fr = ss.frequency_response(f)
    assert np.allclose(fr.response(), K / ((LA * s + RA) * (J * s + B) + K * K), rtol=1e-12)
    assert fr.unit() == "rad/s/V"


def test_dc_motor_modes_are_its_two_real_poles(motor):
    m = modes(motor, count=5)
    exact = np.sort(-np.roots([LA * J, LA * B + RA * J, RA * B + K * K]).real)
    assert len(m) == 2 and m.n_zero == 0
    assert np.allclose(m.frequency_hz, exact / (2 * np.pi), rtol=1e-12)
    assert np.allclose(m.damping, 1.0) and np.allclose(m.damped_hz, 0.0)
    # the slow mode is mostly the rotor, the fast one the armature
    assert abs(m.shape(0)["J.p"]) == pytest.approx(1.0, rel=1e-14)
    assert abs(m.shape(1)["La.p"]) == pytest.approx(1.0, rel=1e-14)


def test_dc_motor_steady_state_is_the_closed_form_speed(motor):
    pt = steady_state(motor.dae)
    w = K * 12.0 / (RA * B + K * K)  # 230.769 rad/s
    i, s = motor.dae.lookup("J.port.f")
    assert s * pt.y[i] == pytest.approx(w, rel=1e-12)
    assert pt.how == "steady" and pt.moving == [] and pt.unique
    assert pt.residual < 1e-12
    # linearised there, the power expression P_in = V i has D = i* and C = V* di
    lin = linearize(motor, inputs=["supply"], outputs=["P_in"], at="steady")
    ss = lin.state_space()
    assert ss.D[0, 0] == pytest.approx(B * w / K, rel=1e-12)  # i* = b w / K
    assert lin.outputs[0].unit == "W" and lin.outputs[0].kind == "expression"
    # the DC gain of P_in / V: i* + V* di/dV with di/dV = b / (R b + K^2)
    dc = ss.frequency_response([1e-9]).response()[0]
    assert dc.real == pytest.approx(B * w / K + 12.0 * B / (RA * B + K * K), rel=1e-7)


def test_operating_point_at_a_time_is_the_state_of_a_run(motor):
    lin = linearize(motor, inputs=["supply"], outputs=["J.port.f"], at=0.05, rtol=1e-8, atol=1e-10)
    res = solve(motor.dae, 0.05, rtol=1e-8, atol=1e-10, t_eval=[0.05])
    assert lin.point.how == "time" and lin.point.t == 0.05
    assert np.allclose(lin.point.y, res.y[-1], rtol=1e-12, atol=1e-14)
    # a linear model linearises to the same system anywhere
    ss0 = linearize(motor, inputs=["supply"], outputs=["J.port.f"]).state_space()
    assert np.allclose(lin.state_space().A, ss0.A, rtol=1e-13)


def test_parameter_inputs_use_exact_derivatives(motor):
    dae = motor.dae
    pt = steady_state(dae)
    dF = parameter_derivative(dae, "Ra.R", pt.t, pt.y, pt.yp)
    # R's law e - R f = 0: dF/dR = -f on its one row, nothing elsewhere
    i, s = dae.lookup("Ra.port.f")
    assert np.count_nonzero(dF) == 1 and dF[np.flatnonzero(dF)[0]] == pytest.approx(-s * pt.y[i], rel=1e-15)
    # against a central difference in the parameter (a check of the exact value, not how it is made)
    h = 1e-6
    dae.set_param("Ra.R", RA + h)
    up = dae.residual(pt.t, pt.y, pt.yp)
    dae.set_param("Ra.R", RA - h)
    down = dae.residual(pt.t, pt.y, pt.yp)
    dae.set_param("Ra.R", RA)
    assert np.allclose(dF, (up - down) / (2 * h), rtol=1e-8, atol=1e-12)
    # the speed's sensitivity to R at DC: dw/dR = -K V b / (R b + K^2)^2
    ss = linearize(motor, inputs=["Ra.R"], outputs=["J.port.f"], at=pt).state_space()
    assert ss.inputs[0].unit == "ohm"  # the parameter R of a generic R in the electrical domain
    dc = ss.frequency_response([1e-9]).response()[0].real
    assert dc == pytest.approx(-K * 12.0 * B / (RA * B + K * K) ** 2, rel=1e-7)


# ----- index two, errors ---------------------------------------------------------------------------------
def parallel_capacitors(C1=1.0, C2=3.0, Rv=2.0) -> Model:
    """A source charging two capacitors in parallel through R: dependent storages (index 2)."""
    m = Model("par")
    m.add("src", SE(E=1.0, domain="electrical"))
    loop = m.add("loop", One())
    node = m.add("node", Zero())
    m.add("r", R(R=Rv))
    m.add("c1", C(C=C1))
    m.add("c2", C(C=C2))
    m.connect(m.src.port, loop)
    m.connect(loop, m.r.port)
    m.connect(loop, node)
    m.connect(node, m.c1.port)
    m.connect(node, m.c2.port)
    return m


def test_dependent_storages_reduce_to_one_state_with_the_combined_time_constant():
    dae = parallel_capacitors().compile()
    assert dae.index == 2  # the two charges are tied by q1/C1 = q2/C2
    ss = linearize(dae, inputs=["src"], outputs=["c2.port.e", "c1.q"]).state_space()
    assert len(ss.states) == 1 and ss.states[0] in ("c1.q", "c2.q")
    assert ss.eigenvalues()[0].real == pytest.approx(-1.0 / (2.0 * 4.0), rel=1e-12)  # -1 / (R (C1 + C2))
    f = np.array([0.01, 0.1, 1.0])
    s = 2j * np.pi * f
    h = ss.frequency_response(f)
    assert np.allclose(h.response("c2.port.e"), 1.0 / (1.0 + 8.0 * s), rtol=1e-12)
    assert np.allclose(h.response("c1.q"), 1.0 / (1.0 + 8.0 * s), rtol=1e-12)  # C1 = 1 F


def test_a_velocity_source_on_an_inertia_is_improper_but_has_a_frequency_response():
    m = Model("push")
    m.add("src", SF(F=0.0, domain="translational"))
    m.add("mass", I(I=2.0))
    m.connect(m.src.port, m.mass.port)
    dae = m.compile()
    lin = linearize(dae, inputs=["src"], outputs=["mass.port.e"])
    with pytest.raises(LinearizationError, match="derivative of input 'src.F'.*improper"):
        lin.state_space()
    # the force on the mass is m times the derivative of the flow F the source delivers into it: m s F
    f = np.array([0.5, 5.0])
    assert np.allclose(lin.frequency_response(f).response(), 2.0 * 2j * np.pi * f, rtol=1e-12)


def test_no_steady_state_names_the_equation_that_cannot_hold():
    m = Model("charge")
    m.add("src", SF(F=1e-3, domain="electrical"))
    m.add("cap", C(C=1e-6))
    m.connect(m.src.port, m.cap.port)
    with pytest.raises(OperatingPointError, match=r"no steady state.*cap \(C: der_q - port_f0 = 0\) keeps a residual"):
        steady_state(m.compile())


def test_bad_inputs_and_outputs_say_what_exists(rlc):
    with pytest.raises(LinearizationError, match=r"input 'srcc'.*did you mean 'src'"):
        linearize(rlc, inputs=["srcc"])
    with pytest.raises(LinearizationError, match=r"input 'r': it has no parameter that enters.*'r\.R'"):
        linearize(rlc, inputs=["r"])
    with pytest.raises(LinearizationError, match=r"output 'c.port.v'.*did you mean .*'c\.port\.e'"):
        linearize(rlc, outputs=["c.port.v"])
    with pytest.raises(OperatingPointError, match="expected 'initial', 'steady'"):
        linearize(rlc, at="soon")


def test_a_given_operating_point_is_used_as_it_is(rlc):
    y = rlc.y0.copy()
    pt = OperatingPoint(0.0, y, np.zeros(rlc.n), "given")
    assert linearize(rlc, at=pt).point is pt


def test_parameter_derivatives_of_kernels_read_back_from_text():
    # a kernel from the disk cache or a pickle has its equations as text; sympy would read the SE's E as
    # Euler's number and the I's inertance I as the imaginary unit
    import pickle

    dae = pickle.loads(pickle.dumps(series_rlc().compile()))
    assert all(g.kernel._symbolic is None for g in dae.groups)
    y, yp = dae.y0.copy(), np.zeros(dae.n)
    i, s = dae.lookup("l.p")
    y[i] = s * 0.3  # a flux linkage: the current p / I = 0.6 A
    dE = parameter_derivative(dae, "src.E", 0.0, y, yp)
    assert np.count_nonzero(dE) == 1 and dE[np.flatnonzero(dE)[0]] == -1.0  # -E + e = 0
    dI = parameter_derivative(dae, "l.I", 0.0, y, yp)
    assert np.count_nonzero(dI) == 1 and dI[np.flatnonzero(dI)[0]] == pytest.approx(0.3 / L_ ** 2, rel=1e-15)  # f - p/I
    assert linearize(dae, inputs=["src"]).inputs[0].name == "src.E"
