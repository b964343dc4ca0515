"""Sweeps of scenes that need the shipped plugins: a registered word model's parameter (structural), a model with
events (not batched: one run per member)."""

from __future__ import annotations

from pathlib import Path


import bondflow.scenes as scenes
from bondflow.solver.batch import batchable

ROOT = Path(__file__).resolve().parents[2]





def test_a_model_with_events_falls_back_to_one_run_per_member():
    scene = scenes.load(ROOT / "plugins" / "electrical" / "examples" / "half_wave_rectifier.toml")
    assert "event" in batchable(scene.compile())
    res = scene.sweep({"load.R": ["500 ohm", "1 kohm"]}, executor="serial", batch="on", t_end=0.01)
    assert res.counts == {"success": 2} and "batch" not in set(res.stepper)
