"""Sweeps, Monte Carlo and ensembles: one scene compiled once per structural variant, run for many
parameter values, on this process, all cores, or a Dask cluster.

``scene.sweep({...})`` (:meth:`bondflow.scenes.Scene.sweep`), the ``[sweep]`` table of a scene and
``bondflow sweep SCENE`` describe a sweep in one grammar (:mod:`.spec`); :mod:`.members` makes and
checks its members, :mod:`.worker` runs them (one at a time, or many together in one batched solver run
of a small model: :mod:`bondflow.solver.batch`), :mod:`.executors` decides where, :mod:`.run` writes
the outputs as results arrive and resumes a sweep that was stopped, and :mod:`.results` gives back a
:class:`SweepResult` (summary table, series, pandas, xarray, a plot).
"""

from __future__ import annotations

from typing import Any

from .executors import DaskExecutor, Executor, ProcessExecutor, SerialExecutor, make_executor
from .results import SweepResult
from .run import SweepProgress, run_sweep
from .spec import SweepError, SweepSpec, Where, parse_summary, parse_variant, parse_vary

__all__ = ["SweepResult", "SweepSpec", "SweepError", "SweepProgress", "Executor", "SerialExecutor",
           "ProcessExecutor", "DaskExecutor", "make_executor", "run_sweep", "build_spec", "Where", "parse_summary",
           "parse_variant", "parse_vary"]


def build_spec(base: SweepSpec | None = None, vary: dict[str, Any] | None = None, *, file: str = "<sweep>",
               label: str = "sweep", **options: Any) -> SweepSpec:
    """A :class:`SweepSpec` from Python values: ``vary`` {path: list, range or distribution string} added to
    ``base`` (a scene's ``[sweep]``, whose varied paths it replaces where it names them), and the options
    ``mode``, ``samples``, ``sampling``, ``seed``, ``variants`` {name: {"on": [...], "off": [...]}},
    ``summary`` ({name: "STAT(NAME)"} or a list), ``series``, ``timeout`` (a time), ``batch`` ("auto", "on",
    "off" or a bool), ``eliminate``."""
    import copy

    from . import spec as sp

    out = copy.deepcopy(base) if base is not None else SweepSpec()
    if vary:
        given = {p: sp.parse_vary(p, v, Where(f"{label}: {p!r}", file)) for p, v in vary.items()}
        out.vary = [v for v in out.vary if v.path not in given] + list(given.values())
    for key, value in options.items():
        if value is None:
            continue
        w = Where(f"{label}: {key}", file)
        if key == "mode":
            if value not in ("grid", "zip"):
                raise w.error(f"expected 'grid' or 'zip', got {value!r}")
            out.mode, out.where_mode = value, w
        elif key == "samples":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise w.error(f"expected an integer >= 1, got {value!r}")
            out.samples, out.where_samples = value, w
        elif key == "sampling":
            if value not in sp.SAMPLINGS:
                raise w.error(f"expected one of {', '.join(sp.SAMPLINGS)}, got {value!r}")
            out.sampling = value
        elif key == "seed":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise w.error(f"expected an integer >= 0, got {value!r}")
            out.seed = value
        elif key == "variants":
            out.variants = [sp.parse_variant(n, v, Where(f"{label}: variant {n}", file)) for n, v in value.items()]
        elif key == "summary":
            items = value.items() if isinstance(value, dict) else [(None, v) for v in value]
            out.summary = [sp.parse_summary(n, v, Where(f"{label}: summary {n or v}", file)) for n, v in items]
        elif key in ("series", "eliminate"):
            setattr(out, key, bool(value))
        elif key == "timeout":
            out.timeout = sp.timeout_value(value, w)
        elif key == "batch":
            out.batch = sp.batch_value(value, w)
        else:
            raise TypeError(f"unknown sweep option {key!r}")
    return out
