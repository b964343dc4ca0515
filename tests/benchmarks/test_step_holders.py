"""benchmarks.flexible_problems.step_holders: every accepted step counted once, in its phase, with the
variable that held it."""

from __future__ import annotations

import pytest

from benchmarks.flexible_problems import step_holders
from tests.solver.problems import Oscillator


def test_the_phases_count_every_step_and_name_the_variables_that_held_them():
    d = step_holders(Oscillator(w=3.0), 4.0, (1.0, 2.5), rtol=1e-6, atol=1e-8)
    assert d["status"] == "success" and d["t_reached"] == 4.0
    assert [(p["from"], p["to"]) for p in d["phases"]] == [(0.0, 1.0), (1.0, 2.5), (2.5, 4.0)]
    assert sum(p["steps"] for p in d["phases"]) == d["steps"]
    names = set(Oscillator().names)
    for part in (d, *d["phases"]):
        assert part["limiting"] and {n for n, _ in part["limiting"]} <= names
        assert sum(share for _, share in part["limiting"]) == pytest.approx(1.0)
    assert d["residual_s"] > 0 and "filter_pass_s" not in d  # (no filter on this run)
    assert d["result"].t[-1] == 4.0
