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

An interrupt (KeyboardInterrupt: Ctrl-C, or SIGTERM / SIGHUP through :mod:`bondflow.scenes.interrupts`)
while tasks run cancels what has not finished, stops the workers and passes through; what finished has
been called back.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
from collections.abc import Callable, Sequence
from typing import Any

from .worker import Context, MemberResult, Task, limit_blas, load_context, run_task

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor", "cpu_count"]

Callback = Callable[[list[MemberResult]], None]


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


# ----- processes -------------------------------------------------------------------------------------
_WORKER_CTX: list[Any] = []


def _init_process(key: str, data: bytes) -> None:
    """A worker process's start: SIGINT ignored (the parent stops the pool), one BLAS thread, the context."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    limit_blas()
    _WORKER_CTX[:] = [load_context(key, data)]


def _process_task(task: Task) -> list[MemberResult]:
    return run_task(_WORKER_CTX[0], task)


def _start_method() -> str:
    """``fork`` on Linux from a process with one Python thread (no lock another thread could hold at the fork;
    nothing to import again: the quickest start, and a script without a ``__main__`` guard works),
    ``forkserver`` on Linux from a process with threads (a Dask client, a GUI), ``spawn`` elsewhere."""
    import multiprocessing as mp
    import threading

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
        try:
            pending = list(tasks)[::-1]
            # a few tasks ahead of the workers, not all: an interrupt then has little to cancel
            while pending or futures:
                while pending and len(futures) < 2 * self.workers:
                    task = pending.pop()
                    futures[pool.submit(_process_task, task)] = task
                finished, _ = wait(list(futures), return_when=FIRST_COMPLETED)
                for f in finished:
                    task = futures.pop(f)
                    try:
                        done(f.result())
                    except BrokenProcessPool as exc:
                        done([MemberResult(i, "failed", f"its worker process died ({exc})") for i, _ in task.members])
                        raise _PoolBroken from None
        except _PoolBroken:
            for task in futures.values():
                done([MemberResult(i, "failed", "not run: a worker process died") for i, _ in task.members])
            for task in pending:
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
def _dask_task(key: str, data: bytes, task: Task) -> list[MemberResult]:
    limit_blas()
    return run_task(load_context(key, data), task)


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

                # without the workers' statistical profiler: it samples every thread's stack every 10 ms, and
                # took a third of a worker's time on a sweep's pure-Python members
                with dask.config.set({"distributed.worker.profile.enabled": False}):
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
            futures = [client.submit(_dask_task, ctx.key, scattered, task, pure=False) for task in tasks]
            tasks_of = dict(zip(futures, tasks))
            try:
                for fut in as_completed(futures):
                    try:
                        done(fut.result())
                    except Exception as exc:  # noqa: BLE001 - a worker lost: its members failed
                        done([MemberResult(i, "failed", f"its dask task failed: {type(exc).__name__}: {exc}")
                              for i, _ in tasks_of[fut].members])
            except BaseException:
                client.cancel(futures)
                raise
        finally:
            self._close()

    def _close(self) -> None:
        own = getattr(self, "_own", None)
        if own is not None:
            self._own = None
            own[0].close()
            if own[1] is not None:
                own[1].close()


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
