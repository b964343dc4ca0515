"""The refactor policy of docs/solver.md after a Newton failure, observed on every corrector call: a
failure with a matrix that was not made for the current cj (from an earlier step, or made at this
point for an attempt that failed its error test) is answered by the same step with a fresh matrix,
never by a smaller step."""

from __future__ import annotations

from bondflow.solver import bdf as bdf_mod
from bondflow.solver import solve
from bondflow_testset import SliderCrank


def test_a_failure_with_a_matrix_for_another_cj_is_retried_with_a_fresh_one(monkeypatch):
    calls: list[dict] = []
    monkeypatch.setattr(bdf_mod.BDF, "corrector_trace", calls)
    p = SliderCrank()
    res = solve(p, 0.1, rtol=1e-4, atol=1e-4)
    assert res.status == "success", res.message
    not_own = [(c, nxt) for c, nxt in zip(calls, calls[1:])
               if c["status"] == 1 and (c["jcalc"] == 1 or (c["jcalc"] == 0 and c["cj"] != c["cjold"]))]
    for c, nxt in not_own:
        assert nxt["t"] == c["t"] and nxt["cj"] == c["cj"] and nxt["jcalc"] == -1, (c, nxt)
    # exercised, the second case too: a matrix made at this point for an attempt that failed its
    # error test (19 of the 220 failures with a reused matrix in this run)
    assert len(not_own) > 50, len(not_own)
    assert sum(c["jcalc"] == 0 for c, _ in not_own) >= 5
