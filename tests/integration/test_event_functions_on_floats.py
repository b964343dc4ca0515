"""A compiled model's event functions on lists of floats (DAE protocol item 12, what the solver reads
after every step) are its event functions. Integration test: the model's events come from a plugin
component (the ball's contact)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import bondflow.scenes as scenes

ROOT = Path(__file__).resolve().parents[2]


def test_a_compiled_models_event_functions_on_lists_are_its_event_functions():
    dae = scenes.load(ROOT / "plugins/mechanical/examples/bouncing_ball.toml").compile()
    assert dae.n_events and dae._on_floats()  # (the generated float code, not the grouped kernels)
    rng = np.random.default_rng(3)
    for _ in range(3):
        y = dae.y0 + rng.standard_normal(dae.n)
        yp = dae.yp0 + rng.standard_normal(dae.n)
        g = dae.events_floats(0.1, y.tolist(), yp.tolist())
        # (events on arrays calls the same generated function on their lists: identical)
        assert isinstance(g, list) and g == dae.events(0.1, y, yp).tolist()
