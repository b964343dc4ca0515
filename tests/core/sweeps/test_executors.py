"""The processes and dask executors give the serial results (within tolerance, not bits: other processes), and
each worker receives the compiled model once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bondflow.scenes as scenes

ROOT = Path(__file__).resolve().parents[3]
MOTOR = ROOT / "examples" / "dc_motor.toml"
VARY = {"Ra.R": "0.5 ohm .. 3 ohm, 6", "La.I": ["5 mH", "20 mH"]}
SUMMARY = {"w": "final(J.port.f)", "i_peak": "peak(La.port.f)"}


@pytest.fixture(scope="module")
def serial():
    return scenes.load(MOTOR).sweep(VARY, executor="serial", summary=SUMMARY, batch="off")


@pytest.mark.parametrize("batch", ["off", "on"])
def test_processes_equal_serial_and_load_the_model_once_per_worker(serial, batch):
    res = scenes.load(MOTOR).sweep(VARY, executor="processes", workers=2, summary=SUMMARY, batch=batch)
    assert res.counts == {"success": 12} and res.executor == "processes (2 workers)"
    np.testing.assert_allclose(res.summary, serial.summary, rtol=2e-5)
    # each worker process that ran members unpickled the context once (on a busy machine one of the two may
    # take all 12)
    assert 1 <= len(set(res.pids)) <= 2 and set(res.loads) == {1}
    assert set(res.stepper) == ({"batch"} if batch == "on" else {"specialised"})


def test_the_optional_packages_are_imported_only_when_asked_for(tmp_path):
    """A serial sweep imports neither dask.distributed nor pandas nor xarray (pint imports dask's core itself
    where it is installed); asking for them without them installed says what to install."""
    import subprocess
    import sys

    code = f"""
import sys
import bondflow.scenes as s
r = s.load({str(MOTOR)!r}).sweep({{"Ra.R": [1.0, 2.0]}}, executor="serial", summary=["final(J.port.f)"])
print(r.counts, sorted(m for m in ("distributed", "pandas", "xarray") if m in sys.modules))
for m in ("distributed", "pandas", "xarray"):
    sys.modules[m] = None  # (as if not installed)
from bondflow.sweeps import DaskExecutor
for call in (lambda: DaskExecutor(), r.to_pandas, r.to_xarray):
    try:
        call()
    except ImportError as exc:
        print(exc)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "core")})
    lines = out.stdout.splitlines()
    assert out.returncode == 0, out.stderr
    assert lines[0] == "{'success': 2} []"
    assert lines[1:] == ['the dask executor needs dask.distributed: pip install "bondflow[dask]"',
                         "SweepResult.to_pandas needs pandas: pip install pandas",
                         "SweepResult.to_xarray needs xarray: pip install xarray"]


def test_a_worker_holds_blas_to_one_thread():
    import subprocess
    import sys

    code = """
from bondflow.sweeps.worker import limit_blas
from threadpoolctl import threadpool_info
limit_blas()
print(sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "core")})
    assert out.returncode == 0 and out.stdout.strip() == "[1]", out.stdout + out.stderr


def test_the_feed_joins_members_into_tasks_of_about_task_s_and_keeps_the_last_ones_short():
    from bondflow.sweeps.executors import TASK_S, Feed
    from bondflow.sweeps.worker import MemberResult, Task

    tasks = [Task(("a",), [(i, {})]) for i in range(400)] + [Task(("b",), [(400, {})]), Task(("a",), [(401, {})])]
    feed = Feed(tasks, workers=2)
    first = [feed.take() for _ in range(4)]
    assert [len(t.members) for t in first] == [1, 1, 1, 1]  # nothing known yet: a member a task
    member_s = TASK_S / 20
    feed.finish([MemberResult(t.members[0][0], "success", "", wall_s=member_s) for t in first])
    sizes, handed, of_b = [], [i for t in first for i, _ in t.members], None
    while feed:
        task = feed.take()
        sizes.append(len(task.members))
        handed += [i for i, _ in task.members]
        if task.key == ("b",):
            of_b = task
    assert handed == list(range(402))  # every member once, in order
    assert sizes[0] == 20  # TASK_S of members at the mean time so far
    assert max(sizes) <= 20 and sizes[-3:] == [1, 1, 1]  # the last tasks short
    assert [i for i, _ in of_b.members] == [400]  # members of another variant are not joined


def test_a_task_on_a_new_thread_gives_its_result_or_raises_its_exception_here():
    import threading

    from bondflow.sweeps.executors import on_new_thread

    assert on_new_thread(lambda a, b: (a + b, threading.current_thread().name), 2, 3) == (5, "bondflow-task")

    def fails():
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        on_new_thread(fails)
