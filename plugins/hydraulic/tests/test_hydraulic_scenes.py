"""The example scenes run through the scene loader and match their stated analytic values."""

from pathlib import Path

import numpy as np
import pytest

from bondflow import scenes

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_relief_valve_scene_cracks_at_the_set_pressure():
    result = scenes.load(EXAMPLES / "relief_valve.toml").run()
    assert result.status == "success", result.message
    Q, V, beta, p_set, G = 1e-4, 2e-4, 1.5e9, 1e7, 2e-9
    assert result.results.events[0].t == pytest.approx(p_set * V / (beta * Q), rel=1e-7)
    assert result["line.port.e"][-1] == pytest.approx(p_set + Q / G, rel=1e-6)


def test_cylinder_lift_scene_speed_and_pressure():
    result = scenes.load(EXAMPLES / "cylinder_lift.toml").run()
    assert result.status == "success", result.message
    Q, A, F = 2e-4, 2e-3, 1e4
    assert np.allclose(result["load.v"][1:], Q / A, rtol=1e-9)
    assert np.allclose(result["cyl.a.e"], F / A, rtol=1e-7)
    assert result["cyl.x"][-1] == pytest.approx(Q / A * 1.0, rel=1e-9)
