"""The timing harness (benchmarks/timing.py): fresh processes, paired and alternating rounds."""

from __future__ import annotations

import os
from typing import Any

import pytest

from benchmarks.timing import Job, Policy, Runner, alternate, paired_ratios, round_order, summary


def test_two_jobs_alternate_and_more_take_every_position():
    assert [round_order(["a", "b"], r) for r in range(4)] == [["a", "b"], ["b", "a"], ["a", "b"], ["b", "a"]]
    keys = ["a", "b", "c"]
    orders = [round_order(keys, r) for r in range(3)]
    for k in keys:  # each job once in each position over len(keys) rounds
        assert sorted(o.index(k) for o in orders) == [0, 1, 2]


class FakeRunner:
    """A runner that records the order it is asked in and returns made-up bests."""

    def __init__(self, bests: dict[str, list[float]]):
        self.bests, self.calls = bests, []

    def run(self, job: Job, policy: Policy | None = None) -> dict[str, Any]:
        self.calls.append(job.key)
        best = self.bests[job.key][sum(1 for c in self.calls if c == job.key) - 1]
        return {"key": job.key, "best": best, "walls": [best], "warmup": best, "repeats": 2, "pid": len(self.calls),
                "fields": {"steps": 10, "success": True}, "same": True, "load1_start": 1.0, "load1_end": 1.0}


def test_rounds_pair_every_job_and_a_stopped_job_leaves_the_later_rounds():
    jobs = [Job("a", "x:y"), Job("b", "x:y"), Job("c", "x:y")]
    runner = FakeRunner({"a": [1.0, 2.0, 3.0], "b": [2.0, 2.0, 6.0], "c": [9.0]})
    res = alternate(jobs, 3, runner, stop=lambda job, r: r["best"] > 5.0)
    # c ran once (over the limit), a and b in every round, each round in its rotated order
    assert runner.calls == ["a", "b", "c", "b", "a", "a", "b"]
    assert [r["round"] for r in res["a"]] == [0, 1, 2] and [r["round"] for r in res["c"]] == [0]
    assert paired_ratios(res["a"], res["b"]) == [0.5, 1.0, 0.5]
    s = summary(res["a"])
    assert s["wall"] == 2.0 and s["walls"] == [1.0, 2.0, 3.0] and s["best"] == 1.0 and s["same"]
    with pytest.raises(ValueError, match="unique"):
        alternate([Job("a", "x:y"), Job("a", "x:y")], 1, runner)


def test_the_policy_times_quick_solves_more_often_and_a_long_warm_up_is_the_measurement():
    p = Policy(min_repeats=2, max_repeats=5, process_budget=0.5, long_run=1.0)
    assert p.repeats(0.001) == 5 and p.repeats(0.2) == 3 and p.repeats(0.6) == 2 and p.repeats(1.5) == 0


@pytest.mark.parametrize("mode", ["fork", "spawn"])
def test_every_run_is_a_fresh_process_of_its_own(mode):
    jobs = [Job("a", "benchmarks.timing:spin", {"n": 2000}), Job("b", "benchmarks.timing:spin", {"n": 4000},
                                                                   single_thread_blas=True)]
    with Runner(mode, preload=["benchmarks.timing"]) as runner:
        res = alternate(jobs, 2, runner)
    runs = res["a"] + res["b"]
    pids = [r["pid"] for r in runs]
    assert len(set(pids)) == 4 and os.getpid() not in pids
    for r in runs:
        assert "error" not in r, r.get("error")
        assert r["mode"] == mode and r["repeats"] == 5 and r["best"] == min(r["walls"])
        assert r["fields"]["pid"] == r["pid"] and r["same"]
    assert [r["round"] for r in res["b"]] == [0, 1]


def test_a_failing_job_is_reported_not_raised():
    with Runner("fork", preload=["benchmarks.timing"]) as runner:
        res = runner.run(Job("x", "benchmarks.timing:no_such_function"))
    assert "AttributeError" in res["error"] and "no_such_function" in res["error"]
    assert summary([res | {"round": 0}])["error"]
