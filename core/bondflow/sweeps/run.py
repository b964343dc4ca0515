"""Running a sweep: members planned and checked, tasks to the executor, results written as they come.

The output directory (``--out``, default ``<scene name>-sweep/``) is one run of
:class:`bondflow.scenes.outdir.RunDir` for the sweep (its ``manifest.json``: status partial while it runs;
an earlier sweep's summary files moved to ``previous/``), and one for each member under
``members/<index>/`` (``manifest.json`` with the member's ``inputs_sha256``: the hash of the scene, the
overrides, the sweep's outputs, the variant and the member's values; ``member.json``: its status,
message, steps, wall time, values and summary outputs; ``series.npz`` with series). A member's directory
is written as soon as its result arrives (its files first, each renamed into place, then its manifest, once
and complete), so a sweep that is killed keeps every finished member; the same command run again skips
each member whose directory holds a complete run of the same hash (:func:`bondflow.scenes.outdir.matches`)
and reads its result from there.

When the sweep ends, however it ends, ``sweep.csv`` (a header row with units, one row per member) and
``sweep.npz`` (each column as an array, ``names``, ``units``, ``status``, ``message``) are written, with
``sweep.png`` (:meth:`SweepResult.plot`), and the sweep's manifest completes. Ctrl-C, SIGTERM and SIGHUP
(:mod:`bondflow.scenes.interrupts`) stop the executor; the members not finished are "not run" in the
table, and the sweep's status is "interrupted".
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import time
from pathlib import Path
from typing import IO, Any
from collections.abc import Callable

import numpy as np

from ..scenes import interrupts
from ..scenes.outdir import RunDir, matches, sha256_text, versions
from ..scenes.run import StatusLine
from .executors import Executor, make_executor
from .members import SweepPlan, plan_sweep
from .results import SweepResult
from .spec import SweepSpec, Where
from .worker import Context, MemberResult, Task

__all__ = ["run_sweep", "prepare_sweep", "SweepProgress", "DEFAULT_POINTS", "BATCH_MIN"]

#: output times of a sweep whose scene gives none (every member reports at the same times)
DEFAULT_POINTS = 201
#: with ``batch = "auto"``, a batch is made of at least this many members (below, a batch's fixed cost per
#: step, ~1 ms of numpy calls and the rules in Python, outweighs separate runs: the DC motor, 50 members,
#: ~9 ms a member batched against ~6 ms alone; 1,000 members, 0.3 ms)
BATCH_MIN = 64
#: the largest batch (memory: its output arrays are times x members x recorded variables)
BATCH_MAX = 4096


class SweepProgress(StatusLine):
    """``members done / failed / total`` and the time left, on one line of ``stream``, only on a terminal and
    only after ``delay`` seconds (as the run's progress bar). ``callback(done, failed, total, eta_s)`` instead
    of (or as well as) the line."""

    def __init__(self, stream: IO[str] | None = None, delay: float = 1.0, callback: Callable[..., Any] | None = None,
                 force: bool = False):
        super().__init__(stream, delay, force)
        self.callback = callback

    def __call__(self, done: int, failed: int, total: int, resumed: int = 0) -> None:
        now = time.perf_counter()
        ran = done - resumed
        eta = (now - self.start) / ran * (total - done) if ran > 0 else math.inf
        if self.callback is not None:
            self.callback(done, failed, total, eta)
        if not self.due(now, last=done >= total):
            return
        left = "" if not math.isfinite(eta) else (f", {eta:.0f} s left" if eta < 120 else f", {eta / 60:.1f} min left")
        self.show(f"members {done}/{total} done, {failed} failed{left}   ")


def _scene_info(scene: Any, t_end: float | None, spec: SweepSpec) -> dict[str, Any]:
    text = scene.spec.source.lines.text
    sets = {k: v for k, (v, p) in scene.spec.parameters.items() if p == ("--set",)}
    return {"scene": text, "set": sets, "t_end": t_end, "series": spec.series, "eliminate": spec.eliminate,
            "summary": [(s.name, s.stat, s.column, s.window) for s in spec.summary]}


def _settings(scene: Any, t_end: float | None) -> dict[str, Any]:
    settings = scene.settings(t_end)
    if "t_eval" not in settings:
        settings["t_eval"] = np.linspace(0.0, settings["t_end"], DEFAULT_POINTS)
    return settings


def _default_summary(scene: Any, spec: SweepSpec) -> None:
    """Without ``summary``: the final value of every recorded output."""
    from .spec import SummarySpec

    if not spec.summary:
        plan = scene.outputs()
        spec.summary = [SummarySpec(f"final({n})", "final", n, Where("the recorded outputs", scene.file))
                        for n in plan.names]


def _units(plan: SweepPlan) -> list[str]:
    """The SI unit of each varied path (a structural one's from its values as given)."""
    from ..units import Quantity, simplify_unit

    out = []
    for path, t in plan.targets.items():
        unit = t.unit
        if t.kind == "structural":
            v = next((m.values[path] for m in plan.members if isinstance(m.values.get(path), str)), None)
            try:
                unit = str(Quantity(v).to_base_units().units) if v is not None else ""
            except Exception:  # noqa: BLE001 - not a quantity pint reads: no unit
                unit = ""
        out.append(simplify_unit(unit) if unit and unit != "dimensionless" else "")
    return out


def prepare_sweep(scene: Any, spec: SweepSpec, t_end: float | None = None) -> tuple[SweepPlan, Context, dict[str, Any]]:
    """Everything a sweep does before it runs: compile (once per structural variant), make and check every
    member, resolve the outputs in every variant. Returns (the plan, the workers' context, the members' hash
    inputs). Raises :class:`~.spec.SweepError` / SceneError naming the line or the option; ``bondflow check``
    calls it for a scene with a ``[sweep]``."""
    from ..scenes.schema import SceneError

    compiles, base = 0, None
    if spec.eliminate:
        base = scene.compile(eliminate=True)
        scene.dae = getattr(base, "full", base)  # (the scene's own checks read the full model)
        compiles = 1
    elif scene.dae is None:
        scene.compile()
        compiles = 1
    scene.check(t_end)  # (outputs and settings of the scene itself)
    _default_summary(scene, spec)
    info = _scene_info(scene, t_end, spec)
    plan = plan_sweep(scene, spec, info, base, compiles)
    settings = _settings(scene, t_end)
    plan.t_end = settings["t_end"]
    exprs = {e.name: e.expr for e in scene.spec.outputs.expressions}
    plan_paths = {p for p, t in plan.targets.items() if t.kind == "param" and any(p in x for x in exprs.values())}
    targets = {p: (t.kind, t.index, t.sign) for p, t in plan.targets.items()}
    variants = {k: (vm.dae, vm.spec) for k, vm in plan.variants.items()}
    key = hashlib.sha256(json.dumps(info, sort_keys=True, default=str).encode()).hexdigest()[:16] + \
        f"-{os.getpid()}-{time.time_ns()}"
    ctx = Context(key, variants, targets, settings, [(s.name, s.stat, s.column, s.window) for s in spec.summary],
                  spec.series,
                  spec.timeout, plan_paths)
    try:
        for k in plan.variants:
            ctx.plan(k)
    except KeyError as exc:
        bad = next((s for s in spec.summary if s.column in str(exc)), None)
        if bad is not None:
            raise bad.where.error(f"{bad.column!r} is neither a recorded output nor a variable of the model") from None
        raise SceneError(scene.file, None, str(exc)) from None
    return plan, ctx, info


def run_sweep(scene: Any, spec: SweepSpec, *, executor: str | Executor | None = None, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, out: str | Path | None = None,
              t_end: float | None = None, progress: SweepProgress | None = None, plot: bool = True,
              resume: bool = True, plot_against: str | None = None) -> SweepResult:
    """Run the sweep ``spec`` of ``scene`` (the module docstring; :meth:`bondflow.scenes.Scene.sweep` is the
    way in). Raises :class:`~.spec.SweepError` / SceneError for a bad sweep or scene before anything runs;
    never for a failing member. An interrupt ends the sweep with its outputs complete and raises
    KeyboardInterrupt carrying the result (``exc.result``) for the command to report."""
    clock = time.perf_counter()
    plan, ctx, info = prepare_sweep(scene, spec, t_end)
    ex = make_executor(executor if executor is not None else spec.executor, workers or spec.workers, scheduler,
                       client)
    members = plan.members
    M = len(members)
    paths = list(plan.targets)
    units = _units(plan)
    key0 = next(iter(plan.variants))
    ext0 = ctx.plan(key0)
    dae0 = getattr(plan.variants[key0].dae, "full", plan.variants[key0].dae)
    output_units = ["s" if s.stat in ("tmax", "tmin") else ext0.units[ext0.names.index(s.column)]
                    if s.column in ext0.names else dae0.units[dae0.lookup(s.column)[0]] for s in spec.summary]
    result = SweepResult(paths, units, [s.name for s in spec.summary], output_units,
                         np.array([[_num(m.values[p]) for p in paths] for m in members]).reshape(M, len(paths)),
                         np.full((M, len(spec.summary)), math.nan), ["not run"] * M, [""] * M,
                         [m.variant for m in members], np.zeros(M, dtype=np.int64), np.zeros(M),
                         [m.coords for m in members], plan.axes, plan.random, list(ext0.names), list(ext0.units),
                         executor=ex.describe(), compiles=plan.compiles)
    result.stepper, result.pids, result.loads = [""] * M, [0] * M, [0] * M
    store = _Store(Path(out), scene, plan, result, info, spec) if out is not None else None
    series: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    tally = {"done": 0, "failed": 0}  # (kept as results arrive: a count over all members each time is M^2)

    def take(results: list[MemberResult]) -> None:
        for r in results:
            i = r.index
            if result.status[i] == "not run":
                tally["done"] += 1
                tally["failed"] += r.status not in ("success", "stopped")
            result.status[i], result.message[i] = r.status, r.message
            result.steps[i], result.wall_s[i] = r.steps, r.wall_s
            result.summary[i] = [r.summary.get(n, math.nan) for n in result.outputs]
            result.stepper[i], result.pids[i], result.loads[i] = r.stepper, r.pid, r.loads
            if r.t is not None:
                series[i] = (r.t, r.data)
            if store is not None and not r.resumed and not members[i].invalid:
                store.member(members[i], r)
        if progress is not None and results:
            progress(tally["done"], tally["failed"], M, result.resumed)

    if store is not None:
        store.open()
        resumed = store.resumed() if resume else []
        result.resumed = len(resumed)
        take(resumed)
    take([MemberResult(m.index, "failed", m.invalid, summary={}) for m in members if m.invalid
          and result.status[m.index] == "not run"])
    todo = [m for m in members if result.status[m.index] == "not run"]
    tasks = _tasks(todo, spec, plan, ex)
    late: BaseException | None = None
    try:
        ex.run(ctx, tasks, take)
    except KeyboardInterrupt as exc:
        late = exc
        result.sweep_status = "interrupted"
        result.signal = getattr(exc, "signum", None) or interrupts.last_signal
        left = sum(1 for s in result.status if s == "not run")
        result.sweep_message = (f"interrupted by {interrupts.describe(result.signal)}; {M - left} of {M} members "
                                f"finished and kept")
    if late is None:
        failed = sum(1 for s in result.status if s not in ("success", "stopped"))
        result.sweep_message = f"{M} members, {failed} not successful" + \
            (f", {result.resumed} resumed from {out}" if result.resumed else "")
    result._series = series
    if store is not None:
        result._loader = store.series_of
    result.wall_total_s = time.perf_counter() - clock
    if store is not None:
        try:
            result.files = store.finish(result, plot, plot_against)
        except KeyboardInterrupt as exc:
            late = late or exc
    if late is not None:
        late.result = result  # type: ignore[attr-defined]
        raise late
    return result


def _num(v: Any) -> float:
    """A value as an SI number for the table (a structural value given with units: in base SI units)."""
    try:
        return float(v)
    except (TypeError, ValueError):
        pass
    try:
        from ..units import Quantity

        q = Quantity(v)
        return float(q.to_base_units().magnitude) if hasattr(q, "units") else float(q)
    except Exception:  # noqa: BLE001 - not a quantity pint reads
        return math.nan


def _tasks(todo: list[Any], spec: SweepSpec, plan: SweepPlan, ex: Executor) -> list[Task]:
    """One task per member, or batches: per variant, the members split evenly over the workers."""
    from ..solver.batch import batchable

    tasks: list[Task] = []
    by_key: dict[Any, list[Any]] = {}
    for m in todo:
        by_key.setdefault(m.key, []).append(m)
    for key, ms in by_key.items():
        dae = plan.variants[key].dae
        why = batchable(dae, plan.t_end)
        slots = ex.slots() if spec.batch != "off" else 1
        parts = max(1, min(len(ms), slots), -(-len(ms) // BATCH_MAX))
        use = spec.batch == "on" or (spec.batch == "auto" and len(ms) >= BATCH_MIN * parts)
        if use and not why:
            size = -(-len(ms) // parts)
            for a in range(0, len(ms), size):
                tasks.append(Task(key, [(m.index, m.values) for m in ms[a:a + size]], batch=True))
        else:
            tasks.extend(Task(key, [(m.index, m.values)]) for m in ms)
    return tasks


class _Store:
    """The sweep's output directory (module docstring)."""

    def __init__(self, path: Path, scene: Any, plan: SweepPlan, result: SweepResult, info: dict[str, Any],
                 spec: SweepSpec):
        self.path = path
        self.scene, self.plan, self.result, self.spec = scene, plan, result, spec
        self.info = info
        self.members_dir = path / "members"
        text = scene.spec.source.lines.text
        self.run = RunDir(path, "sweep", {
            "scene": {"name": scene.name, "file": str(Path(scene.file).resolve()) if scene.file and
                      not str(scene.file).startswith("<") else scene.file, "sha256": sha256_text(text)},
            "inputs_sha256": sha256_text(json.dumps(info, sort_keys=True, default=str)),
            "overrides": {"set": info["set"], "t_end": info["t_end"]},
            **versions(scene.built.providers if scene.built else {}),
            "sweep": {"members": len(plan.members), "paths": list(plan.targets), "executor": result.executor,
                      "variants": [v.name for v in spec.variants], "mode": spec.mode, "samples": spec.samples,
                      "sampling": spec.sampling, "seed": spec.seed},
            "columns": [{"name": n, "unit": u} for n, u in zip(*result.table()[:2])]})

    def open(self) -> None:
        self.run.open([("sweep.csv", "csv"), ("sweep.npz", "npz")])
        try:
            self.members_dir.mkdir(exist_ok=True)
        except OSError as exc:
            from ..scenes.outdir import _fs_error

            raise _fs_error(self.members_dir, exc, "make the members' directory") from None

    def dir_of(self, index: int) -> Path:
        return self.members_dir / f"{index:06d}"

    def resumed(self) -> list[MemberResult]:
        """The members whose directories hold a complete run of the same inputs (read back)."""
        out = []
        for m in self.plan.members:
            d = self.dir_of(m.index)
            if not (d / "manifest.json").is_file() or not matches(d, m.sha):
                continue
            try:
                data = json.loads((d / "member.json").read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
            r = MemberResult(m.index, data["status"], data["message"], int(data["steps"]),
                             int(data.get("failed_steps", 0)), float(data["wall_s"]),
                             {k: (math.nan if v is None else float(v)) for k, v in data["summary"].items()},
                             stepper=data.get("stepper", ""), resumed=True)
            out.append(r)
        return out

    def member(self, m: Any, r: MemberResult) -> None:
        """Write member m's directory (atomically: its manifest says complete only once its files are)."""
        d = self.dir_of(m.index)
        rd = RunDir(d, "member", {"inputs_sha256": m.sha, "sweep_run_id": self.run.run_id, "member": m.index,
                                  "variant": m.variant, "values": {k: _json(v) for k, v in m.values.items()}},
                    durable=False)
        with interrupts.deferred():
            rd.prepare()  # (its files are written before its one manifest: a kill before that leaves none)
            body = {"member": m.index, "variant": m.variant, "values": {k: _json(v) for k, v in m.values.items()},
                    "status": r.status, "message": r.message, "steps": r.steps, "failed_steps": r.failed_steps,
                    "wall_s": r.wall_s, "stepper": r.stepper, "batch_size": r.batch_size,
                    "summary": {k: (None if not math.isfinite(v) else v) for k, v in r.summary.items()}}
            tmp = rd.tmp(".json")
            tmp.write_text(json.dumps(body, indent=1, allow_nan=False), encoding="utf-8")
            os.replace(tmp, d / "member.json")
            written = [(d / "member.json", "summary")]
            if r.t is not None:
                tmp = rd.tmp(".npz")
                with open(tmp, "wb") as f:
                    np.savez(f, t=r.t, data=r.data, names=np.array(self.result.names),
                             units=np.array(self.result.series_units))
                os.replace(tmp, d / "series.npz")
                written.append((d / "series.npz", "series"))
            rd.finish(r.status, r.message, written, 0 if r.t is None else len(r.t),
                      None if r.t is None or not len(r.t) else float(r.t[-1]))

    def series_of(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        p = self.dir_of(index) / "series.npz"
        if not p.is_file():
            return None
        with np.load(p) as z:
            return z["t"], z["data"]

    def finish(self, result: SweepResult, plot: bool, against: str | None) -> list[Path]:
        """sweep.csv, sweep.npz, sweep.png and the completed manifest."""
        cols, units, rows = result.table()
        files: list[tuple[Path, str]] = []
        with interrupts.deferred():
            tmp = self.run.tmp(".csv")
            with open(tmp, "w", encoding="utf-8", newline="") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow([f"{c} [{u}]" if u else c for c, u in zip(cols, units)])
                w.writerows(rows)
            os.replace(tmp, self.run.file(".csv"))
            files.append((self.run.file(".csv"), "csv"))
            tmp = self.run.tmp(".npz")
            arrays: dict[str, Any] = {"member": np.arange(len(result)), "variant": np.array(
                [v or "" for v in result.variant]), "status": np.array(result.status), "message": np.array(
                result.message), "steps": result.steps, "wall_s": result.wall_s}
            for j, p in enumerate(result.paths):
                arrays[p] = result.values[:, j]
            for j, o in enumerate(result.outputs):
                arrays[o] = result.summary[:, j]
            with open(tmp, "wb") as f:
                np.savez(f, **arrays, names=np.array(cols), units=np.array(units),
                         sweep_status=np.array(result.sweep_status), sweep_message=np.array(result.sweep_message))
            os.replace(tmp, self.run.file(".npz"))
            files.append((self.run.file(".npz"), "npz"))
        if plot:
            try:
                tmp = self.run.tmp(".png")
                if result.plot(tmp, against=against) is not None:
                    with interrupts.deferred():
                        os.replace(tmp, self.run.file(".png"))
                    files.append((self.run.file(".png"), "plot"))
            except OSError:
                pass
        status = "interrupted" if result.sweep_status == "interrupted" else (
            "success" if all(s in ("success", "stopped") for s in result.status) else "failed")
        self.run.finish(status, result.sweep_message, files, len(result), None)
        return [p for p, _ in files]


def _json(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else repr(v)
    if isinstance(v, (int, str)) or v is None:
        return v
    return str(v)
