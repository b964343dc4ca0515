"""Linear analysis of plugin models against closed forms, published values and time simulations.

- the hub-locked cantilever with tip mass of the rotating-beam scene, by ``bondflow modes``, against the
  exact frequencies 0.5513, 3.5310, 10.0325 Hz (the frequency equation of an Euler-Bernoulli cantilever with a point tip mass);
- a pendulum from joint parts (a body on a revolute joint under gravity: index 2) against its
  small-angle frequency;
- the rigid four-bar linearised at a configuration against central differences of time simulations;
- a wheel driven against viscous friction: a steady state that keeps its angle moving;
- the electrical plugin's RLC step scene, whose source input is its waveform's offset.
"""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import bondflow.scenes as scenes
from bondflow.analysis import linearize, modes, steady_state
from bondflow.cli import main
from bondflow.solver import solve

ROOT = Path(__file__).resolve().parents[2]
LOCKED = ROOT / "examples" / "rotating_beam" / "rotating_beam_locked.toml"
#: exact natural frequencies of the clamped cantilever with tip mass [Hz] (the frequency equation of an Euler-Bernoulli cantilever with a point tip mass)
CANTILEVER_HZ = np.array([0.5513, 3.5310, 10.0325])


def run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        code = main(list(argv))
    return code, out.getvalue()


def test_locked_cantilever_frequencies_by_bondflow_modes(tmp_path):
    code, text = run("modes", str(LOCKED), "--count", "3", "-o", str(tmp_path))
    assert code == 0, text
    rows = np.genfromtxt(tmp_path / "rotating_beam_locked_modes.csv", delimiter=",", names=True)
    err = rows["f_n_Hz"] / CANTILEVER_HZ - 1
    # the frequency equation of an Euler-Bernoulli cantilever with a point tip mass: within 0.5 %
    # (measured: +0.009 %, +0.001 %, +0.019 %: ten consistent-mass elements converge from above)
    assert np.all(np.abs(err) < 0.005), rows["f_n_Hz"]
    assert np.all(err > 0)
    assert np.allclose(rows["zeta"], 0.0, atol=1e-9)  # no damping effect: undamped modes
    # the zero modes of the velocity formulation (each element's own copy of its node coordinates) are
    # counted and left out; 5 of them are positions nothing depends on (hub.x, hub.y, tip.x, tip.y, kick.W)
    assert "36 zero modes below 1e-06 Hz left out (5 of them positions nothing depends on)" in text
    pytest.importorskip("matplotlib")
    assert (tmp_path / "rotating_beam_locked_shapes.png").stat().st_size > 20_000


def test_locked_cantilever_by_shift_invert_agrees_with_the_dense_way():
    scene = scenes.load(LOCKED)
    lin = linearize(scene)
    dense, sparse = modes(lin, count=4, method="dense"), modes(lin, count=4, method="sparse")
    assert np.allclose(sparse.frequency_hz, dense.frequency_hz, rtol=1e-8)  # measured: 1.5e-9 (the 4th)
    # the first shape is the first bending mode: the tip's lateral velocity leads, the root does not move
    tip = dense.shape(0, ["tip.vy", "beam.e1.v1"])
    assert abs(tip["tip.vy"]) > 0.9 and abs(tip["beam.e1.v1"]) < 1e-9


@pytest.mark.slow
def test_the_locked_scenes_free_vibration_is_a_sum_of_its_modes():
    # the scene's run (a 1 N tip pulse at t = 50 ms, then free vibration of 1.4 cm at the tip) against the
    # modes of its linearisation: after the pulse, tip.y is a sum of sines at the six lowest frequencies
    scene = scenes.load(LOCKED)
    f = modes(scene, count=6).frequency_hz
    res = scene.run(t_end=4.0)
    assert res.status == "success", res.message
    after = res.t > 0.15
    t, y = res.t[after], res["tip.y"][after]

    def misfit(freqs: np.ndarray) -> float:
        basis = np.column_stack([g(2 * np.pi * fk * t) for fk in freqs for g in (np.cos, np.sin)])
        c, *_ = np.linalg.lstsq(basis, y, rcond=None)
        return float(np.sqrt(np.mean((y - basis @ c) ** 2) / np.mean(y ** 2)))

    # measured: 7.4e-4 of the rms at the modes' frequencies (the run's rtol is 1e-4), 1.8e-2 at 0.5 % off
    assert misfit(f) < 5e-3
    assert misfit(f * 1.005) > 4 * misfit(f)


def test_free_hub_rotation_is_a_zero_mode_and_both_ways_agree():
    # the hub turns freely: its angle and speed form a Jordan block at zero, which LAPACK computes as
    # +-7e-5 rad/s; the dense way counts it by rank (zero_multiplicity), the sparse one by size, and the
    # shift-invert Ritz values near it are refined (they were 2e-5 off without)
    lin = linearize(scenes.load(ROOT / "examples" / "rotating_beam" / "rotating_beam.toml"))
    dense, sparse = modes(lin, count=10, method="dense"), modes(lin, count=10, method="sparse")
    # against scipy.linalg.eig of the whole pencil (QZ): 1.3021976, 3.83395467, 10.15601208, 19.97265457 Hz
    assert np.allclose(dense.frequency_hz[:4], [1.3021976, 3.83395467, 10.15601208, 19.97265457], rtol=1e-7)
    # measured: 3e-12 over the ten (before the second shift and the refinement: 1e-3 on the 7th)
    assert len(sparse) == 10 and np.allclose(sparse.frequency_hz, dense.frequency_hz, rtol=1e-9)
    # one more zero mode than the locked hub's 36 (the rotation's pair, less the hub's angle, which is free
    # at rest and deflated with the other positions nothing depends on); the sparse way counts those it
    # meets, at most as many
    assert dense.n_zero == 37 and 6 < sparse.n_zero <= 37


PENDULUM = """
[scene]
name = "pendulum"
[components]
bob = { type = "Body", points = { pivot = [0.0, 0.5] }, m = "2 kg", J = "0.1 kg*m^2", x = "0 m", y = "-0.5 m", effects = ["gravity"] }
ground = { type = "Ground" }
pin = { type = "Revolute" }
[connections]
nodes = { top = ["ground.port", "pin.a"], hang = ["pin.b", "bob.pivot"] }
[simulation]
t_end = "2 s"
"""


def test_pendulum_from_joint_parts_has_its_small_angle_frequency():
    scene = scenes.loads(PENDULUM)
    dae = scene.compile()
    assert dae.index == 2  # the pin's velocity constraint and its reaction force
    m_, J_, d, g = 2.0, 0.1, 0.5, 9.81
    w = math.sqrt(m_ * g * d / (J_ + m_ * d * d))  # a compound pendulum about its pivot: 4.0435 rad/s
    for method in ("dense", "sparse"):
        md = modes(scene, count=3, method=method)
        assert len(md) == 1, md  # one oscillation; x and y (nothing depends on them) are zero modes
        assert md.frequency_hz[0] == pytest.approx(w / (2 * math.pi), rel=1e-10)
        assert md.damping[0] == pytest.approx(0.0, abs=1e-9)
    ss = linearize(scene, inputs=["bob.gy"], outputs=["bob.theta", "pin.b.Fy"]).state_space()
    assert set(ss.states) == {"bob.w", "bob.theta", "bob.x", "bob.y"}  # vx, vy are solved from the pin
    # a change of gravity moves the pin's reaction by m dg at once and leaves the hanging bob at rest
    assert abs(ss.D[1, 0]) == pytest.approx(m_, rel=1e-12) and np.allclose(ss.B, 0.0)


def test_pendulum_steady_state_from_a_displaced_start():
    scene = scenes.loads(PENDULUM)
    dae = scene.compile()
    y = dae.y0.copy()
    i, s = dae.lookup("bob.theta")
    y[i] = s * 0.3  # turned by 0.3 rad: not at rest
    pt = steady_state(dae, y=y)
    assert abs(pt.y[i]) < 1e-12  # back to hanging straight down (theta = 0)
    assert set(pt.moving) == set()


def fourbar(T0: float = 0.0):
    text = (ROOT / "examples" / "fourbar" / "fourbar_rigid.toml").read_text()
    old = 'drive = { type = "Torque", expr = "T0*(1 - exp(-(t/tau)**2))", T0 = 0.01, tau = 1.0 }'
    assert old in text
    return scenes.loads(text.replace(old, f'drive = {{ type = "Torque", expr = "T0", T0 = {T0} }}'))


def test_rigid_fourbar_linearisation_matches_finite_differences_of_a_time_simulation():
    # at rest in the scene's configuration (crank along +x, no load): an equilibrium without gravity
    scene = fourbar()
    outs = ["crank.theta", "follower.theta", "rod.w"]
    ss = linearize(scene, inputs=["drive.T0"], outputs=outs).state_space()
    assert len(ss.states) == 11  # one degree of freedom (crank.w, crank.theta) and the free positions
    tau = 1.0
    k = len(ss.states)
    M = np.zeros((k + 1, k + 1))
    M[:k, :k], M[:k, k:] = ss.A, ss.B
    linear = (ss.C @ sla.expm(M * tau)[:k, k:]).ravel()  # the response at tau to a unit torque step
    dae = scene.dae
    eps = 1e-4  # N m: the central difference's error is O(eps^2) of the O(1) response
    ends = []
    for T in (eps, -eps):
        dae.set_param("drive.T0", T)
        res = solve(dae, tau, rtol=1e-10, atol=1e-12, t_eval=[tau])
        assert res.status == "success", res.message
        ends.append(np.array([res[name][-1] for name in outs]))
    dae.set_param("drive.T0", 0.0)
    fd = (ends[0] - ends[1]) / (2 * eps)
    # measured: 3e-7 relative (the solver's tolerance over the differences)
    assert np.allclose(fd, linear, rtol=1e-5, atol=0), (fd, linear)
    assert linear[0] > 0 and linear[1] < 0  # the crank turns with the torque, the follower the other way


WHEEL = """
[scene]
name = "wheel"
[components]
wheel = { type = "Body", points = { c = [0.0, 0.0] }, m = "2 kg", J = "0.1 kg*m^2" }
ground = { type = "Ground" }
axle = { type = "Revolute", effects = ["friction"], c = "0.05 N*m*s/rad" }
drive = { type = "Torque", expr = "T0", T0 = 0.2 }
[connections]
nodes = { fixed = ["ground.port", "axle.a"], shaft = ["axle.b", "wheel.c", "drive.port"] }
"""


def test_steady_state_keeps_a_driven_wheel_turning():
    scene = scenes.loads(WHEEL)
    dae = scene.compile()
    pt = steady_state(dae)
    i, s = dae.lookup("wheel.w")
    assert s * pt.y[i] == pytest.approx(0.2 / 0.05, rel=1e-12)  # T / c = 4 rad/s
    assert "wheel.theta" in pt.moving and pt.yp[dae.lookup("wheel.theta")[0]] == pytest.approx(4.0, rel=1e-12)
    lin = linearize(scene, inputs=["drive"], outputs=["wheel.w"], at=pt)
    assert lin.inputs[0].name == "drive.T0"
    md = modes(lin, count=2)
    assert len(md) == 1 and md.eigenvalues[0].real == pytest.approx(-0.05 / 0.1, rel=1e-12)  # -c / J
    f = np.array([0.01, 1.0])
    assert np.allclose(lin.frequency_response(f).response(), 1 / (0.1 * 2j * np.pi * f + 0.05), rtol=1e-12)


def test_electrical_rlc_scene_source_input_is_its_offset():
    scene = scenes.load(ROOT / "plugins" / "electrical" / "examples" / "rlc_step.toml")
    ss = linearize(scene, inputs=["src"], outputs=["c.v", "P_r"]).state_space()
    assert ss.inputs[0].name == "src.offset" and ss.inputs[0].unit == "V"
    assert np.allclose(np.sort_complex(ss.eigenvalues()), [-2 - 4j, -2 + 4j], atol=1e-12)
    f = np.array([0.1, 0.7, 3.0])
    s = 2j * np.pi * f
    assert np.allclose(ss.frequency_response(f).response("c.v"), 1 / (0.05 * s ** 2 + 0.2 * s + 1), rtol=1e-12)
    assert ss.outputs[1].unit == "W"
