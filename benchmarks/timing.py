"""Fresh-process, paired, alternating timing: the one harness behind every timed benchmark.

Why a harness, and why this one. On a shared 2-core VM the speed of the same code moves by 10-40 %
from second to second, and a process that has already run many solves is slower than a fresh one
(its heap, its collector's generations, its caches of generated code). Times taken one solver after
another, or many solves deep into one process, therefore compare badly: they measure the machine's
mood and the process's history as much as the code. So every measurement here is

1. **a fresh process** per (job, round): a job is one solver on one problem at one tolerance (or one
   scene, one code checkout); the process does one untimed warm-up solve (it makes the once-per-process
   things: generated steppers, CasADi's function objects, caches), then the best of a few timed solves
   (:class:`Policy`), each after ``gc.collect()`` (the objects held before the first solve frozen, see
   :func:`measure`); a warm-up slower than ``Policy.long_run`` is itself
   the measurement (per-process set-up is then a small share of it), and so is a run that fails;
2. **paired and alternating**: the jobs being compared (the solvers at one tolerance, or this code and
   another checkout) run back to back in a round, so a change of load weighs on all of them alike,
   and the order rotates from round to round (:func:`round_order`: with two jobs A B, B A, A B, ...), so
   no job always runs first or last;
3. **over several rounds**: the figure of a job is the median over rounds of its processes' bests; the
   per-round figures are kept, so that a ratio can also be computed round by round and its spread
   shown.

BLAS threads: where bondflow's solver holds BLAS to one thread (dense runs, at most
``bondflow.solver.linear.DENSE_MAX_N`` unknowns: :mod:`bondflow.solver.threads`), a job can ask for
every solver's solves to run under the same limit (``Job.single_thread_blas``, through threadpoolctl),
so no solver pays for, or gains from, OpenBLAS's thread pool where the others do not. What the
libraries then report is kept with each result (``threads``), with ``OPENBLAS_NUM_THREADS``.

Two ways to get a fresh process (``Runner(mode=...)``):

- ``"fork"`` (the default): a fork server (``python -m benchmarks.timing --serve``, a new interpreter
  that imports :data:`PRELOAD` once, runs nothing, and forks a child per job; the server of
  :mod:`multiprocessing` is not used, since it re-imports the parent's ``__main__`` in every child).
  The child has never run a solve, as a new interpreter, but starts in milliseconds instead of the
  ~1 s that importing bondflow, scipy, CasADi and scikit-sundae takes, which is what lets a sweep of
  ~1,500 processes fit in minutes.
- ``"spawn"``: ``python -m benchmarks.timing --child`` for every job, a new interpreter each time, with
  an environment of its own (``Job.env``: e.g. ``PYTHONPATH`` pointing at another checkout's core,
  which a fork of this process cannot give). It is also the independent check of the fork server:
  the report shows the headline ratios measured both ways.

A job names its solve as ``"module:function"``; the function takes the job's keyword arguments and
returns a dict with ``wall`` (the seconds it timed itself: the integration, not the set-up) and any
fields to keep (counters, scd); ``success`` False marks a failed run.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable, Iterator, Sequence

ROOT = Path(__file__).resolve().parents[1]

#: What the fork server imports before it forks (import costs, not measured, paid once).
PRELOAD: tuple[str, ...] = ("numpy", "scipy.integrate", "scipy.sparse.linalg", "threadpoolctl", "bondflow",
                            "bondflow.solver", "bondflow_testset", "benchmarks.peers",
                            "benchmarks.workprecision", "benchmarks.scaling")
#: Optional peers and plugins the fork server imports when they are installed.
PRELOAD_OPTIONAL: tuple[str, ...] = ("casadi", "sksundae", "bondflow_beam", "bondflow_joint",
                                     "benchmarks.flexible_problems")
RESULT_MARK = "@@timing-result "


@dataclass(frozen=True)
class Policy:
    """How many solves a process makes. After the warm-up, ``max(min_repeats, min(max_repeats,
    ceil(process_budget / warm-up time)))`` timed solves, the best kept; a warm-up slower than
    ``long_run`` [s] is the measurement itself (one solve a process)."""

    min_repeats: int = 2
    max_repeats: int = 5
    process_budget: float = 0.5
    long_run: float = 1.0

    def repeats(self, warmup: float) -> int:
        """Timed solves after a warm-up of ``warmup`` seconds (0: the warm-up is the measurement)."""
        if warmup >= self.long_run or not math.isfinite(warmup):
            return 0
        return max(self.min_repeats, min(self.max_repeats, math.ceil(self.process_budget / max(warmup, 1e-6))))


@dataclass(frozen=True)
class Job:
    """One thing to time in fresh processes.

    ``key``: what it is in a comparison (a solver's key, "now", "before"); ``target``:
    ``"module:function"``, called as ``function(**kwargs)`` (JSON-able keyword arguments) and returning
    a dict with ``wall`` [s]; ``single_thread_blas``: run every solve with BLAS held to one thread;
    ``env``: variables to set in a spawned child (``"spawn"`` mode only; a fork inherits the server's).
    """

    key: str
    target: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    single_thread_blas: bool = False
    env: dict[str, str] | None = None


# ---------------------------------------------------------------------------------------
# in the child
# ---------------------------------------------------------------------------------------
def _resolve(target: str) -> Callable[..., dict[str, Any]]:
    mod, _, name = target.partition(":")
    return getattr(importlib.import_module(mod), name)


def blas_threads() -> list[str]:
    """``"<library> <version>: <threads>"`` for every BLAS/OpenMP library threadpoolctl sees now."""
    try:
        from threadpoolctl import threadpool_info  # noqa: PLC0415
    except ImportError:  # pragma: no cover - a dependency of the core
        return ["threadpoolctl not installed"]
    return sorted({f"{i.get('prefix', i.get('internal_api'))} {i.get('version') or ''}: {i.get('num_threads')}"
                   .replace(" :", ":") for i in threadpool_info()})


@contextlib.contextmanager
def _blas_limit(active: bool) -> Iterator[None]:
    if not active:
        yield
        return
    from threadpoolctl import threadpool_limits  # noqa: PLC0415

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _load1() -> float | None:
    try:
        return os.getloadavg()[0]
    except OSError:  # pragma: no cover - not on Linux
        return None


def measure(job: dict[str, Any], policy: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run one job in this (fresh) process: a warm-up, then the best of ``policy`` timed solves.

    Returns ``best`` [s], ``walls`` (the timed solves), ``warmup`` [s], ``repeats``, ``fields`` (the
    first timed solve's dict without ``wall``), ``same`` (whether every solve reported the same
    ``steps``), ``pid``, ``load1`` before and after, ``threads`` (as :func:`blas_threads` reports them
    inside the limit), or ``error`` with the traceback.
    """
    pol = Policy(**(policy or {}))
    out: dict[str, Any] = {"key": job["key"], "pid": os.getpid(), "load1_start": _load1()}
    try:
        fn = _resolve(job["target"])
        kwargs = job.get("kwargs", {})
        limit = bool(job.get("single_thread_blas"))
        with contextlib.ExitStack() as held:
            held.enter_context(_blas_limit(limit))
            # What the process holds before its first solve (modules, the server's imports) goes to the
            # collector's permanent generation: a collection before each solve then costs microseconds
            # instead of the ~50 ms of traversing sympy's, pint's and CasADi's objects, and a collection
            # that the solve itself triggers does not traverse them either, in either mode alike.
            gc.collect()
            gc.freeze()
            first = fn(**kwargs)
            warm = float(first["wall"])
            # (again: a library the warm-up loaded, e.g. a peer's own OpenBLAS, is held from now on too)
            held.enter_context(_blas_limit(limit))
            out["threads"] = blas_threads()
            runs = [first]
            n = pol.repeats(warm) if first.get("success", True) else 0
            if n:
                runs = []
                for _ in range(n):
                    gc.collect()
                    runs.append(fn(**kwargs))
    except Exception:  # noqa: BLE001 - a job that raises is reported, not fatal to the sweep
        out.update(error=traceback.format_exc()[-2000:], load1_end=_load1())
        return out
    walls = [float(r["wall"]) for r in runs]
    fields = {k: v for k, v in runs[0].items() if k != "wall"}
    out.update(best=min(walls), walls=walls, warmup=warm, repeats=len(walls) if n else 0, fields=fields,
               same=len({r.get("steps") for r in runs}) == 1, load1_end=_load1())
    return out


def _import_all(names: Sequence[str]) -> None:
    """Import ``names``, skipping those that fail (another checkout may lack a module)."""
    for name in names:
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001
            pass


def _prepare(calls: Sequence[str]) -> None:
    """Call each ``"module:function"`` of ``calls`` (set-up that is not measured, e.g. a compile)."""
    for call in calls:
        _resolve(call)()


def _serve(preload: Sequence[str], prepare: Sequence[str] = ()) -> int:
    """The fork server: import ``preload``, call ``prepare``, then for every job line on stdin fork a
    child that prints its pid, runs :func:`measure` and prints its result; print ``@@timing-done`` after."""
    _import_all(preload)
    _prepare(prepare)
    out = sys.stdout
    print("@@timing-ready", flush=True)
    for line in sys.stdin:
        if not line.strip():
            continue
        spec = json.loads(line)
        out.flush()
        pid = os.fork()
        if pid == 0:  # the child: never returns into the server's loop
            code = 0
            try:
                # (the child's own lines, one write each: the server writes nothing until the child has ended)
                out.write(f"@@timing-child {os.getpid()}\n")
                out.flush()
                res = measure(spec["job"], spec.get("policy"))
                out.write(RESULT_MARK + json.dumps(res, default=float) + "\n")
                out.flush()
            except BaseException:  # noqa: BLE001 - whatever happens, the child must not go on serving
                code = 1
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        print(f"@@timing-done {status}", flush=True)
    return 0


# ---------------------------------------------------------------------------------------
# in the parent
# ---------------------------------------------------------------------------------------
class Runner:
    """Runs :class:`Job` s, each in a fresh process (``mode`` "fork" or "spawn", see the module
    docstring); ``timeout`` [s] per process (the child is killed and the result says so);
    ``preload``: the modules a child starts with (default :data:`PRELOAD` and those of
    :data:`PRELOAD_OPTIONAL` that are installed); ``prepare``: ``"module:function"`` calls made before
    any job and not measured (in the fork server, whose children inherit what they made, e.g. a
    compiled model; in each spawned child before its job)."""

    def __init__(self, mode: str = "fork", policy: Policy | None = None, timeout: float = 600.0,
                 preload: Sequence[str] | None = None, prepare: Sequence[str] = ()):
        if mode not in ("fork", "spawn"):
            raise ValueError(f"mode must be 'fork' or 'spawn', got {mode!r}")
        self.mode, self.policy, self.timeout = mode, policy or Policy(), timeout
        self._proc: subprocess.Popen | None = None
        self._buffer = b""  # (what was read from the fork server's output and not yet taken as lines)
        self._preload = list(preload) if preload is not None else _available_preload()
        self._prepare = list(prepare)

    def _server(self) -> subprocess.Popen:
        if self._proc is None or self._proc.poll() is not None:
            self._proc = subprocess.Popen([sys.executable, "-m", "benchmarks.timing", "--serve", *self._preload,
                                           *(["--prepare", *self._prepare] if self._prepare else [])],
                                          cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                          bufsize=1)
            self._buffer = b""
            line = self._line(self._proc, time.monotonic() + self.timeout) or ""
            if not line.startswith("@@timing-ready"):
                raise RuntimeError(f"the fork server did not start: {line!r}")
        return self._proc

    def close(self) -> None:
        """Stop the fork server (if one runs)."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.stdin.close()
            self._proc.wait(10)
        self._proc = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def run(self, job: Job, policy: Policy | None = None) -> dict[str, Any]:
        """One fresh process of ``job`` (``policy``: this job's, instead of the runner's):
        :func:`measure`'s dict, plus ``mode`` and ``wall_clock`` (the process's whole life, start-up
        included). A job with an environment of its own is spawned whatever the mode."""
        t0 = time.perf_counter()
        pol = asdict(policy or self.policy)
        res = self._fork(job, pol) if self.mode == "fork" and not job.env else self._spawn(job, pol)
        res.update(mode="fork" if self.mode == "fork" and not job.env else "spawn",
                   wall_clock=time.perf_counter() - t0)
        return res

    def _fork(self, job: Job, policy: dict[str, Any]) -> dict[str, Any]:
        proc = self._server()
        proc.stdin.write(json.dumps({"job": asdict(job), "policy": policy}) + "\n")
        proc.stdin.flush()
        res, child, line = None, None, ""
        deadline = time.monotonic() + self.timeout
        while True:
            line = self._line(proc, deadline)
            if line is None:  # (no line in time: kill the child; the server then reports it done)
                if child is not None:
                    try:
                        os.kill(child, 9)
                    except ProcessLookupError:
                        pass
                res = {"key": job.key, "error": f"timeout: no result within {self.timeout:g} s (killed)"}
                deadline = time.monotonic() + 30.0
                continue
            if not line:
                raise RuntimeError("the fork server stopped")
            if line.startswith(RESULT_MARK):
                res = json.loads(line[len(RESULT_MARK):])
            elif line.startswith("@@timing-child "):
                child = int(line.split()[1])
            elif line.startswith("@@timing-done "):
                break
        return res or {"key": job.key, "error": f"the child died without a result ({line.strip()})"}

    def _line(self, proc: subprocess.Popen, deadline: float) -> str | None:
        """The server's next line ("" when it stopped), or None if none came before ``deadline``. Read
        from the pipe's descriptor with a buffer of our own: a select on a buffered file would miss the
        lines its buffer already holds."""
        import select  # noqa: PLC0415

        fd = proc.stdout.fileno()
        while b"\n" not in self._buffer:
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                return None
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                out, self._buffer = self._buffer, b""
                return out.decode()
            self._buffer += chunk
        head, _, self._buffer = self._buffer.partition(b"\n")
        return head.decode() + "\n"

    def _spawn(self, job: Job, policy: dict[str, Any]) -> dict[str, Any]:
        env = dict(os.environ, **(job.env or {}))
        try:
            p = subprocess.run([sys.executable, "-m", "benchmarks.timing", "--child"], cwd=ROOT, env=env,
                               input=json.dumps({"job": asdict(job), "policy": policy,
                                                 "preload": self._preload, "prepare": self._prepare}),
                               capture_output=True, text=True, timeout=self.timeout)
        except subprocess.TimeoutExpired:
            return {"key": job.key, "error": f"timeout: no result within {self.timeout:g} s (killed)"}
        lines = [ln for ln in p.stdout.splitlines() if ln.startswith(RESULT_MARK)]
        if not lines:
            return {"key": job.key, "error": f"no result (exit code {p.returncode}): {p.stderr.strip()[-1500:]}"}
        return json.loads(lines[-1][len(RESULT_MARK):])


def _available_preload() -> list[str]:
    import importlib.util  # noqa: PLC0415

    out = list(PRELOAD)
    for name in PRELOAD_OPTIONAL:
        try:
            if importlib.util.find_spec(name.split(".")[0]) is not None:
                out.append(name)
        except (ImportError, ValueError):
            pass
    return out


def round_order(keys: Sequence[str], round_: int) -> list[str]:
    """The order of a round: ``keys`` rotated by ``round_`` (two keys alternate: A B, B A, A B, ...)."""
    if not keys:
        return []
    s = round_ % len(keys)
    return list(keys[s:]) + list(keys[:s])


def alternate(jobs: Sequence[Job], rounds: int, runner: Runner, *,
              stop: Callable[[Job, dict[str, Any]], bool] | None = None,
              log: Callable[[str], Any] | None = None) -> dict[str, list[dict[str, Any]]]:
    """Every job once a round, ``rounds`` rounds, in :func:`round_order`: the results by job key, one a
    round. ``stop(job, result)`` True drops a job from the rounds after (e.g. a run over the budget)."""
    by_key = {j.key: j for j in jobs}
    if len(by_key) != len(jobs):
        raise ValueError(f"job keys must be unique: {[j.key for j in jobs]}")
    out: dict[str, list[dict[str, Any]]] = {k: [] for k in by_key}
    active = list(by_key)
    for r in range(rounds):
        for key in round_order(active, r):
            res = runner.run(by_key[key])
            res["round"] = r
            out[key].append(res)
            if log:
                log(_brief(res))
        active = [k for k in active if not (stop and out[k] and stop(by_key[k], out[k][-1]))]
        if not active:
            break
    return out


def _brief(res: dict[str, Any]) -> str:
    if "error" in res:
        return f"  {res['key']}: {res['error'].strip().splitlines()[-1][:120]}"
    return (f"  round {res['round']} {res['key']}: best {res['best'] * 1e3:.3f} ms of {max(res['repeats'], 1)} "
            f"(warm-up {res['warmup'] * 1e3:.3f} ms), pid {res['pid']}, load {res['load1_start']:.2f}")


def summary(results: list[dict[str, Any]]) -> dict[str, Any]:
    """A job's figures over its rounds: ``wall`` (median of the processes' bests), ``walls`` (the bests,
    round by round), ``best``, ``repeats`` (timed solves a process, 0: the warm-up was the measurement),
    ``load1`` (median of the rounds' loads), ``threads``, ``same`` (every solve of every round reported
    the same steps), ``mode``, ``fields`` (the first round's), or ``error``."""
    good = [r for r in results if "error" not in r]
    if not good:
        return {"error": results[0]["error"] if results else "not run", "walls": []}
    bests = [r["best"] for r in good]
    loads = [x for r in good for x in (r.get("load1_start"), r.get("load1_end")) if x is not None]
    steps = {r["fields"].get("steps") for r in good}
    return {"wall": statistics.median(bests), "walls": bests, "best": min(bests),
            "repeats": good[0]["repeats"], "warmup": good[0]["warmup"],
            "load1": statistics.median(loads) if loads else None, "threads": good[0].get("threads"),
            "same": all(r.get("same", True) for r in good) and len(steps) == 1, "mode": good[0].get("mode"),
            "fields": good[0]["fields"], "pids": [r["pid"] for r in good],
            **({"errors": [r["error"][-300:] for r in results if "error" in r]} if len(good) < len(results) else {})}


def paired_ratios(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> list[float]:
    """Round by round, a's best over b's (rounds where both have a result)."""
    rb = {r["round"]: r for r in b if "error" not in r}
    return [r["best"] / rb[r["round"]]["best"] for r in a if "error" not in r and r["round"] in rb]


# ---------------------------------------------------------------------------------------
# what the numbers ran on
# ---------------------------------------------------------------------------------------
def versions() -> dict[str, str]:
    """Versions of Python, numpy, scipy, threadpoolctl, bondflow and every peer (those not installed
    say so); SUNDIALS as bundled by scikit-sundae."""
    out = {"python": platform.python_version()}
    for mod, name in (("numpy", "numpy"), ("scipy", "scipy"), ("threadpoolctl", "threadpoolctl"),
                      ("bondflow", "bondflow"), ("sksundae", "scikit-sundae"), ("casadi", "casadi"),
                      ("matplotlib", "matplotlib"), ("BondGraphTools", "BondGraphTools")):
        try:
            if mod == "BondGraphTools":
                from importlib.metadata import version  # noqa: PLC0415

                out[name] = version("BondGraphTools")  # (importing it needs numpy 1's aliases)
                continue
            out[name] = str(importlib.import_module(mod).__version__)
        except Exception:  # noqa: BLE001 - an optional peer
            out[name] = "not installed"
    try:
        from sksundae._cy_common import SUNDIALS_VERSION  # noqa: PLC0415

        out["SUNDIALS (scikit-sundae)"] = str(SUNDIALS_VERSION)
    except Exception:  # noqa: BLE001
        pass
    return out


def machine() -> dict[str, Any]:
    """CPU, cores, platform, versions, the BLAS libraries and their default threads, the OpenBLAS
    variables, the 1-minute load now, and the checkout's commit (kept in the records, not the report)."""
    info: dict[str, Any] = {"platform": platform.platform(), "cpus": os.cpu_count(), **versions(),
                            "blas": blas_threads(),
                            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
                            "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "unset"),
                            "load": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        info["cpu"] = platform.processor() or platform.machine()
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "core", "plugins"], cwd=ROOT, capture_output=True,
                               text=True)
        info["commit"] = head.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")
    except OSError:
        pass
    return info


def now() -> str:
    """UTC, to the minute (for the records)."""
    return time.strftime("%Y-%m-%d %H:%M", time.gmtime())


# ---------------------------------------------------------------------------------------
# a job for tests and calibration
# ---------------------------------------------------------------------------------------
def spin(n: int = 20_000) -> dict[str, Any]:
    """A solve stand-in: a Python loop of ``n`` additions (the harness' own tests time it)."""
    t0 = time.perf_counter()
    s = 0
    for i in range(n):
        s += i
    return {"wall": time.perf_counter() - t0, "steps": n, "success": True, "pid": os.getpid()}


def _child_main() -> int:
    spec = json.loads(sys.stdin.read())
    # the same modules as a fork server's child has (the BLAS limit then holds every library from the start)
    _import_all(spec.get("preload", ()))
    _prepare(spec.get("prepare", ()))
    res = measure(spec["job"], spec.get("policy"))
    print(RESULT_MARK + json.dumps(res, default=float), flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.timing", description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help="(internal) run the job given as JSON on stdin")
    ap.add_argument("--serve", nargs="*", metavar="MODULE", help="(internal) be a fork server, these imported")
    ap.add_argument("--prepare", nargs="*", default=[], metavar="MODULE:FUNCTION",
                    help="(internal) the fork server's set-up calls")
    ap.add_argument("--machine", action="store_true", help="print what the numbers would run on")
    args = ap.parse_args(argv)
    if args.child:
        return _child_main()
    if args.serve is not None:
        return _serve(args.serve, args.prepare)
    if args.machine:
        print(json.dumps(machine(), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
