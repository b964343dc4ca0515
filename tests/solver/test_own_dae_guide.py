"""docs/own-dae.md: its ```python blocks run in order in one namespace (as tests/core/scenes/test_scenes_docs.py
runs the user guide's), and what they claim is checked against the published references."""

from __future__ import annotations

import contextlib
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
GUIDE = ROOT / "docs" / "own-dae.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


@pytest.fixture(scope="module")
def guide():
    text = GUIDE.read_text(encoding="utf-8")
    namespace: dict = {"__name__": "own_dae_guide"}
    out = io.StringIO()
    ran = 0
    with contextlib.redirect_stdout(out):
        for m in FENCE.finditer(text):
            line = text[:m.start()].count("\n") + 1
            assert m.group(1) == "python", f"docs/own-dae.md:{line}: only python blocks are run, got {m.group(1)!r}"
            exec(compile(m.group(2), f"docs/own-dae.md:{line}", "exec"), namespace)  # noqa: S102 - the guide's code
            ran += 1
    assert ran >= 5
    return namespace, out.getvalue().splitlines()


def test_robertson_residual_only_and_analytic(guide):
    ns, _ = guide
    rob, exact = ns["rob"], ns["exact"]
    assert rob.status == "success" and exact.status == "success"
    # the published 5.2083451767987e-08 at t = 4e10; 1e-4: the global error at rtol 1e-8 is ~7e-6 relative
    assert abs(rob["y1"][-1] - 5.2083451767987e-08) < 1e-4 * 5.2083451767987e-08
    assert abs(exact["y1"][-1] - rob["y1"][-1]) < 1e-4 * 5.2083451767987e-08
    assert rob.stats["jacobian"].startswith("difference quotients: 3 + 1 column groups")
    assert exact.stats["jacobian"] == "analytic" and exact.stats["nre_jacobian"] == 0
    assert abs(exact.stats["steps"] - rob.stats["steps"]) <= 0.1 * exact.stats["steps"]


def test_pendulum_index2(guide):
    ns, out = guide
    pend = ns["pend"]
    assert pend.status == "success"
    assert abs(pend["x"][-1] - 0.2750874625762502) < 1e-5
    assert abs(pend["lambda"][-1] - 28.294567206066137) < 1e-3
    assert ns["drift"] < 1e-6
    assert "t = 0: changed v' 0 -> -9.81" in out
    assert "failed" in out  # the index-3 form does not run through


def test_bouncing_ball_event_times(guide):
    ns, _ = guide
    ball = ns["ball"]
    g, e = 9.81, 0.8
    t1 = math.sqrt(2 * 1.0 / g)
    expected = [t1, t1 + 2 * e * g * t1 / g, t1 + 2 * (e + e * e) * g * t1 / g]
    assert ball.status == "success" and len(ball.events) == 3
    assert np.allclose([ev.t for ev in ball.events], expected, rtol=0, atol=1e-6)
    assert all(ev.names == ["ground"] and ev.message == "bounce" for ev in ball.events)


def test_the_guide_is_linked_and_short():
    assert "own-dae.md" in (ROOT / "docs" / "user-guide.md").read_text(encoding="utf-8")
    assert "docs/own-dae.md" in (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(GUIDE.read_bytes()) < 11_000
