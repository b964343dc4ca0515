"""The example scenes run through the scene loader and match their stated analytic values."""

import math
from pathlib import Path

import numpy as np
import pytest

from bondflow import scenes

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_belt_scene_period():
    result = scenes.load(EXAMPLES / "belt_stick_slip.toml").run()
    assert result.status == "success", result.message
    breakaways = [e.t for e in result.results.events if e.which == [1]]
    w = 10.0
    period = (math.pi + 2 * math.atan2(0.1 / w, 0.01)) / w + 2 * 1.0 / (100 * 0.1)
    assert np.allclose(np.diff(breakaways), period, rtol=0, atol=1e-7)
    assert breakaways[0] == pytest.approx(0.2, abs=1e-7)


def test_bouncing_ball_scene_impact_times():
    result = scenes.load(EXAMPLES / "bouncing_ball.toml").run()
    assert result.status == "success", result.message
    impacts = [e.t for e in result.results.events if e.which == [0]]
    g, e = 9.80665, 0.8
    v0, t1 = math.sqrt(2 * g), math.sqrt(2 / g)
    expected = [t1 + sum(2 * e ** j * v0 / g for j in range(1, k + 1)) + 1e-9 * k for k in range(len(impacts))]
    assert len(impacts) >= 5
    assert np.allclose(impacts, expected, rtol=0, atol=1e-7)
