"""Where a sweep's tasks run: in this process, in worker processes on this machine, or on a Dask cluster.

Every executor takes the pickled :class:`~.worker.Context` once and hands each worker a copy once (not
once per member), then runs :class:`~.worker.Task` s and calls back with their results as they finish:

* :class:`SerialExecutor` (``serial``): in this process, in order;
* :class:`ProcessExecutor` (``processes``, the default): one worker process per core
  (``os.process_cpu_count()``), started by ``fork`` on Linux when this process has a single Python thread,
  by ``forkserver`` when it has more (a fresh process forked from a server that imported bondflow once:
  no lock that another thread held at the fork is inherited, as it could be from a process running a Dask
  client), and by ``spawn`` elsewhere (``forkserver`` and ``spawn`` import the main script again in each
  worker, so a script needs the ``if __name__ == "__main__":`` guard there, as for any multiprocessing);
  the context travels in the pool's ``initializer`` arguments, each worker unpickles it once, holds BLAS
  to one thread (threadpoolctl) and ignores SIGINT, so that a Ctrl-C in the terminal is the parent's to
  handle;
* :class:`DaskExecutor` (``dask``): ``dask.distributed`` (``pip install "bondflow[dask]"``; imported only
  here, only when chosen), on the scheduler at ``--scheduler ADDRESS`` or a LocalCluster of one
  single-threaded worker process per core; the context is ``scatter`` ed to every worker once
  (``broadcast=True``) and each task takes the scattered future, so the workers keep one copy.

Both parallel executors keep two tasks per worker in flight and make them from the members as they go
(:class:`Feed`): one member a task until members have finished, then as many members of one variant as
fill about :data:`TASK_S` seconds at the mean time of a member so far, and never more than a
1/(2 workers) share of what is left, so that the last tasks stay short and the workers finish together.
A round trip of a task costs a Dask scheduler a few milliseconds of the machine's CPU, which on a small
machine the workers share; a quarter-second task makes that about 1 %.

An interrupt (KeyboardInterrupt: Ctrl-C, or SIGTERM / SIGHUP through :mod:`bondflow.scenes.interrupts`)
while tasks run cancels what has not finished, stops the workers and passes through; what finished has
been called back.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from .worker import Context, MemberResult, Task, limit_blas, load_context, run_task

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "DASK_WORKER_CONFIG", "Feed",
           "make_executor", "on_new_thread", "cpu_count"]

Callback = Callable[[list[MemberResult]], None]

TASK_S = 0.25
"""Seconds of members' solver time a task of a parallel executor is made of, once members' times are known."""


def cpu_count() -> int:
    """The cores this process may use."""
    count = getattr(os, "process_cpu_count", None)
    if count is not None:
        return max(1, count() or 1)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class Executor:
    """Runs tasks with a shared context (module docstring). ``workers``: how many run at once."""

    name = "executor"
    workers = 1

    def run(self, ctx: Context, tasks: Sequence[Task], done: Callback) -> None:
        raise NotImplementedError

    def slots(self) -> int:
        """How many tasks run at once (a batched sweep makes one batch for each)."""
        return self.workers

    def describe(self) -> str:
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"


class SerialExecutor(Executor):
    """Everything in this process, in order, on a copy of the context (as a worker has: the members' values
    never reach the scene's own compiled model)."""

    name = "serial"

    def run(self, ctx: Context, tasks: Sequence[Task], done: Callback) -> None:
        if not tasks:
            return
        ctx = load_context(ctx.key, pickle.dumps(ctx, protocol=pickle.HIGHEST_PROTOCOL))
        for task in tasks:
            done(run_task(ctx, task))


class Feed:
    """The tasks of a parallel executor, made as they are handed out (module docstring). ``tasks``: as the
    sweep made them, one member each or batches (handed out as they are); ``workers``: how many run at once."""

    def __init__(self, tasks: Sequence[Task], workers: int):
        self.left = deque(tasks)
        self.workers = max(1, workers)
        self.finished = 0
        self.member_s = 0.0

    def __bool__(self) -> bool:
        return bool(self.left)

    def take(self) -> Task:
        """The next task: the next member joined with those after it of its variant, up to the size above."""
        task = self.left.popleft()
        if task.batch or len(task.members) != 1 or not self.finished:
            return task
        size = min(int(TASK_S * self.finished / max(self.member_s, 1e-9)), len(self.left) // (2 * self.workers))
        members = list(task.members)
        while len(members) < size and self.left and _joins(self.left[0], task):
            members += self.left.popleft().members
        return Task(task.key, members)

    def finish(self, results: Sequence[MemberResult]) -> None:
        """Learn the members' times from a finished task's results."""
        for r in results:
            if r.wall_s > 0 and not r.resumed:
                self.finished += 1
                self.member_s += r.wall_s


def _joins(task: Task, first: Task) -> bool:
    return not task.batch and len(task.members) == 1 and task.key == first.key


# ----- processes -------------------------------------------------------------------------------------
_WORKER_CTX: list[Any] = []


def _init_process(key: str, data: bytes) -> None:
    """A worker process's start: SIGINT ignored (the parent stops the pool), one BLAS thread, the context."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_blas()
    _WORKER_CTX[:] = [load_context(key, data)]


def _process_task(task: Task) -> list[MemberResult]:
    return on_new_thread(run_task, _WORKER_CTX[0], task)


def on_new_thread(fn: Callable[..., Any], *args: Any) -> Any:
    """fn(*args) run on a thread of its own: its result, or its exception raised here.

    CPython keeps a thread's frames in chunks of 16 KiB or more; a call that does not fit in what is left
    of the chunk maps a new one, which is unmapped when the call returns (``_PyThreadState_PushFrame`` and
    ``_PyThreadState_PopFrame`` in CPython's Python/pystate.c). A model's generated residual has a frame of
    one slot per value (11 KiB for the rotating beam). Called from deep in a stack, as a task is in a
    forked worker (the parent's frames at the fork come with it) or in a Dask worker, every call of it maps
    and unmaps a chunk and faults its pages in: eight times the page faults and a tenth of a beam member's
    time. A new thread's frames start at the beginning of its first chunk."""
    out: list[Any] = []

    def call() -> None:
        try:
            out.append((True, fn(*args)))
        except BaseException as exc:  # noqa: BLE001 - raised again on the calling thread
            out.append((False, exc))

    thread = threading.Thread(target=call, name="bondflow-task")
    thread.start()
    thread.join()
    ok, value = out[0]
    if not ok:
        raise value
    return value


def _start_method() -> str:
    """``fork`` on Linux from a process with one Python thread (no lock another thread could hold at the fork;
    nothing to import again: the quickest start, and a script without a ``__main__`` guard works),
    ``forkserver`` on Linux from a process with threads (a Dask client, a GUI), ``spawn`` elsewhere."""
    import multiprocessing as mp

    if not sys.platform.startswith("linux"):
        return "spawn"
    if threading.active_count() == 1 and "fork" in mp.get_all_start_methods():
        return "fork"
    return "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


class ProcessExecutor(Executor):
    """One worker process per core (or ``workers``), started as the module docstring says."""

    name = "processes"

    def __init__(self, workers: int | None = None, start_method: str | None = None):
        self.workers = workers or cpu_count()
        self.start_method = start_method or _start_method()

    def run(self, ctx: Context, tasks: Sequence[Task], done: Callback) -> None:
        import multiprocessing as mp
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
        from concurrent.futures.process import BrokenProcessPool

        if not tasks:
            return
        mpc = mp.get_context(self.start_method)
        if self.start_method == "forkserver":
            mpc.set_forkserver_preload(["bondflow.sweeps.worker", "bondflow.compile", "bondflow.solver"])
        data = pickle.dumps(ctx, protocol=pickle.HIGHEST_PROTOCOL)
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(tasks)), mp_context=mpc,
                                   initializer=_init_process, initargs=(ctx.key, data))
        futures: dict[Any, Task] = {}
        feed = Feed(tasks, self.workers)
        try:
            # a few tasks ahead of the workers, not all: an interrupt then has little to cancel
            while feed or futures:
                while feed and len(futures) < 2 * self.workers:
                    task = feed.take()
                    futures[pool.submit(_process_task, task)] = task
                finished, _ = wait(list(futures), return_when=FIRST_COMPLETED)
                for f in finished:
                    task = futures.pop(f)
                    try:
                        results = f.result()
                    except BrokenProcessPool as exc:
                        done([MemberResult(i, "failed", f"its worker process died ({exc})") for i, _ in task.members])
                        raise _PoolBroken from None
                    feed.finish(results)
                    done(results)
        except _PoolBroken:
            for task in [*futures.values(), *feed.left]:
                done([MemberResult(i, "failed", "not run: a worker process died") for i, _ in task.members])
        except BaseException:
            _stop(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


class _PoolBroken(Exception):
    pass


def _stop(pool: Any) -> None:
    """Cancel what has not started and end the worker processes now (an interrupt)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # (shutdown forgets them)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except (OSError, AttributeError):
            pass
    for p in procs:
        try:
            p.join(timeout=5)
        except (OSError, AttributeError, AssertionError):
            pass


# ----- dask -------------------------------------------------------------------------------------------
#: The dask settings of the workers of the LocalCluster a sweep starts, and the ones to give the workers of a
#: cluster of one's own: no statistical profiler (it samples every thread's stack every 10 ms, and took a
#: third of a worker's time on a sweep's pure-Python members), and the event loop's periodic checks once a
#: second rather than every 20 to 500 ms (each wakes the worker's event loop, which takes the GIL from the
#: member's thread: 4 % of a rotating-beam member's time).
DASK_WORKER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "1s",
}


def _dask_task(key: str, data: bytes, task: Task) -> list[MemberResult]:
    limit_blas()
    return on_new_thread(run_task, load_context(key, data), task)


class DaskExecutor(Executor):
    """dask.distributed on the scheduler at ``address``, or a LocalCluster of ``workers`` single-threaded
    worker processes (one per core by default), made for the sweep and closed after it. ``client``: an
    existing ``distributed.Client`` to use instead (kept open)."""

    name = "dask"

    def __init__(self, address: str | None = None, workers: int | None = None, client: Any = None):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ImportError("the dask executor needs dask.distributed: pip install \"bondflow[dask]\"") from None
        self.address = address
        self.workers = workers or (None if address or client else cpu_count())
        self.client = client

    def describe(self) -> str:
        where = self.address or ("a client's cluster" if self.client is not None else "a LocalCluster")
        return f"dask on {where}" + (f" ({self.workers} workers)" if self.workers else "")

    def _connect(self) -> Any:
        """The client: the one given, or one on the scheduler or on a new LocalCluster (kept for run())."""
        from distributed import Client, LocalCluster

        if self.client is not None:
            return self.client
        if getattr(self, "_own", None) is None:
            cluster = None
            if self.address:
                client = Client(self.address)
            else:
                import dask

                with dask.config.set(DASK_WORKER_CONFIG):
                    cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
                client = Client(cluster)
            self._own = (client, cluster)
        return self._own[0]

    def slots(self) -> int:
        if not self.workers:
            self.workers = len(self._connect().scheduler_info().get("workers", {})) or 1
        return self.workers

    def run(self, ctx: Context, tasks: Sequence[Task], done: Callback) -> None:
        from distributed import as_completed

        if not tasks:
            self._close()
            return
        client = self._connect()
        try:
            self.slots()
            data = pickle.dumps(ctx, protocol=pickle.HIGHEST_PROTOCOL)
            scattered = client.scatter(data, broadcast=True, hash=False)
            feed = Feed(tasks, self.workers)
            tasks_of: dict[Any, Task] = {}
            running = as_completed()

            def submit() -> None:
                while feed and len(tasks_of) < 2 * self.workers:
                    task = feed.take()
                    fut = client.submit(_dask_task, ctx.key, scattered, task, pure=False)
                    tasks_of[fut] = task
                    running.add(fut)

            try:
                submit()
                for fut in running:
                    task = tasks_of.pop(fut)
                    try:
                        results = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a worker lost: its members failed
                        results = [MemberResult(i, "failed", f"its dask task failed: {type(exc).__name__}: {exc}")
                                   for i, _ in task.members]
                    feed.finish(results)
                    submit()
                    done(results)
            except BaseException:
                client.cancel(list(tasks_of))
                raise
        finally:
            self._close()

    def _close(self) -> None:
        """Close the client this executor made, and the LocalCluster it started on a thread of its own
        (``closing``): the sweep returns while the workers shut down (0.2-0.3 s), and the interpreter waits
        for the thread before it exits."""
        own = getattr(self, "_own", None)
        if own is not None:
            self._own = None
            own[0].close()
            if own[1] is not None:
                self.closing = threading.Thread(target=own[1].close, name="bondflow-dask-close")
                self.closing.start()


def make_executor(name: str | None, workers: int | None = None, scheduler: str | None = None,
                  client: Any = None) -> Executor:
    """The executor of that name (default "processes"; "dask" when a scheduler or client is given)."""
    if isinstance(name, Executor):
        return name
    if name is None:
        name = "dask" if scheduler or client is not None else "processes"
    if name == "serial":
        return SerialExecutor()
    if name == "processes":
        return ProcessExecutor(workers)
    if name == "dask":
        return DaskExecutor(scheduler, workers, client)
    raise ValueError(f"executor must be 'serial', 'processes' or 'dask', got {name!r}")
