"""Prescribed motion, prescribed angle, free end and the planar flow source, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bondflow import Model, ModelError, Param, State
from bondflow.elements import MSF
from bondflow.signals import Sine
from bondflow.solver import solve
from bondflow.testing import check_components
from bondflow.units import parse_unit
from bondflow_joint import (Body, Force, FreeEnd, Ground, PrescribedAngle, PrescribedMotion, Torque,
                            energy_balance, energy_terms)

#: Kane, Ryan & Banerjee (J. Guidance 10, 1987)'s spin-up: theta'' = (Omega/Ts) (1 - cos(2 pi t/Ts)) for
#: t < Ts, then a constant rate Omega; C2 at Ts, where its Heaviside gates give the drive a stop time
SPIN_UP = ("Omega/Ts*(t**2/2 + (Ts/(2*pi))**2*(cos(2*pi*t/Ts) - 1))*Heaviside(Ts - t, 1)"
           " + Omega*(t - Ts/2)*Heaviside(t - Ts, 0)")


def spin_up_rates(t: np.ndarray, omega: float, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(theta', theta'') of SPIN_UP."""
    rate = np.where(t < ts, omega / ts * (t - ts / (2 * np.pi) * np.sin(2 * np.pi * t / ts)), omega)
    acc = np.where(t < ts, omega / ts * (1 - np.cos(2 * np.pi * t / ts)), 0.0)
    return rate, acc


def spun_link(L: float = 2.0, m: float = 3.0, J: float = 1.0) -> Model:
    """A rigid link pinned to the ground at one end and turned there by a PrescribedAngle; its other end
    is free."""
    model = Model("spin")
    ground = model.add("ground", Ground())
    link = model.add("link", Body(m=m, J=J, points={"o": (-L / 2, 0.0), "e": (L / 2, 0.0)}, x=L / 2))
    drive = model.add("drive", PrescribedAngle(theta=SPIN_UP, Omega="6 rad/s", Ts="3 s"))
    end = model.add("end", FreeEnd())
    model.node(ground.port, drive.a, name="base")
    model.node(drive.b, link.o, name="pivot")
    model.connect(link.e, end.port)
    return model


def test_a_link_spun_up_by_a_prescribed_angle_takes_J_theta_dd_and_its_work_is_its_kinetic_energy():
    """Reaction torque T(t) = J_O theta''(t), J_O = J + m (L/2)^2 (to 2e-6 of its peak, an index-2
    variable); the drive's work equals the link's kinetic energy (to 2e-6 relative); the link turns
    with the law (1e-8 rad)."""
    L, m, J = 2.0, 3.0, 1.0
    dae = spun_link(L, m, J).compile()
    assert dae.stop_times(0.0, 5.0) == [3.0]  # the law's corner, from its Heaviside gates
    res = solve(dae, 5.0, rtol=1e-9, atol=1e-11, t_eval=np.linspace(0.0, 5.0, 101))
    assert res.status == "success", res.message
    assert res.stats["stops"] == 1
    rate, acc = spin_up_rates(res.t, 6.0, 3.0)
    J_O = J + m * (L / 2) ** 2
    assert np.abs(res["drive.T"] - J_O * acc).max() < 2e-6 * J_O * acc.max()
    kinetic = energy_terms(dae, res)["kinetic"]
    assert np.abs(kinetic - 0.5 * J_O * rate**2).max() < 2e-6 * kinetic.max()
    assert np.abs(res["drive.W"] - kinetic).max() < 2e-6 * kinetic.max()
    assert np.abs(energy_balance(dae, res)).max() < 2e-6 * kinetic.max()
    theta = res["drive.theta"]
    assert np.abs(res["link.theta"] - theta).max() < 1e-8
    # the pin carries the centripetal force m (L/2) theta'^2 along the link, toward the pivot
    radial = -(np.cos(theta) * res["link.o.Fx"] + np.sin(theta) * res["link.o.Fy"])
    assert np.abs(radial - m * (L / 2) * rate**2).max() < 1e-5 * (m * L / 2 * 36)


def test_a_point_shaken_by_a_position_law_takes_m_times_its_acceleration():
    """x(t) = X sin(w t), theta(t) = a sin(w t) prescribed at a body's centre: the force on the body is
    m x'' = -m X w^2 sin(w t) and the moment J theta'' (1e-5 of their amplitudes); the position
    variables are the laws."""
    m, J, X, a, w = 2.0, 0.3, 0.05, 0.2, 2 * math.pi * 2.0
    model = Model("shaker")
    body = model.add("body", Body(m=m, J=J, points={"c": (0.0, 0.0)}))
    shaker = model.add("shaker", PrescribedMotion(x="X*sin(w0*t)", theta="a0*sin(w0*t)", X="0.05 m",
                                                  a0="0.2 rad", w0=f"{w} rad/s"))
    model.node(shaker.port, body.c, name="c")
    dae = model.compile()
    res = solve(dae, 1.0, rtol=1e-9, atol=1e-12, t_eval=np.linspace(0, 1, 81))
    assert res.status == "success", res.message
    t = res.t
    # the shaker's port effort is the force on it: minus what it applies to the body
    assert np.abs(-res["shaker.port.Fx"] - (-m * X * w**2 * np.sin(w * t))).max() < 1e-5 * m * X * w**2
    assert np.abs(-res["shaker.port.M"] - (-J * a * w**2 * np.sin(w * t))).max() < 1e-5 * J * a * w**2
    assert np.abs(res["shaker.port.Fy"]).max() < 1e-9
    assert np.abs(res["shaker.x"] - X * np.sin(w * t)).max() < 1e-10  # (read from the interpolant)
    assert np.abs(res["body.x"] - X * np.sin(w * t)).max() < 1e-8


def test_body_axes_drive_a_point_around_a_circle():
    """vx = v0, w = Omega in body axes from theta0 = 0: the point runs on a circle of radius v0/Omega,
    x = R sin(Omega t), y = R (1 - cos(Omega t)) (1e-8 m at rtol 1e-10)."""
    v0, om = 2.0, 0.5
    model = Model("car")
    body = model.add("body", Body(m=1.0, J=0.1, points={"c": (0.0, 0.0)}))
    drive = model.add("drive", PrescribedMotion(vx="2 m/s", w=om, axes="body"))
    model.node(drive.port, body.c, name="c")
    res = solve(model.compile(), 6.0, rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 6, 61))
    assert res.status == "success", res.message
    R, t = v0 / om, res.t
    assert np.abs(res["drive.x"] - R * np.sin(om * t)).max() < 1e-8
    assert np.abs(res["drive.y"] - R * (1 - np.cos(om * t))).max() < 1e-8
    assert np.abs(res["body.theta"] - om * t).max() < 1e-9


def test_planar_msf_moves_a_body_point_and_takes_the_inertial_force():
    """The core MSF, component-wise on the planar domain: bonded from the source to a body's centre,
    the centre moves at (sin(pi t), sin(pi t), 2 sin(pi t)), and the force and moment on the body are
    m v' and J w' (2e-7 of their amplitude: index-2 efforts)."""
    m, J = 2.0, 0.5
    model = Model("msf")
    body = model.add("body", Body(m=m, J=J, points={"c": (0.0, 0.0)}))
    src = model.add("src", MSF(domain="planar"))
    for k, amp in (("vx", 1.0), ("vy", 1.0), ("w", 2.0)):
        model.add(f"s_{k}", Sine(amplitude=amp, frequency=0.5))
        model.connect(model[f"s_{k}"].y, getattr(src, f"u_{k}"))
    model.connect(src.port, body.c)
    res = solve(model.compile(), 2.0, rtol=1e-9, atol=1e-11, t_eval=np.linspace(0, 2, 21))
    assert res.status == "success", res.message
    t = res.t
    assert np.abs(res["body.vx"] - np.sin(np.pi * t)).max() < 1e-8
    assert np.abs(res["body.w"] - 2 * np.sin(np.pi * t)).max() < 1e-8
    amp_f, amp_m = m * np.pi, J * 2 * np.pi
    assert np.abs(res["src.port.Fx"] - amp_f * np.cos(np.pi * t)).max() < 2e-7 * amp_f
    assert np.abs(res["src.port.M"] - amp_m * np.cos(np.pi * t)).max() < 2e-7 * amp_m


def test_state_dependent_torque_is_a_torsion_spring_and_damper():
    """Torque(-k (theta - theta_r) - c w) on a pinned body: a damped oscillator about theta_r,
    theta(t) = theta_r + (theta0 - theta_r) e^(-z wn t) (cos(wd t) + z wn / wd sin(wd t)) (1e-7 rad)."""
    J, k, c, th_r, th0 = 0.5, 20.0, 0.4, 0.5, 0.1
    model = Model("spring")
    ground = model.add("ground", Ground())
    body = model.add("body", Body(m=1.0, J=J, points={"c": (0.0, 0.0)}, theta=th0))
    from bondflow_joint import Revolute
    pin_ = model.add("pin", Revolute())
    spring = model.add("spring", Torque(expr="-k*(theta - 0.5 rad) - c*w", k="20 N*m/rad", c="0.4 N*m*s/rad",
                                        theta0=th0))
    model.node(ground.port, pin_.a, name="base")
    model.node(pin_.b, body.c, spring.port, name="hub")
    dae = model.compile()
    res = solve(dae, 3.0, rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 3, 61))
    assert res.status == "success", res.message
    wn = math.sqrt(k / J)
    z = c / (2 * math.sqrt(k * J))
    wd = wn * math.sqrt(1 - z * z)
    t = res.t
    want = th_r + (th0 - th_r) * np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t))
    assert np.abs(res["body.theta"] - want).max() < 1e-7
    assert np.abs(res["spring.theta"] - res["body.theta"]).max() < 1e-9


def test_force_with_gravity_like_law_and_units_checked():
    """Force(("0", "-m0*9.81 m/s**2")) on a free point mass: free fall, y = -g t^2 / 2 (1e-9 m)."""
    model = Model("fall")
    body = model.add("body", Body(m=2.0, J=0.1, points={"c": (0.0, 0.0)}))
    weight = model.add("weight", Force(expr=("0 N", "-m0*9.81 m/s**2"), m0="2 kg"))
    model.node(body.c, weight.port, name="c")
    res = solve(model.compile(), 1.0, rtol=1e-10, atol=1e-12, t_eval=[0.0, 0.5, 1.0])
    assert np.abs(res["body.y"] - (-9.81 * res.t**2 / 2)).max() < 1e-9
    assert res["weight.W"][-1] == pytest.approx(2.0 * 9.81 * 9.81 / 2, rel=1e-9)  # m g * g t^2 / 2


def test_law_errors_name_the_component_the_law_and_what_was_expected():
    with pytest.raises(ModelError, match=r"PrescribedAngle: the law theta = '0.4\*t\*\*2' is in s², expected rad "
                                         r"\(a plain number is dimensionless"):
        PrescribedAngle(theta="0.4*t**2")
    with pytest.raises(ModelError, match=r"give one law, theta .* or w .*; got none"):
        PrescribedAngle()
    with pytest.raises(ModelError, match=r"give x \(the position\) or vx \(the velocity\), not both"):
        PrescribedMotion(x="1 m", vx="1 m/s")
    with pytest.raises(ModelError, match=r"axes=\"body\" .* a position law x or y needs axes=\"world\""):
        PrescribedMotion(x="1 m", axes="body")
    with pytest.raises(ModelError, match=r"'T' is the component's own name"):
        PrescribedAngle(w="T*t", T="1 rad/s**2")
    with pytest.raises(ModelError, match=r"Torque: the law T = '-k\*theta' is in m·rad, expected N\*m"):
        Torque(expr="-k*theta", k="1 m")
    with pytest.raises(ModelError, match=r"theta0 is the initial value of the position theta, which only a law"):
        Torque(expr="T0", T0=1.0, theta0=0.3)
    # a keyword named as the motion is a law parameter (a pulse's width w, as in the shipped scenes)
    assert Torque(expr="T0*exp(-(t/w)**2)", T0=1.0, w=0.01)._positions == ()
    # plain-number parameters are SI of unknown unit: the law is not checked (the older style keeps working)
    Torque(expr="T0*sin(2*pi*t/Tp)", T0=1.0, Tp=2.0)


def test_the_new_components_pass_the_contract_kit():
    report = check_components({
        "PrescribedMotion": PrescribedMotion,
        "PrescribedMotion[position]": PrescribedMotion(x="0.1 m * sin(2 rad/s * t)", theta="0.5 rad/s * t"),
        "PrescribedMotion[body]": PrescribedMotion(vx="2 m/s", vy="0.1 m/s", w="0.5 rad/s", axes="body"),
        "PrescribedAngle": PrescribedAngle(theta=SPIN_UP, Omega="6 rad/s", Ts="3 s"),
        "PrescribedAngle[w]": PrescribedAngle(w="2 rad/s * (1 - exp(-t / (1 s)))"),
        "FreeEnd": FreeEnd,
        "Torque[state]": Torque(expr="-k*theta - c*w", k="2 N*m/rad", c="0.1 N*m*s/rad"),
        "Force[state]": Force(expr=("-k*x - c*vx", "-k*y"), k="40 N/m", c="1 N*s/m"),
    })
    # the work integrals are checked against the ports' power (energy = -W), the free end takes none
    for name in ("PrescribedMotion", "PrescribedAngle", "FreeEnd"):
        assert report.status(name, "energy") == {"ok"}, name


class PositionPin(Ground):
    """A user's pin at position level (the index-3 form of a joint): the point it holds has position
    integrals x, y of its velocity, and the pin holds those at (x0, y0).

    Ports: port (planar).
    Parameters: x0, y0 [m].
    States: x, y [m].
    Effects: none.
    Equations: x' = vx, y' = vy, x = x0, y = y0; M = 0.
    """

    parameters = (Param("x0", "m", 0.0), Param("y0", "m", 0.0))
    states = (State("x", "m"), State("y", "m"))

    def equations(self, s):
        p = s.port
        return [s.der(s.x) - p.f[0], s.der(s.y) - p.f[1], s.x - s.x0, s.y - s.y0, p.e[2]]


def test_a_position_level_pin_is_told_to_be_written_at_velocity_level():
    """A pendulum whose pivot is a user's position-level pin compiles to index 3: the compiler stops with
    "index 3: write the constraint at velocity level", naming the pin's equations."""
    from bondflow.compile import StructuralError

    model = Model("pendulum")
    bob = model.add("bob", Body(points={"pivot": (0.0, 1.0)}, m=1.0, J=0.1, y=-1.0, effects=["gravity"]))
    model.add("pin", PositionPin())
    model.node(model.pin.port, bob.pivot, name="o")
    with pytest.raises(StructuralError) as err:
        model.compile()
    msg = str(err.value)
    assert err.value.index == 3
    assert msg.startswith("index 3: write the constraint at velocity level: the equations of pin")
    assert "pin (PositionPin: x - x0 = 0)" in msg and "docs/own-dae.md" in msg


def test_a_quantity_written_in_a_law_is_a_parameter_in_its_unit():
    """theta = 0.4 rad/s**2 * t**2: the 0.4 rad/s**2 becomes the parameter theta_q0 [rad/s**2] (so that the
    equations carry its unit and a sweep can set it); the law's value is unchanged."""
    angle = PrescribedAngle(theta="0.4 rad/s**2 * t**2")
    (q,) = [p for p in angle.active_parameters() if p.name == "theta_q0"]
    assert parse_unit(q.unit) == parse_unit("rad/s**2") and angle.values["theta_q0"] == pytest.approx(0.4)
    slow = PrescribedAngle(theta="400 mrad/s**2 * t**2")
    assert slow.values["theta_q0"] == pytest.approx(0.4)  # in SI
