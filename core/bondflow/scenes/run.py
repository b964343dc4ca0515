"""Simulating a scene and writing its outputs as they are computed.

The solver's ``on_step`` callback hands every output point to a :class:`Recorder`, which keeps the
variables the outputs need and, every ``FLUSH_ROWS`` points or ``FLUSH_SECONDS``, appends the recorded
columns to

* ``<name>.partial.csv``: header ``t [s],c.port.e [V],...`` (SI units), one row per point (the ``csv``
  module's quoting: a name with a comma or a quote reads back as one cell);
* ``<name>.partial.npy``: the same columns as a numpy array file of one named field per column (``t``
  first), whose header (``numpy.lib.format``'s, with room for the row count to grow) is rewritten at
  every flush, so it always loads: ``np.load(path)["t"]``.

Each flush writes a block to both or, for a Ctrl-C or SIGTERM in the middle of it, to neither
(:func:`~.interrupts.deferred`). When the run ends, however it ends (success, failure, an interrupt), the
rest is flushed, ``<name>.npz`` (``t``, one array per name, ``names``, ``units``, ``status``,
``message``, ``run_id``) is written and the CSV renamed to ``<name>.csv``; :mod:`.outdir` says in which
order, and what a hard kill leaves (the partial files and a manifest saying so, never a mix of runs).
"""

from __future__ import annotations

import ast
import csv
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any
from collections.abc import Callable

import numpy as np
from numpy.lib import format as npformat

from ..validation import SettingError, check_output_count, simulation_settings, time_value
from . import interrupts
from .outdir import RunDir
from .outputs import OutputPlan
from .lines import Path as KeyPath
from .schema import SceneError, SceneSpec

FLUSH_ROWS = 2000
FLUSH_SECONDS = 0.5


def solver_settings(spec: SceneSpec, t_end_override: float | None = None) -> dict[str, Any]:
    """The keyword arguments of :func:`bondflow.solver.solve` from ``[simulation]`` (t_end first), checked by
    :func:`bondflow.validation.simulation_settings`, the check the Python API makes too; an error is a
    :class:`SceneError` at the line of the setting. With ``t_end_override`` (``--t-end``), output times
    after it are left out."""
    sim = spec.simulation
    src = spec.source
    p = ("simulation",)
    if sim is None:
        if t_end_override is None:
            raise SceneError(src.file, None, "the scene has no [simulation] table; add one with an end time, e.g. "
                                             "[simulation] t_end = \"1 s\" (or give --t-end)")
        return _checked(src, {"t_end": t_end_override}, {})

    def time_of(v: Any, path, what: str) -> float:
        try:
            return time_value(v, what)
        except SettingError as exc:
            raise src.error(path, str(exc)) from None

    t_end = t_end_override if t_end_override is not None else time_of(sim.t_end, p + ("t_end",), "t_end")
    if not t_end > 0:
        raise src.error(p + ("t_end",), f"t_end must be positive, got {sim.t_end!r}")
    kw: dict[str, Any] = {"t_end": t_end, "rtol": sim.rtol, "atol": sim.atol}
    where: dict[str, KeyPath] = {"t_end": p + ("t_end",), "rtol": p + ("rtol",), "atol": p + ("atol",)}
    if sim.points is not None:
        check_or_raise(src, p + ("points",), sim.points, "points")
        kw["t_eval"] = np.linspace(0.0, t_end, sim.points)
        where["t_eval"] = p + ("points",)
    elif sim.interval is not None:
        dt = time_of(sim.interval, p + ("interval",), "interval")
        if not dt > 0:
            raise src.error(p + ("interval",), f"interval must be positive, got {sim.interval!r}")
        check_or_raise(src, p + ("interval",), t_end / dt + 1, "interval")
        n = int(math.floor(t_end / dt + 1e-9))
        ts = np.arange(n + 1) * dt
        if abs(ts[-1] - t_end) < 1e-9 * t_end:
            ts[-1] = t_end  # 600 * 0.1 ms is 60.000000000000005 ms: the last output is t_end itself
        else:
            ts = np.append(ts, t_end)
        kw["t_eval"] = ts
        where["t_eval"] = p + ("interval",)
    elif sim.times is not None:
        ts = np.array([time_of(v, p + ("times", i), f"times[{i}]") for i, v in enumerate(sim.times)])
        if t_end_override is not None:
            ts = ts[(ts >= 0) & (ts <= t_end)]  # --t-end shortens the run: its later outputs are left out
            if not len(ts):
                raise SceneError(src.file, None, f"--t-end {t_end:g} s: none of the output times of [simulation] "
                                                 f"times lies within it")
        if np.any(np.diff(ts) <= 0) or ts[0] < 0 or ts[-1] > t_end:
            raise src.error(p + ("times",), f"times must increase and lie within [0, t_end = {t_end:g} s]")
        kw["t_eval"] = ts
        where["t_eval"] = p + ("times",)
    for key, v in sim.options.items():
        if key == "tstops" and t_end_override is not None:
            # --t-end shortens the run: its later stop times are left out
            v = [x for i, x in enumerate(v) if time_of(x, p + (key, i), f"tstops[{i}]") <= t_end]
        kw[key] = v
        where[key] = p + (key,)
    return _checked(src, kw, where)


def check_or_raise(src, path, count: float, what: str) -> None:
    try:
        check_output_count(count, what)
    except SettingError as exc:
        raise src.error(path, str(exc)) from None


def _checked(src, kw: dict[str, Any], where: dict[str, Any]) -> dict[str, Any]:
    """``kw`` through the shared check; its errors at the line of the setting (``--t-end`` has none)."""
    t_end = kw.pop("t_end")
    try:
        return simulation_settings(t_end, **kw)
    except SettingError as exc:
        if exc.option in where:
            raise src.error(where[exc.option], str(exc)) from None
        raise SceneError(src.file, None, str(exc)) from None


# ----- streaming ------------------------------------------------------------------------------
def _npy_header(names: list[str], rows: int) -> bytes:
    """The header of the partial .npy: (rows,) records of one float64 field per name, as numpy.lib.format
    writes it (padded so that the row count can grow to 21 digits with the header's length unchanged)."""
    import io

    d = {"descr": [(n, "<f8") for n in names], "fortran_order": False, "shape": (rows,)}
    buf = io.BytesIO()
    try:
        npformat.write_array_header_1_0(buf, d)
    except ValueError:  # (a header over 64 KiB: thousands of columns)
        buf = io.BytesIO()
        npformat.write_array_header_2_0(buf, d)
    return buf.getvalue()


class Recorder:
    """Receives output points (t, y) from the solver and streams the recorded columns to disk.

    ``out=None`` keeps everything in memory only (the Python API's default); else ``out`` is the run's
    :class:`~.outdir.RunDir` (made, and an earlier run moved aside, here: before anything is written).
    """

    def __init__(self, plan: OutputPlan, out: RunDir | None, formats: tuple[str, ...] = ("csv", "npz")):
        self.plan = plan
        self.out = out
        self.formats = formats
        self._t: list[float] = []
        self._rows: list[np.ndarray] = []
        self.chunks: list[np.ndarray] = []  # (m, 1 + k) blocks already flushed
        self.rows = 0
        self._last = time.perf_counter()
        self._csv: IO[str] | None = None
        self._writer: Any = None
        self._npy: IO[bytes] | None = None
        self.files: list[Path] = []  # the final files, once written
        self.write_error: str | None = None
        self.columns = ["t", *plan.names]
        if out is None:
            return
        partial = []
        if "csv" in formats:
            partial.append((f"{out.stem}.partial.csv", "csv"))
        if "npz" in formats:
            partial.append((f"{out.stem}.partial.npy", "npy"))
        out.open(partial)
        with interrupts.deferred():
            try:
                if "csv" in formats:
                    self._csv = open(out.file(".partial.csv"), "w", encoding="utf-8", newline="")
                    self._writer = csv.writer(self._csv, lineterminator="\n")
                    self._writer.writerow([f"{n} [{u}]" if u else n
                                           for n, u in [("t", "s"), *zip(plan.names, plan.units)]])
                    self._csv.flush()
                if "npz" in formats:
                    self._npy = open(out.file(".partial.npy"), "wb")
                    self._npy.write(_npy_header(self.columns, 0))
                    self._npy.flush()
            except OSError as exc:
                raise SceneError(str(out.path), None, f"cannot write the outputs there: {exc.strerror or exc}") \
                    from None

    def __call__(self, t: float, y: np.ndarray) -> None:
        self._t.append(t)
        self._rows.append(y[self.plan.needed])
        now = time.perf_counter()
        if len(self._t) >= FLUSH_ROWS or now - self._last > FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        if not self._t:
            return
        with interrupts.deferred():
            self._flush()

    def _flush(self) -> None:
        t = np.array(self._t)
        rows = np.array(self._rows).reshape(len(t), len(self.plan.needed))
        self._t, self._rows = [], []
        with np.errstate(all="ignore"):
            cols = self.plan.columns_of(t, rows)
        block = np.column_stack([t, cols])
        self.chunks.append(block)
        self.rows += len(t)
        if self.write_error is not None:
            return  # (the disk refused an earlier block: the rest is kept in memory only)
        try:
            if self._csv is not None:
                self._writer.writerows(block.tolist())
                self._csv.flush()
            if self._npy is not None:
                self._npy.write(np.ascontiguousarray(block, dtype="<f8").tobytes())
                self._npy.seek(0)
                self._npy.write(_npy_header(self.columns, self.rows))
                self._npy.seek(0, os.SEEK_END)
                self._npy.flush()
        except OSError as exc:  # (a full disk): the run goes on; its end says what was not written
            self.write_error = f"{type(exc).__name__}: {exc.strerror or exc}"
        self._last = time.perf_counter()

    def t_last(self) -> float | None:
        """The time [s] of the last output point received (flushed or not), None before the first."""
        if self._t:
            return float(self._t[-1])
        return float(self.chunks[-1][-1, 0]) if self.chunks else None

    def data(self) -> np.ndarray:
        k = 1 + len(self.plan.names)
        return np.concatenate(self.chunks) if self.chunks else np.zeros((0, k))

    def close(self, status: str, message: str) -> None:
        """Flush what is left, write the .npz and rename the CSV into place (whatever the status)."""
        self.flush()
        out = self.out
        with interrupts.deferred():
            for fh in (self._csv, self._npy):
                if fh is not None:
                    try:
                        fh.close()
                    except OSError as exc:
                        self.write_error = self.write_error or f"{type(exc).__name__}: {exc.strerror or exc}"
            self._csv = self._npy = None
            if out is None or self.write_error is not None:
                return
            try:
                if "npz" in self.formats:
                    data = self.data()
                    arrays = {"t": data[:, 0]}
                    for j, name in enumerate(self.plan.names):
                        arrays[name] = data[:, 1 + j]
                    tmp = out.tmp(".npz")
                    with open(tmp, "wb") as f:
                        np.savez(f, **arrays, names=np.array(self.plan.names), units=np.array(self.plan.units),
                                 status=np.array(status), message=np.array(message), run_id=np.array(out.run_id))
                    os.replace(tmp, out.file(".npz"))
                    self.files.append(out.file(".npz"))
                if "csv" in self.formats:
                    os.replace(out.file(".partial.csv"), out.file(".csv"))
                    self.files.insert(0, out.file(".csv"))
                if "npz" in self.formats:
                    out.file(".partial.npy").unlink(missing_ok=True)
            except OSError as exc:
                self.write_error = f"{type(exc).__name__}: {exc.strerror or exc}"


# ----- progress -------------------------------------------------------------------------------
class StatusLine:
    """One line of ``stream`` rewritten in place: shown only on a terminal (or with ``force``), only after
    ``delay`` seconds and at most ten times a second; :meth:`finish` ends it."""

    def __init__(self, stream: IO[str] | None = None, delay: float = 1.0, force: bool = False):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = force or bool(getattr(self.stream, "isatty", lambda: False)())
        self.delay = delay
        self.start = time.perf_counter()
        self._last = 0.0
        self.shown = False

    def due(self, now: float, last: bool = False) -> bool:
        """Whether to write the line now (``last``: the final state, written whatever the delay)."""
        if not self.enabled or (not last and (now - self.start < self.delay or now - self._last < 0.1)):
            return False
        self._last = now
        return True

    def show(self, text: str) -> None:
        self.stream.write(f"\r{text}")
        self.stream.flush()
        self.shown = True

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


class ProgressBar(StatusLine):
    """A one-line progress bar on ``stream``, shown only on a terminal and only after ``delay`` seconds."""

    def __init__(self, stream: IO[str] | None = None, delay: float = 1.0, width: int = 30):
        super().__init__(stream, delay)
        self.width = width

    def __call__(self, t: float, fraction: float) -> None:
        now = time.perf_counter()
        if not self.due(now):
            return
        fraction = min(max(fraction, 0.0), 1.0)
        n = int(round(fraction * self.width))
        self.show(f"[{'#' * n}{'.' * (self.width - n)}] {100 * fraction:5.1f}%  t = {t:.4g} s  "
                  f"{now - self.start:.1f} s ")


# ----- plots ----------------------------------------------------------------------------------
def write_plot(path: Path, t: np.ndarray, data: np.ndarray, names: list[str], units: list[str],
               panels: bool | list[list[str]], title: str) -> Path | None:
    """PNG of the recorded columns (one panel per unit, or the panels given); None without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    if isinstance(panels, list):
        groups = panels
    else:
        by_unit: dict[str, list[str]] = {}
        for n, u in zip(names, units):
            by_unit.setdefault(u, []).append(n)
        groups = list(by_unit.values())
    if not groups:
        return None
    fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(8, 2.4 * len(groups) + 0.6), squeeze=False)
    for ax, group in zip(axes[:, 0], groups):
        for n in group:
            j = names.index(n)
            ax.plot(t, data[:, j], label=n)
        gu = {units[names.index(n)] for n in group}
        ax.set_ylabel(", ".join(sorted(u or "1" for u in gu)))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


@dataclass
class RunResult:
    """What :meth:`Scene.run` returns.

    ``results``: the solver's :class:`~bondflow.solver.Results`; ``t`` (m,) [s] and ``data`` (m, k): the
    recorded columns ``names`` in ``units`` (SI); ``files``: what was written (final names); ``build_s`` /
    ``solve_s``: wall times [s]; ``status`` as the solver's; ``message``: the solver's, or for an interrupted
    run what interrupted it and when; ``signal``: the number of the signal that interrupted it (None for a
    Ctrl-C of unknown origin or no interrupt); ``write_error``: why the outputs could not all be written
    (a full disk), else None; ``out``: the run's :class:`~.outdir.RunDir` (None in memory).
    """

    results: Any
    t: np.ndarray
    data: np.ndarray
    names: list[str]
    units: list[str]
    files: list[Path] = field(default_factory=list)
    build_s: float = 0.0
    solve_s: float = 0.0
    text: str | None = None
    signal: int | None = None
    write_error: str | None = None
    out: RunDir | None = None

    @property
    def status(self) -> str:
        return self.results.status

    @property
    def message(self) -> str:
        return self.text if self.text is not None else self.results.message

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"{name!r} is not recorded; recorded: {', '.join(self.names)}") from None


def simulate(dae, plan: OutputPlan, settings: dict[str, Any], out: RunDir | None,
             progress: Callable[[float, float], Any] | None = None, formats: tuple[str, ...] = ("csv", "npz")
             ) -> tuple[Any, Recorder, str, int | None, KeyboardInterrupt | None]:
    """Solve with streaming output; returns (Results, Recorder, the run's message, the interrupting signal, an
    interrupt that arrived while the files were finished, for the caller to raise once it has done the rest).

    The message is the solver's, but for an interrupt (which signal, at what time: said once) and a failure
    at the very start whose iteration matrix is singular there (the components involved,
    :func:`bondflow.compile.diagnose.explain_singular_start`)."""
    from ..compile.diagnose import explain_singular_start
    from ..solver import solve

    interrupts.last_signal = None
    try:
        rec = Recorder(plan, out, formats)
    except KeyboardInterrupt as exc:  # (while the directory was prepared: its manifest says partial)
        exc.out_dir = out.path if out is not None else None  # type: ignore[attr-defined]
        raise
    kw = dict(settings)
    t_end = kw.pop("t_end")
    try:
        res = solve(dae, t_end, on_step=rec, progress=progress, **kw)
    except BaseException as exc:  # (solve keeps its results; this is an interrupt outside its loop)
        interrupted = isinstance(exc, KeyboardInterrupt)
        rec.close("interrupted" if interrupted else "failed",
                  f"interrupted by {interrupts.describe(getattr(exc, 'signum', None))} before the first output "
                  f"time" if interrupted else f"{type(exc).__name__}: {exc}")
        exc.out_dir = out.path if out is not None else None  # type: ignore[attr-defined]
        raise
    message, signum = res.message, None
    if res.status == "interrupted":
        signum = interrupts.last_signal
        t_last = rec.t_last()
        message = (f"interrupted by {interrupts.describe(signum)}"
                   + (f" at t = {t_last:.6g} s" if t_last is not None else " before the first output time"))
    elif res.status == "failed" and "singular" in message and (len(res.t) <= 1 or res.t[-1] <= dae.t0):
        why = explain_singular_start(dae)
        if why:
            message += "; " + why
    late = None
    try:
        rec.close(res.status, message)
    except KeyboardInterrupt as exc:  # (held off while the files were finished; raised by the caller when done)
        late = exc
    return res, rec, message, signum, late


def literal(text: str) -> Any:
    """A value from the command line (``--set r.R=2kohm``): a number if it reads as one (``inf`` and ``nan``
    too, so that they are refused as numbers, not as unit strings), else the string."""
    try:
        return float(text)
    except ValueError:
        pass
    try:
        v = ast.literal_eval(text)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    except (ValueError, SyntaxError):
        pass
    return text.strip()
