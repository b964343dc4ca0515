"""The Newton convergence-rate rule of docs/solver.md, observed on every corrector call.

With a matrix from an earlier step (``jcalc == 1``) a first correction may be accepted only on a
rate estimate S that the solver can vouch for:

- index-1 systems: never on a carried S; S starts at 100 (DASSL's value for a new matrix), so a
  one-iteration acceptance means ||delta|| <= 0.33 / 100;
- systems with index-2 variables: on the rate measured in the corrector call just before (same
  matrix, same cj), for one step only; otherwise S = 100 as above.

The checks read the stepper's corrector trace (``BDF.corrector_trace``: S, the Newton iteration
count and the flag of a fresh rate before and after each call), on Robertson (index 1) and the
index-2 pendulum (bondflow_testset).
"""

from __future__ import annotations

import pytest

from bondflow.solver import bdf as bdf_mod
from bondflow.solver import solve
from bondflow_testset import Pendulum, Robertson


def _record_calls(monkeypatch: pytest.MonkeyPatch) -> list[dict]:
    calls: list[dict] = []
    monkeypatch.setattr(bdf_mod.BDF, "corrector_trace", calls)
    return calls


def test_index1_never_accepts_a_first_correction_on_a_carried_rate(monkeypatch):
    calls = _record_calls(monkeypatch)
    res = solve(Robertson(), 4e5, rtol=1e-6, atol=[1e-10, 1e-14, 1e-10])
    assert res.status == "success", res.message
    stale_one = [c for c in calls if c["jcalc"] == 1 and c["status"] == 0 and c["iters"] == 1]
    # the rule has something to refuse: calls with an old matrix that found a measured S in place
    assert sum(c["jcalc"] == 1 and c["s_in"] != 100.0 for c in calls) > 100
    # a one-iteration acceptance with an old matrix was made with S = 100, whatever S was before
    assert all(c["s_out"] == 100.0 for c in stale_one), [c for c in stale_one if c["s_out"] != 100.0][:3]


def test_index2_keeps_a_rate_for_one_step_only(monkeypatch):
    calls = _record_calls(monkeypatch)
    res = solve(Pendulum(), 10.0, rtol=1e-6, atol=1e-6)
    assert res.status == "success", res.message
    carried = 0
    for prev, c in zip(calls, calls[1:]):
        if c["jcalc"] == 1 and c["status"] == 0 and c["iters"] == 1 and c["s_out"] != 100.0:
            carried += 1
            # the S it used was measured by the call just before, with the same cj
            assert prev["measured"] and c["fresh"] and c["cj"] == prev["cj"], (prev, c)
            assert c["s_out"] == prev["s_out"]
            # and is not passed on: the next call must measure its own rate or start at 100
            assert not c["measured"]
    # the rule is exercised (a few hundred such steps on this run)
    assert carried > 50, carried


@pytest.mark.parametrize("problem, t_end, atol", [(Pendulum, 10.0, 1e-6), (Robertson, 4e5, [1e-10, 1e-14, 1e-10])])
def test_a_matrix_from_an_earlier_step_must_converge_fast(monkeypatch, problem, t_end, atol):
    """With a matrix from an earlier step a Newton iteration is accepted on a measured rate only if
    the rate is at most STALE_MAX_RATE (0.5: S = rate / (1 - rate) <= 1); a slower one is refused,
    and the next corrector call redoes the step with a fresh matrix."""
    calls = _record_calls(monkeypatch)
    res = solve(problem(), t_end, rtol=1e-6, atol=atol)
    assert res.status == "success", res.message
    stale = [c for c in calls if c["jcalc"] == 1 and c["status"] == 0 and c["measured"]]
    assert stale and all(c["s_out"] <= 1.0 for c in stale), [c for c in stale if c["s_out"] > 1.0][:3]
    refused = [(c, nxt) for c, nxt in zip(calls, calls[1:])
               if c["why"].startswith("slow with a matrix from an earlier step")]
    for c, nxt in refused:
        assert c["status"] == 1 and c["jcalc"] == 1 and nxt["jcalc"] == -1, (c, nxt)
    if problem is Pendulum:  # the rule is exercised on the index-2 pendulum (it never fires on Robertson)
        assert len(refused) >= 3, len(refused)
