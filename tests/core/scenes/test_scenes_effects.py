"""Effects: only the equations and variables of the selected effects are generated."""

from __future__ import annotations

import numpy as np
import pytest

import bondflow.scenes as scenes

SCENE = """
[components]
src = {{ type = "SE", E = "1 V", domain = "electrical" }}
j = {{ type = "One" }}
r = {{ type = "R", R = "1 kohm" }}
c = {{ type = "LeakyC", C = "1 uF"{extra} }}

[connections]
bonds = ["src.port -> j", "j -> r.port", "j -> c.port"]
{tail}
[simulation]
t_end = "20 ms"
rtol = 1e-8
atol = 1e-12
"""


def scene(extra: str = "", tail: str = "") -> scenes.Scene:
    return scenes.loads(SCENE.format(extra=extra, tail=tail), file="leaky.toml")


def test_effect_off_removes_its_equation_and_variable(leaky_plugin):
    off = scene().compile()
    on = scene(', R_leak = "1 kohm", effects = ["leakage"]').compile()
    assert on.n == off.n + 1
    assert "c.i_leak" in on.names and "c.i_leak" not in off.names
    with pytest.raises(KeyError):
        off.param("c.R_leak")
    assert on.param("c.R_leak") == 1e3
    rows_on = [on.equation_owner(r) for r in range(on.n)]
    rows_off = [off.equation_owner(r) for r in range(off.n)]
    assert sum("i_leak" in x for x in rows_on) == 2   # q' = f - i_leak and i_leak = e / R_leak
    assert not any("i_leak" in x for x in rows_off)


def test_leakage_changes_the_steady_state_as_a_divider(leaky_plugin):
    # with leakage, the capacitor ends at E * R_leak / (R + R_leak) = 0.5 V; without, at E = 1 V
    on = scene(', R_leak = "1 kohm", effects = ["leakage"]').run()
    off = scene().run()
    assert on.results["c.port.e"][-1] == pytest.approx(0.5, rel=1e-6)
    assert off.results["c.port.e"][-1] == pytest.approx(1.0, rel=1e-6)
    # time constant with leakage: R C || -> (R R_leak / (R + R_leak)) C = 0.5 ms
    t = on.results.t
    v = on.results["c.port.e"]
    mask = t > 0
    assert np.max(np.abs(v[mask] - 0.5 * (1 - np.exp(-t[mask] / 0.5e-3)))) < 1e-5


def test_scene_wide_effects_and_component_overrides(leaky_plugin):
    tail = '\n[parameters]\n"c.R_leak" = "2 kohm"\n\n[effects]\non = ["leakage"]\n'
    dae = scene(tail=tail).compile()
    assert "c.i_leak" in dae.names
    # the component's own list wins over the scene's
    dae = scene(', effects = []', tail='\n[effects]\non = ["leakage"]\n').compile()
    assert "c.i_leak" not in dae.names
    # and { off = [...] } removes it
    dae = scene(', effects = { off = ["leakage"] }', tail='\n[effects]\non = ["leakage"]\n').compile()
    assert "c.i_leak" not in dae.names


def test_effect_parameter_given_while_the_effect_is_off(leaky_plugin):
    with pytest.raises(scenes.SceneError) as info:
        scene(', R_leak = "1 kohm"').build()
    msg = str(info.value)
    assert msg.startswith("leaky.toml:6:")
    assert "'R_leak' belongs to the effect 'leakage', which is off" in msg


def test_missing_parameter_of_an_effect(leaky_plugin):
    with pytest.raises(scenes.SceneError) as info:
        scene(', effects = ["leakage"]').compile()
    msg = str(info.value)
    assert msg.startswith("leaky.toml:6:")
    assert "parameter R_leak has no default and was not given (expected a value in V/A)" in msg


def test_effects_in_word_model_instances(leaky_plugin):
    text = """
[models.Cell]
ports = { p = "c.port" }
[models.Cell.components]
c = { type = "LeakyC", C = "1 uF", R_leak = "1 kohm" }

[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
j = { type = "One" }
r = { type = "R", R = "1 kohm" }
cell = { type = "Cell", effects = { on = ["leakage"] } }

[connections]
bonds = ["src.port -> j", "j -> r.port", "j -> cell.p"]
"""
    dae = scenes.loads(text).compile()
    assert "cell.c.i_leak" in dae.names
    bad = text.replace('on = ["leakage"]', 'on = ["leakge"]')
    with pytest.raises(scenes.SceneError, match=r"<scene>:11: instance 'cell': effect 'leakge' is offered by no "
                                                r"component in it \(did you mean 'leakage'\?\)"):
        scenes.loads(bad).compile()
