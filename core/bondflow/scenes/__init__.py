"""Scenes: a system described in a TOML file, built and simulated by name.

``bondflow.scenes.load(path)`` reads a scene file (format: docs/scene-format.md)
and returns a :class:`Scene`; ``scene.build()`` makes the :class:`bondflow.Model`,
``scene.compile()`` the :class:`~bondflow.CompiledDAE`, ``scene.run()`` simulates
and returns the recorded outputs. The ``bondflow run/check/describe`` commands
are thin layers over the same calls. Every problem with a scene is a
:class:`SceneError` naming the file and line.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from .build import Built, build_model, compile_error
from .schema import SceneError, SceneSpec, parse_scene, read_scene

__all__ = ["Scene", "SceneError", "load", "loads"]


class Scene:
    """A scene read from a file (or text). Build, compile and run it with the scene's names.

    Attributes: ``spec`` (the checked :class:`~.schema.SceneSpec`), ``name``, ``file``; after
    :meth:`build`: ``built`` (paths, types, providers); after :meth:`compile`: ``dae``, and the wall times
    ``build_s`` [s] (read, construct and compile).
    """

    def __init__(self, spec: SceneSpec, read_s: float = 0.0):
        self.spec = spec
        self.name = spec.name
        self.file = spec.source.file
        self.built: Built | None = None
        self.dae: Any = None
        self.read_s = read_s
        self.construct_s = 0.0
        self.compile_s = 0.0
        self.plugins_before: set[str] = set()

    @property
    def build_s(self) -> float:
        return self.read_s + self.construct_s + self.compile_s

    def build(self) -> Any:
        """The scene's :class:`bondflow.Model` (a new one each call). Raises :class:`SceneError`."""
        from .. import plugins

        self.plugins_before = {p.label for p in plugins.loaded_plugins()}
        t0 = time.perf_counter()
        self.built = build_model(self.spec)
        self.construct_s = time.perf_counter() - t0
        return self.built.model

    def compile(self, *, eliminate: bool = False) -> Any:
        """Build and compile; returns the :class:`~bondflow.CompiledDAE` (with ``eliminate``, the
        :class:`~bondflow.compile.eliminate.ReducedDAE` of ``Model.compile(eliminate=True)``). Raises
        :class:`SceneError`."""
        from ..components import ModelError
        from ..compile import StructuralError
        from ..units import UnitError

        model = self.build()
        t0 = time.perf_counter()
        try:
            self.dae = model.compile(eliminate=eliminate) if eliminate else model.compile()
        except (ModelError, UnitError, StructuralError, KeyError) as exc:
            raise compile_error(exc, self.built, self.spec) from None
        self.compile_s = time.perf_counter() - t0
        return self.dae

    def outputs(self):
        """The :class:`~.outputs.OutputPlan` against the compiled DAE (compiles first if needed)."""
        from .outputs import OutputPlan, check_plot_panels

        if self.dae is None:
            self.compile()
        plan = OutputPlan(self.dae, self.spec)
        check_plot_panels(plan, self.spec)
        return plan

    def settings(self, t_end: float | None = None) -> dict[str, Any]:
        """The solver settings of ``[simulation]`` (t_end [s], rtol, atol, t_eval, options)."""
        from .run import solver_settings

        return solver_settings(self.spec, t_end)

    def check(self, t_end: float | None = None) -> Any:
        """Everything but the simulation: build, compile, outputs, settings and the start (values that are not
        finite, a singular iteration matrix: :func:`bondflow.compile.diagnose.check_start`), all that
        :meth:`run` checks before it integrates. ``t_end`` [s] overrides the scene's. Returns the OutputPlan.
        Raises :class:`SceneError`."""
        plan = self.outputs()
        self.settings(t_end)
        self.check_start()
        return plan

    def check_start(self) -> None:
        """:func:`bondflow.compile.diagnose.check_start` of the compiled scene, as a :class:`SceneError` at the
        line of a component involved."""
        from ..compile.diagnose import StartError, check_start

        if self.dae is None:
            self.compile()
        try:
            check_start(self.dae)
        except StartError as exc:
            raise compile_error(exc, self.built, self.spec) from None

    def run(self, out_dir: str | Path | None = None, *, t_end: float | None = None, progress=None,
            formats: tuple[str, ...] = ("csv", "npz"), plot: bool | None = None):
        """Simulate. With ``out_dir``, stream the outputs there (CSV, .npz) as they are computed and write the
        plot (when matplotlib is installed and ``plot`` is not False), with a manifest; outputs of an earlier
        run there are moved aside first (:mod:`.outdir`). Returns a :class:`~.run.RunResult`.

        Everything :meth:`check` checks is checked first. A failing or interrupted simulation does not raise:
        the result's ``status`` says so and holds (and the files keep) everything up to that time. A bad
        scene, or an output directory that cannot be written, raises :class:`SceneError`.
        """
        from . import interrupts
        from .outdir import RunDir
        from .run import RunResult, simulate, write_plot

        plan = self.check(t_end)
        settings = self.settings(t_end)
        out = RunDir(out_dir, _stem(self.name), self._manifest_info(plan, t_end, formats)) \
            if out_dir is not None else None
        t0 = time.perf_counter()
        res, rec, message, signum, late = simulate(self.dae, plan, settings, out, progress, formats)
        solve_s = time.perf_counter() - t0
        data = rec.data()
        result = RunResult(res, data[:, 0], data[:, 1:], plan.names, plan.units, list(rec.files), self.build_s,
                           solve_s, message, signum, rec.write_error, out)
        if out is None or rec.write_error is not None:
            if late is not None:
                late.result = result  # type: ignore[attr-defined]
                raise late
            return result
        want_plot = self.spec.outputs.plot if plot is None else (self.spec.outputs.plot if plot else False)
        try:
            if want_plot is not False and len(result.t):
                tmp = out.tmp(".png")
                png = write_plot(tmp, result.t, result.data, plan.names, plan.units, want_plot,
                                 f"{self.name}: {res.status}")
                if png is not None:
                    with interrupts.deferred():
                        os.replace(tmp, out.file(".png"))
                    result.files.append(out.file(".png"))
        except KeyboardInterrupt as exc:  # (during the plot: the data files are complete; the plot is left out)
            late = exc
            out.tmp(".png").unlink(missing_ok=True)
        except OSError as exc:
            result.write_error = f"the plot: {type(exc).__name__}: {exc.strerror or exc}"
        roles = {".csv": "csv", ".npz": "npz", ".png": "plot"}
        try:
            out.finish(res.status, message, [(f, roles.get(f.suffix, "data")) for f in result.files], len(result.t),
                       float(result.t[-1]) if len(result.t) else None)
        except KeyboardInterrupt as exc:
            late = late or exc
        except OSError as exc:
            result.write_error = f"the manifest: {type(exc).__name__}: {exc.strerror or exc}"
        if late is not None:
            late.result = result  # type: ignore[attr-defined]  (the command says the outputs are complete)
            raise late
        return result

    def sweep(self, vary: dict[str, Any] | None = None, *, executor: Any = None, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, out: str | Path | None = None,
              t_end: float | None = None, progress: Any = None, plot: bool = True, resume: bool = True,
              plot_against: str | None = None, **options: Any):
        """Run a sweep of this scene and return a :class:`~bondflow.sweeps.SweepResult`.

        ``vary``: {dotted path: values}, each a list (``["1 kohm", "2 kohm"]``), a range (``"1 kN/m .. 100 kN/m,
        21, log"``) or a distribution (``"normal 5 %"``), added to the scene's ``[sweep]`` table (the grammar:
        :mod:`bondflow.sweeps.spec`); ``options``: ``mode`` ("grid" or "zip"), ``samples``, ``sampling``
        ("random", "lhs", "sobol"), ``seed``, ``variants``, ``summary``, ``series``, ``timeout``, ``batch``,
        ``eliminate`` (as the table's keys). ``executor``: "serial", "processes" (the default: one worker
        process per core) or "dask" (``scheduler``: an address, else a LocalCluster; or ``client``: a
        ``distributed.Client``), or an :class:`~bondflow.sweeps.Executor`; ``workers``: how many. ``out``: write
        the summary (sweep.csv, .npz, .png), each member's result and a manifest there, resuming a sweep of the
        same inputs that was stopped (``resume``). ``progress``: a
        :class:`~bondflow.sweeps.SweepProgress` or a callable ``(done, failed, total, eta_s)``.

        Every value is checked (units, bounds) before anything runs: a :class:`SceneError` names the line of the
        scene or the argument. A member that fails is recorded and the others go on.
        """
        from ..sweeps import SweepProgress, build_spec, run_sweep

        spec = build_spec(self.spec.sweep, vary, file=self.file, label="Scene.sweep", **options)
        if not spec.vary and not spec.variants:
            raise SceneError(self.file, None, "nothing to sweep: give values to vary (scene.sweep({\"r.R\": [...]}) "
                                              "or a [sweep.vary] table) or [sweep.variants]")
        if progress is not None and not isinstance(progress, SweepProgress):
            progress = SweepProgress(callback=progress)
        return run_sweep(self, spec, executor=executor, workers=workers, scheduler=scheduler, client=client,
                         out=out, t_end=t_end, progress=progress, plot=plot, resume=resume,
                         plot_against=plot_against)

    def _manifest_info(self, plan: Any, t_end: float | None, formats: tuple[str, ...]) -> dict[str, Any]:
        """What the manifest records of this run besides its status and files (see :mod:`.outdir`)."""
        from .outdir import sha256_text, versions

        text = self.spec.source.lines.text
        sets = {k: v for k, (v, p) in self.spec.parameters.items() if p == ("--set",)}
        inputs = json.dumps({"scene": text, "set": sets, "t_end": t_end}, sort_keys=True, default=str)
        return {"scene": {"name": self.name, "file": str(Path(self.file).resolve()) if self.file and
                          not self.file.startswith("<") else self.file, "sha256": sha256_text(text)},
                "inputs_sha256": sha256_text(inputs), "overrides": {"set": sets, "t_end": t_end},
                **versions(self.built.providers if self.built else {}),
                "columns": [{"name": n, "unit": u} for n, u in [("t", "s"), *zip(plan.names, plan.units)]]}

    def describe(self, limit: int = 400) -> str:
        """What ``bondflow describe`` prints: components, effects, plugins, variables by kind, equations."""
        from .describe import describe_scene

        if self.dae is None:
            self.compile()
        return describe_scene(self, limit)

    def __repr__(self) -> str:
        return f"<Scene {self.name!r} from {self.file}>"


def _stem(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "scene"


def load(path: str | Path) -> Scene:
    """Read the scene file at ``path``. Raises :class:`SceneError` (file and line) for a bad scene."""
    t0 = time.perf_counter()
    spec = read_scene(path)
    return Scene(spec, time.perf_counter() - t0)


def loads(text: str, name: str = "scene", file: str = "<scene>") -> Scene:
    """A scene from TOML text; ``file`` names it in error messages."""
    t0 = time.perf_counter()
    spec = parse_scene(text, file, name)
    return Scene(spec, time.perf_counter() - t0)
