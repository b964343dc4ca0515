"""What runs a sweep's members, in whatever process the executor chose.

A :class:`Context` holds what every member of a sweep shares: the compiled variants, the scene
specifications their outputs are resolved against, the solver settings, the summary outputs. It is
pickled once and sent once to each worker process (compiled models pickle: their kernels are made again
from their source or the cache, :mod:`bondflow.cache`), where :func:`load_context` unpickles it once;
tasks then carry only member indices and values (:class:`Task`). :func:`run_task` runs a task's members
one after another, or, for a batchable model (:func:`bondflow.solver.batch.batchable`) when batching is
on, together in one batched solver run (:func:`bondflow.solver.batch.solve_batch`), and returns one
:class:`MemberResult` per member. A member never raises: a Newton failure, a bound violation, a timeout,
an exception of the model are its status and message, and the others go on.
"""

from __future__ import annotations

import math
import os
import pickle
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dae import INDEX2

__all__ = ["Context", "Task", "MemberResult", "run_task", "load_context", "LOADS"]

#: how many times this process unpickled a sweep context, by its key (what the tests read: once a worker)
LOADS: dict[str, int] = {}
_CONTEXTS: dict[str, Context] = {}


@dataclass
class Task:
    """Members of one variant to run: (index, values) pairs; ``batch``: run them as one batch."""

    key: tuple[Any, ...]
    members: list[tuple[int, dict[str, Any]]]
    batch: bool = False


@dataclass
class MemberResult:
    """One member's outcome: ``status`` ("success", "failed", "stopped", "interrupted"), ``message``, the
    solver's ``steps`` and ``failed_steps``, ``wall_s`` (its share of a batch's time in a batch), the
    ``summary`` values (NaN unless it succeeded), and with series the output times ``t`` (k,) and the
    recorded columns ``data`` (k, c). ``pid`` and ``loads``: the process it ran in and how often that
    process unpickled the context; ``stepper``: "specialised", "numpy" or "batch"; ``batch_size``."""

    index: int
    status: str
    message: str
    steps: int = 0
    failed_steps: int = 0
    wall_s: float = 0.0
    summary: dict[str, float] = field(default_factory=dict)
    t: np.ndarray | None = None
    data: np.ndarray | None = None
    pid: int = 0
    loads: int = 0
    stepper: str = ""
    batch_size: int = 1
    resumed: bool = False


@dataclass
class Context:
    """What the members share (module docstring). ``variants``: key -> (compiled model, scene spec);
    ``targets``: path -> (kind, index, sign) in the base variant; ``settings``: the solver's keyword
    arguments with ``t_end`` and ``t_eval``; ``summary``: [(name, stat, column)]; ``plan_paths``: the varied
    parameters that an output expression reads (its plan is made again for each member)."""

    key: str
    variants: dict[tuple[Any, ...], tuple[Any, Any]]
    targets: dict[str, tuple[str, int, int]]
    settings: dict[str, Any]
    summary: list[tuple[str, str, str, Any]]
    series: bool = False
    timeout: float | None = None
    plan_paths: set[str] = field(default_factory=set)
    _plans: dict[Any, Any] = field(default_factory=dict, repr=False)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_plans"] = {}  # (the plans hold lambdified functions: made again where they are used)
        return state

    def plan(self, key: tuple[Any, ...], values: dict[str, Any] | None = None) -> _Extract:
        """The output plan of variant ``key`` (made once; again for each member where its expressions read
        a varied parameter: they take parameters as constants)."""
        per_member = bool(self.plan_paths) and values is not None
        cached = None if per_member else self._plans.get(key)
        if cached is None:
            dae, spec = self.variants[key]
            cached = _Extract(dae, spec, self.summary)
            if not per_member:
                self._plans[key] = cached
        return cached


class _Extract:
    """The recorded columns (the scene's OutputPlan, against the full model of a reduced one) and the
    summary's extra variables; ``columns`` are the model's indices a run must keep."""

    def __init__(self, dae: Any, spec: Any, summary: list[tuple[str, str, str, Any]]):
        from ..scenes.outputs import OutputPlan

        full = getattr(dae, "full", dae)
        self.reduced = full is not dae
        self.plan = OutputPlan(full, spec)
        self.names = self.plan.names
        self.units = self.plan.units
        extra: list[tuple[int, int]] = []
        #: (stat, the column in names or -1 - its extra index, the time window or None)
        self.where: list[tuple[str, int, Any]] = []
        for _name, stat, column, window in summary:
            if column in self.names:
                self.where.append((stat, self.names.index(column), window))
            else:
                i, s = full.lookup(column)
                extra.append((i, s))
                self.where.append((stat, -len(extra), window))
        self.extra = extra
        self.needed = np.concatenate([self.plan.needed, np.array([i for i, _ in extra], dtype=np.int64)])

    def rows_of(self, dae: Any, y: np.ndarray) -> np.ndarray:
        """The needed values (k, len(needed)) from solution rows y (k, n) of ``dae`` (expanded if reduced)."""
        full_rows = dae.expand(y) if self.reduced else y
        return full_rows[:, self.needed]

    def outputs(self, t: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, list[float]]:
        """(recorded columns (k, c), the summary values in order) from the needed rows (k, len(needed))."""
        k = len(self.plan.needed)
        with np.errstate(all="ignore"):
            cols = self.plan.columns_of(t, rows[:, :k]) if len(t) else np.zeros((0, len(self.names)))
        values = []
        for stat, j, window in self.where:
            if j >= 0:
                x = cols[:, j]
            else:
                i, s = self.extra[-j - 1]
                x = s * rows[:, k - j - 1]
            if window is not None:
                inside = (t >= window[0]) & (t <= window[1])
                values.append(statistic(stat, t[inside], x[inside]))
            else:
                values.append(statistic(stat, t, x))
        return cols, values


def statistic(stat: str, t: np.ndarray, x: np.ndarray) -> float:
    """One summary statistic (:data:`bondflow.sweeps.spec.STATISTICS`) of x (k,) at the times t (k,)."""
    if not len(x):
        return math.nan
    with np.errstate(all="ignore"):
        if stat == "final":
            return float(x[-1])
        if stat == "initial":
            return float(x[0])
        if stat == "min":
            return float(np.min(x))
        if stat == "max":
            return float(np.max(x))
        if stat == "peak":
            return float(np.max(np.abs(x)))
        if stat == "mean":
            return float(np.mean(x))
        if stat == "rms":
            return float(np.sqrt(np.mean(x * x)))
        if stat == "ptp":
            return float(np.max(x) - np.min(x))
        if stat == "tmax":
            return float(t[int(np.argmax(x))])
        if stat == "tmin":
            return float(t[int(np.argmin(x))])
    raise ValueError(f"unknown statistic {stat!r}")


# ----- in a worker ---------------------------------------------------------------------------------
def limit_blas() -> None:
    """One BLAS thread in this process (a worker of a sweep runs beside others: one a core)."""
    if getattr(limit_blas, "_done", False):
        return
    from threadpoolctl import threadpool_limits

    import scipy.linalg.lapack  # noqa: F401 - scipy's own OpenBLAS loaded before limiting

    limit_blas._limits = threadpool_limits(limits=1, user_api="blas")  # type: ignore[attr-defined]
    limit_blas._done = True  # type: ignore[attr-defined]


def load_context(key: str, data: bytes) -> Context:
    """The context ``key``, unpickled from ``data`` the first time this process sees it."""
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        _CONTEXTS.clear()  # (one sweep at a time: an earlier one's models are freed)
        ctx = _CONTEXTS[key] = pickle.loads(data)
        LOADS[key] = LOADS.get(key, 0) + 1
    return ctx


def run_task(ctx: Context, task: Task) -> list[MemberResult]:
    """Run the members of ``task`` (module docstring); never raises but for KeyboardInterrupt."""
    if task.batch and len(task.members) > 1:
        try:
            return _run_batch(ctx, task)
        except KeyboardInterrupt:
            raise
        except Exception:  # noqa: BLE001 - a bug of the batch must not lose the members: one by one instead
            tb = traceback.format_exc(limit=3)
            out = [_run_one(ctx, task.key, i, v) for i, v in task.members]
            for r in out:
                r.message += f" (run alone: the batch failed: {tb.strip().splitlines()[-1]})"
            return out
    return [_run_one(ctx, task.key, i, v) for i, v in task.members]


def _apply(ctx: Context, dae: Any, values: dict[str, Any]) -> np.ndarray:
    """Set the member's parameters on ``dae``; return its initial values y0 (n,)."""
    y0 = np.array(dae.y0, dtype=float)
    for path, v in values.items():
        kind, index, sign = ctx.targets[path]
        if kind == "param":
            dae.set_param(path, v)
        elif kind == "initial":
            y0[index] = sign * v
    return y0


def _result(ctx: Context, key: tuple[Any, ...], index: int, values: dict[str, Any], dae: Any, t: np.ndarray,
            y: np.ndarray, status: str, message: str, stats: dict[str, Any], wall: float,
            needed_only: bool = False) -> MemberResult:
    """The member's outputs from its solution rows y (k, n), or (``needed_only``) the needed values only."""
    ext = ctx.plan(key, values if ctx.plan_paths & set(values) else None)
    rows = y if needed_only else ext.rows_of(dae, y)
    cols, summary = ext.outputs(t, rows)
    ok = status in ("success", "stopped")
    names = [s[0] for s in ctx.summary]
    r = MemberResult(index, status, message, int(stats.get("steps", 0)), int(stats.get("failed_steps", 0)), wall,
                     {n: (v if ok else math.nan) for n, v in zip(names, summary)}, pid=os.getpid(),
                     loads=LOADS.get(ctx.key, 0), stepper=str(stats.get("stepper", "")),
                     batch_size=int(stats.get("batch_size", 1)))
    if ctx.series:
        r.t, r.data = np.asarray(t, dtype=float), cols
    return r


def _run_one(ctx: Context, key: tuple[Any, ...], index: int, values: dict[str, Any]) -> MemberResult:
    """One member alone: its parameters set, integrated with a deadline, its outputs."""
    from ..solver import Integrator
    from ..solver.linear import DENSE_MAX_N
    from ..solver.threads import single_threaded_blas

    dae, _ = ctx.variants[key]
    clock = time.perf_counter()
    saved_y0 = dae.y0
    try:
        try:
            dae.y0 = _apply(ctx, dae, values)
        except (ValueError, KeyError) as exc:  # (a bound: checked before the run; a pivot: recompiled)
            return MemberResult(index, "failed", f"the member's values could not be set: {exc}",
                                wall_s=time.perf_counter() - clock, pid=os.getpid(), loads=LOADS.get(ctx.key, 0),
                                summary={s[0]: math.nan for s in ctx.summary})
        kw = dict(ctx.settings)
        t_end = kw.pop("t_end")
        deadline = clock + ctx.timeout if ctx.timeout else None
        run = Integrator(dae, t_end, **kw)
        with single_threaded_blas(dae.n <= DENSE_MAX_N), np.errstate(all="ignore"):
            try:
                while run.step():
                    if deadline is not None and time.perf_counter() > deadline:
                        run.status, run.message = "failed", (f"timeout: the member's {ctx.timeout:g} s ran out "
                                                             f"at t = {run.t:.6g} s")
                        break
            except KeyboardInterrupt:
                raise
            except Exception as exc:  # noqa: BLE001 - a failing model keeps its results
                run.status, run.message = "failed", f"at t = {run.t:.10g}: {type(exc).__name__} raised: {exc}"
        res = run.results()
        return _result(ctx, key, index, values, dae, res.t, res.y, res.status, res.message, res.stats,
                       time.perf_counter() - clock)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - whatever goes wrong stays this member's
        return MemberResult(index, "failed", f"{type(exc).__name__}: {exc}", wall_s=time.perf_counter() - clock,
                            pid=os.getpid(), loads=LOADS.get(ctx.key, 0),
                            summary={s[0]: math.nan for s in ctx.summary})
    finally:
        dae.y0 = saved_y0


def _run_batch(ctx: Context, task: Task) -> list[MemberResult]:
    """The task's members in one batched run; members the batch could not start or had to give up run
    alone."""
    from ..compile.batch import StackedMembers
    from ..solver.batch import consistent_batch, solve_batch
    from ..solver.initial import InitError, consistent_values
    from ..solver.options import per_variable

    key = task.key
    dae, _ = ctx.variants[key]
    clock = time.perf_counter()
    P, Y0 = [], []
    saved = [g.P.copy() for g in dae.groups]
    try:
        for _, values in task.members:
            Y0.append(_apply(ctx, dae, values))
            P.append([g.P.copy() for g in dae.groups])
    finally:
        for g, p in zip(dae.groups, saved):
            g.P[...] = p
            g.refresh()
    stacked = StackedMembers(dae, P)
    kw = dict(ctx.settings)
    t_end, t_eval = kw.pop("t_end"), kw.pop("t_eval")
    rtol, atol = per_variable(kw.get("rtol", 1e-6), dae.n, "rtol"), per_variable(kw.get("atol", 1e-8), dae.n, "atol")
    Y0a, Yp0a = np.array(Y0), np.tile(np.asarray(dae.yp0, dtype=float), (len(Y0), 1))
    if kw.get("initialize", True) is False:  # (the scene's values are consistent, it says)
        ok = np.ones(len(Y0), dtype=bool)
    elif (np.asarray(dae.kinds) == INDEX2).any():
        ok = np.zeros(len(Y0), dtype=bool)
    else:
        Y0a, Yp0a, ok = consistent_batch(stacked, dae.t0, Y0a, Yp0a, rtol, atol)
    for m in np.flatnonzero(~ok).tolist():
        with stacked.member(m) as d:
            try:
                Y0a[m], Yp0a[m], _ = consistent_values(d, d.t0, Y0[m], dae.yp0, rtol, atol)
                ok[m] = True
            except InitError:
                pass
    alone = [m for m in range(len(Y0)) if not ok[m]]
    run_idx = np.flatnonzero(ok)
    ext = ctx.plan(key)
    results: dict[int, MemberResult] = {}
    if len(run_idx):
        sub = stacked.subset(run_idx) if len(run_idx) < len(Y0) else stacked
        opts = {k: v for k, v in kw.items() if k in ("rtol", "atol", "max_order", "max_step", "h0", "index2",
                                                      "max_steps")}
        deadline = clock + ctx.timeout * len(run_idx) if ctx.timeout else None
        res = solve_batch(sub, t_end, Y0a[run_idx], Yp0a[run_idx], t_eval=t_eval, deadline=deadline,
                          keep=ext.needed, **opts)
        wall = (time.perf_counter() - clock) / len(Y0)
        per_member = bool(ctx.plan_paths)
        for j, m in enumerate(run_idx.tolist()):
            if j in res.ejected:
                alone.append(m)
                continue
            rows = res.rows(j)
            index, values = task.members[m]
            if per_member:  # (an output expression reads a varied parameter: the member's value, set again)
                _apply(ctx, dae, values)
            results[m] = _result(ctx, key, index, values, dae, res.t[rows], res.y[rows, j], res.status[j],
                                 res.message[j], res.stats, wall, needed_only=True)
    for m in alone:
        index, values = task.members[m]
        r = _run_one(ctx, key, index, values)
        r.message += " (run alone, out of its batch)"
        results[m] = r
    return [results[m] for m in range(len(task.members))]
