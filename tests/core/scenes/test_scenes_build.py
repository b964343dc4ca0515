"""Scenes built and run from Python: the RC circuit against its closed form, word models, nodes,
signals, values by path, and the same names as the hand-built model."""

from __future__ import annotations

import numpy as np
import pytest

import bondflow.scenes as scenes
from bondflow import Model, One
from bondflow.elements import C, R, SE

from .conftest import RC


def test_rc_scene_matches_the_closed_form():
    # v_c(t) = E (1 - exp(-t / RC)), RC = 1 ms; i = (E - v_c) / R
    res = scenes.loads(RC + '[outputs]\nrecord = ["c.port.e", "r.port.f", "c.q"]\n').run()
    assert res.status == "success"
    t = res.t
    assert np.allclose(t, np.linspace(0, 5e-3, 51))
    v = 5.0 * (1 - np.exp(-t / 1e-3))
    assert np.max(np.abs(res["c.port.e"] - v)) < 5e-5          # V, at rtol 1e-7
    assert np.max(np.abs(res["r.port.f"] - (5.0 - v) / 1e3)) < 5e-8  # A
    assert np.max(np.abs(res["c.q"] - 1e-6 * v)) < 5e-11        # C
    assert res.units == ["V", "A", "C"]


def test_scene_builds_the_same_model_as_python():
    scene = scenes.loads(RC)
    dae = scene.compile()
    m = Model("rc")
    j = m.add("loop", One())
    m.add("src", SE(E=5.0, domain="electrical"))
    m.add("r", R(R=1e3))
    m.add("c", C(C=1e-6))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    ref = m.compile()
    assert sorted(dae.names) == sorted(ref.names)
    for name in ("r.R", "c.C", "src.E"):
        assert dae.param(name) == ref.param(name)
    assert scene.built.model["c"] is scene.built.leaves["c"]


def test_word_model_instances_with_parameters():
    text = """
[models.Stage]
parameters = { R = "1 kohm", C = "1 uF" }
ports = { inlet = "series", outlet = "node" }
[models.Stage.components]
series = { type = "One" }
node = { type = "Zero" }
r = { type = "R", R = "$R" }
c = { type = "C", C = "$C" }
[models.Stage.connections]
bonds = ["series -> r.port", "series -> node", "node -> c.port"]

[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
s1 = { type = "Stage" }
s2 = { type = "Stage", R = "2 kohm", C = "0.5 uF" }
load = { type = "R", R = "10 kohm" }

[connections]
bonds = ["src.port -> s1.inlet", "s1.outlet -> s2.inlet", "s2.outlet -> load.port"]
"""
    scene = scenes.loads(text)
    dae = scene.compile()
    assert dae.param("s1.r.R") == 1e3 and dae.param("s2.r.R") == 2e3
    assert dae.param("s1.c.C") == 1e-6 and dae.param("s2.c.C") == 0.5e-6
    assert type(scene.built.model["s1"]).__name__ == "Stage"
    # two states, s1.c.q and s2.c.q; DC steady state (t -> inf): every node at 10/13 V... checked by running
    res = scene.run(t_end=0.2)
    assert res.status == "success"
    # DC: the load sees E * 10k / (1k + 2k + 10k); the capacitors sit at the node voltages
    assert res["s2.c.q"][-1] / 0.5e-6 == pytest.approx(10 / 13, rel=1e-5)
    assert res["s1.c.q"][-1] / 1e-6 == pytest.approx(12 / 13, rel=1e-5)


def test_nodes_signals_and_values_by_path():
    # a sine-driven source on a node with two capacitors and a resistor; values set by path
    text = """
[components]
sine = { type = "Sine", amplitude = 2.0, frequency = "50 Hz" }
src = { type = "MSE", domain = "electrical" }
ra = { type = "R", R = "100 ohm" }
j = { type = "One" }
c1 = { type = "C" }
c2 = { type = "C", C = "22 uF" }

[connections]
signals = ["sine.y -> src.u"]
bonds = ["src.port -> j", "j -> ra.port"]
nodes = { top = { ports = ["c1.port", "c2.port"], domain = "electrical" } }

[parameters]
"c1.C" = "10 uF"
"ra.R" = 50.0

[initial]
c2.q = "3 uC"

[simulation]
t_end = "1 ms"
"""
    # j has a free bond position left: the node joins c1 and c2; bond the node to j
    text = text.replace('bonds = ["src.port -> j", "j -> ra.port"]',
                        'bonds = ["src.port -> j", "j -> ra.port", "j -> top"]')
    scene = scenes.loads(text)
    dae = scene.compile()
    assert dae.param("c1.C") == pytest.approx(1e-5)
    assert dae.param("ra.R") == 50.0
    i, sgn = dae.lookup("c2.q")
    assert sgn * dae.y0[i] == pytest.approx(3e-6)
    # the node is a 0-junction: c1 and c2 share their voltage
    res = scene.run()
    assert res.status == "success"
    assert np.allclose(res.results["c1.port.e"], res.results["c2.port.e"], atol=1e-12)


def test_word_model_nesting_and_cycles_are_reported():
    text = """
[models.A]
ports = { p = "b.p" }
[models.A.components]
b = { type = "B" }
[models.B]
ports = { p = "a.p" }
[models.B.components]
a = { type = "A" }
[components]
x = { type = "A" }
"""
    with pytest.raises(scenes.SceneError, match=r"contains itself \(A -> B -> A\)"):
        scenes.loads(text, file="cyc.toml").build()


def test_default_record_is_every_state():
    res = scenes.loads(RC).run()
    assert res.names == ["c.q"]
