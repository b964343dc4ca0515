"""Simulating a scene and writing its outputs as they are computed.

The solver's ``on_step`` callback hands every output point to a
:class:`Recorder`, which keeps the variables the outputs need and, every
``FLUSH_ROWS`` points or ``FLUSH_SECONDS``, appends the recorded columns to

* ``<name>.csv``: header ``t [s],c.port.e [V],...`` (SI units), one row per point;
* ``<name>.partial.npy``: the same columns as a numpy array file whose header is
  rewritten at every flush, so it is always a valid ``np.load``-able (m, 1 + k)
  array of what has been computed.

When the run ends, however it ends (success, failure, Ctrl-C), the rest is
flushed and ``<name>.npz`` (``t``, one array per name, ``names``, ``units``,
``status``, ``message``) replaces the partial file. A hard kill leaves the CSV
and the partial file.
"""

from __future__ import annotations

import ast
import contextlib
import math
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Callable

import numpy as np

from ..units import UnitError, to_si
from .outputs import OutputPlan
from .schema import SceneError, SceneSpec

FLUSH_ROWS = 2000
FLUSH_SECONDS = 0.5


@contextlib.contextmanager
def _interrupt_after() -> Any:
    """A Ctrl-C (SIGINT) during the block is raised as KeyboardInterrupt when it ends, so that a flush
    writes a block to every file or to none (a SIGINT in the middle of one left the CSV 2,000 rows
    short of the .npz). Only in the main thread, where Python delivers signals."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if caught:
            raise KeyboardInterrupt
_NPY_HEADER = 128  # bytes, including the magic string: room for any shape


def solver_settings(spec: SceneSpec, t_end_override: float | None = None) -> dict[str, Any]:
    """The keyword arguments of :func:`bondflow.solver.solve` from ``[simulation]`` (t_end first)."""
    sim = spec.simulation
    src = spec.source
    if sim is None:
        if t_end_override is None:
            raise SceneError(src.file, None, "the scene has no [simulation] table; add one with an end time, e.g. "
                                             "[simulation] t_end = \"1 s\" (or give --t-end)")
        return {"t_end": t_end_override}

    def time_of(v: Any, path, what: str) -> float:
        if isinstance(v, bool):
            raise src.error(path, f"{what}: expected a time (e.g. \"5 ms\" or seconds), got {v!r}")
        try:
            return to_si(v, "s", what)
        except UnitError as exc:
            raise src.error(path, str(exc)) from None

    p = ("simulation",)
    t_end = t_end_override if t_end_override is not None else time_of(sim.t_end, p + ("t_end",), "t_end")
    if not t_end > 0:
        raise src.error(p + ("t_end",), f"t_end must be positive, got {sim.t_end!r}")
    kw: dict[str, Any] = {"t_end": t_end, "rtol": sim.rtol, "atol": sim.atol}
    if sim.points is not None:
        kw["t_eval"] = np.linspace(0.0, t_end, sim.points)
    elif sim.interval is not None:
        dt = time_of(sim.interval, p + ("interval",), "interval")
        if not dt > 0:
            raise src.error(p + ("interval",), f"interval must be positive, got {sim.interval!r}")
        n = int(math.floor(t_end / dt + 1e-9))
        ts = np.arange(n + 1) * dt
        if abs(ts[-1] - t_end) < 1e-9 * t_end:
            ts[-1] = t_end  # 600 * 0.1 ms is 60.000000000000005 ms: the last output is t_end itself
        else:
            ts = np.append(ts, t_end)
        kw["t_eval"] = ts
    elif sim.times is not None:
        ts = np.array([time_of(v, p + ("times", i), f"times[{i}]") for i, v in enumerate(sim.times)])
        if np.any(np.diff(ts) <= 0) or ts[0] < 0 or ts[-1] > t_end:
            raise src.error(p + ("times",), f"times must increase and lie within [0, t_end = {t_end:g} s]")
        kw["t_eval"] = ts
    for key, v in sim.options.items():
        if key in ("max_step", "h0"):
            kw[key] = time_of(v, p + (key,), key)
        elif key == "tstops":
            stops = [time_of(x, p + (key, i), f"tstops[{i}]") for i, x in enumerate(v)]
            bad = [x for x in stops if not 0 <= x <= t_end]
            if bad:
                raise src.error(p + (key,), f"tstops must lie within [0, t_end = {t_end:g} s], got {bad[0]:g} s")
            kw[key] = stops
        elif key == "max_order" and not 1 <= v <= 5:
            raise src.error(p + (key,), f"max_order must be 1 to 5, got {v}")
        elif key == "index2" and v not in ("exclude", "scale"):
            raise src.error(p + (key,), f"index2 must be \"exclude\" or \"scale\", got {v!r}")
        elif key == "linear_solver" and v not in ("auto", "dense", "sparse"):
            raise src.error(p + (key,), f"linear_solver must be \"auto\", \"dense\" or \"sparse\", got {v!r}")
        else:
            kw[key] = v
    return kw


# ----- streaming ------------------------------------------------------------------------------
def _npy_header(rows: int, cols: int) -> bytes:
    d = "{'descr': '<f8', 'fortran_order': False, 'shape': (%d, %d), }" % (rows, cols)
    head = b"\x93NUMPY\x01\x00"
    body = d.encode("latin1")
    pad = _NPY_HEADER - len(head) - 2 - len(body) - 1
    return head + (len(body) + pad + 1).to_bytes(2, "little") + body + b" " * pad + b"\n"


class Recorder:
    """Receives output points (t, y) from the solver and streams the recorded columns to disk.

    ``out_dir=None`` keeps everything in memory only (the Python API's default).
    """

    def __init__(self, plan: OutputPlan, out_dir: Path | None, stem: str, formats: tuple[str, ...] = ("csv", "npz")):
        self.plan = plan
        self.out_dir = out_dir
        self.stem = stem
        self.formats = formats
        self._t: list[float] = []
        self._rows: list[np.ndarray] = []
        self.chunks: list[np.ndarray] = []  # (m, 1 + k) blocks already flushed
        self.rows = 0
        self._last = time.perf_counter()
        self._csv: IO[str] | None = None
        self._npy: IO[bytes] | None = None
        self.files: list[Path] = []
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            header = ",".join(_csv_cell(f"{n} [{u}]" if u else n) for n, u in
                              [("t", "s"), *zip(plan.names, plan.units)])
            if "csv" in formats:
                self.csv_path = out_dir / f"{stem}.csv"
                self._csv = open(self.csv_path, "w", encoding="utf-8", newline="")
                self._csv.write(header + "\n")
                self._csv.flush()
                self.files.append(self.csv_path)
            if "npz" in formats:
                self.partial_path = out_dir / f"{stem}.partial.npy"
                self._npy = open(self.partial_path, "wb")
                self._npy.write(_npy_header(0, 1 + len(plan.names)))
                self._npy.flush()

    def __call__(self, t: float, y: np.ndarray) -> None:
        self._t.append(t)
        self._rows.append(y[self.plan.needed])
        now = time.perf_counter()
        if len(self._t) >= FLUSH_ROWS or now - self._last > FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        if not self._t:
            return
        with _interrupt_after():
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
        if self._csv is not None:
            self._csv.write("\n".join(",".join(repr(float(x)) for x in r) for r in block) + "\n")
            self._csv.flush()
        if self._npy is not None:
            self._npy.write(np.ascontiguousarray(block, dtype="<f8").tobytes())
            self._npy.seek(0)
            self._npy.write(_npy_header(self.rows, block.shape[1]))
            self._npy.seek(0, os.SEEK_END)
            self._npy.flush()
        self._last = time.perf_counter()

    def data(self) -> np.ndarray:
        k = 1 + len(self.plan.names)
        return np.concatenate(self.chunks) if self.chunks else np.zeros((0, k))

    def close(self, status: str, message: str) -> None:
        """Flush what is left and write the .npz (whatever the status)."""
        self.flush()
        if self._csv is not None:
            self._csv.close()
            self._csv = None
        if self._npy is not None:
            self._npy.close()
            self._npy = None
            data = self.data()
            arrays = {"t": data[:, 0]}
            for j, name in enumerate(self.plan.names):
                arrays[name] = data[:, 1 + j]
            npz = self.out_dir / f"{self.stem}.npz"
            tmp = self.out_dir / f"{self.stem}.npz.tmp.npz"
            np.savez(tmp, **arrays, names=np.array(self.plan.names), units=np.array(self.plan.units),
                     status=np.array(status), message=np.array(message))
            os.replace(tmp, npz)
            self.partial_path.unlink(missing_ok=True)
            self.files.append(npz)


def _csv_cell(s: str) -> str:
    return f'"{s}"' if ("," in s or '"' in s) else s


# ----- progress -------------------------------------------------------------------------------
class ProgressBar:
    """A one-line progress bar on ``stream``, shown only on a terminal and only after ``delay`` seconds."""

    def __init__(self, stream: IO[str] | None = None, delay: float = 1.0, width: int = 30):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.delay, self.width = delay, width
        self.start = time.perf_counter()
        self._last = 0.0
        self.shown = False

    def __call__(self, t: float, fraction: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.start < self.delay or now - self._last < 0.1:
            return
        self._last = now
        fraction = min(max(fraction, 0.0), 1.0)
        n = int(round(fraction * self.width))
        self.stream.write(f"\r[{'#' * n}{'.' * (self.width - n)}] {100 * fraction:5.1f}%  t = {t:.4g} s  "
                          f"{now - self.start:.1f} s ")
        self.stream.flush()
        self.shown = True

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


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
    recorded columns ``names`` in ``units`` (SI); ``files``: what was written; ``build_s`` /
    ``solve_s``: wall times [s]; ``status``, ``message`` as the solver's.
    """

    results: Any
    t: np.ndarray
    data: np.ndarray
    names: list[str]
    units: list[str]
    files: list[Path] = field(default_factory=list)
    build_s: float = 0.0
    solve_s: float = 0.0

    @property
    def status(self) -> str:
        return self.results.status

    @property
    def message(self) -> str:
        return self.results.message

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"{name!r} is not recorded; recorded: {', '.join(self.names)}") from None


def simulate(dae, plan: OutputPlan, settings: dict[str, Any], out_dir: Path | None, stem: str,
             progress: Callable[[float, float], Any] | None = None, formats: tuple[str, ...] = ("csv", "npz")):
    """Solve with streaming output; returns (Results, Recorder)."""
    from ..solver import solve

    rec = Recorder(plan, out_dir, stem, formats)
    kw = dict(settings)
    t_end = kw.pop("t_end")
    res = None
    try:
        res = solve(dae, t_end, on_step=rec, progress=progress, **kw)
    finally:
        if res is None:  # an exception escaped the solver (it should not): keep the files anyway
            rec.close("failed", "the solver raised an exception")
    rec.close(res.status, res.message)
    return res, rec


def literal(text: str) -> Any:
    """A value from the command line (``--set r.R=2kohm``): a number if it reads as one, else the string."""
    try:
        v = ast.literal_eval(text)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    except (ValueError, SyntaxError):
        pass
    return text.strip()
