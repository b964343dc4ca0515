"""What a sweep gives back: :class:`SweepResult`, its summary table, per-member series, pandas and xarray.

The summary has one row per member: its index, variant, the varied values (SI), status, solver steps,
wall time, and the summary outputs (``[sweep] summary``); ``message`` says why a member failed. With
``series`` each member's recorded columns over the output times are kept too (``result.series(i)``).
:meth:`SweepResult.to_pandas` and :meth:`SweepResult.to_xarray` need pandas / xarray (optional:
``pip install pandas xarray``); the xarray dataset's dimensions are the grid's axes (one per varied
path of a grid, and ``variant``), and ``member`` for random samples and zipped values, plus ``time``
for the series.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SweepResult"]


@dataclass
class SweepResult:
    """A sweep's outcome (module docstring).

    ``paths``: the varied paths and ``units`` their SI units; ``outputs``: the summary outputs' names and
    ``output_units``; ``values`` (M, p): each member's varied values (SI; NaN for a structural value that is
    not a number); ``summary`` (M, q); ``status``, ``message``, ``variant`` (M,) lists; ``steps``, ``wall_s``
    (M,); ``coords``: per member its grid indices and sample; ``axes``: grid axis -> its values;
    ``random``: the sampled paths; ``names``, ``series_units``: the recorded columns of the series;
    ``status_text``: the sweep's own status ("success": every member ran, "interrupted"); ``files``.
    """

    paths: list[str]
    units: list[str]
    outputs: list[str]
    output_units: list[str]
    values: np.ndarray
    summary: np.ndarray
    status: list[str]
    message: list[str]
    variant: list[str | None]
    steps: np.ndarray
    wall_s: np.ndarray
    coords: list[dict[str, int]]
    axes: dict[str, list[Any]]
    random: list[str]
    names: list[str] = field(default_factory=list)
    series_units: list[str] = field(default_factory=list)
    sweep_status: str = "success"
    sweep_message: str = ""
    files: list[Any] = field(default_factory=list)
    executor: str = ""
    compiles: int = 0
    resumed: int = 0
    wall_total_s: float = 0.0
    signal: int | None = None
    _series: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)
    _loader: Any = field(default=None, repr=False)
    stepper: list[str] = field(default_factory=list)
    pids: list[int] = field(default_factory=list)
    loads: list[int] = field(default_factory=list)

    # ----- reading --------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.status)

    @property
    def counts(self) -> dict[str, int]:
        """Members by status."""
        out: dict[str, int] = {}
        for s in self.status:
            out[s] = out.get(s, 0) + 1
        return out

    def __getitem__(self, name: str) -> np.ndarray:
        """A column of the summary table (M,): a varied path or a summary output."""
        if name in self.outputs:
            return self.summary[:, self.outputs.index(name)]
        if name in self.paths:
            return self.values[:, self.paths.index(name)]
        if name == "steps":
            return self.steps
        if name == "wall_s":
            return self.wall_s
        raise KeyError(f"{name!r} is neither a varied path nor a summary output; paths: {', '.join(self.paths)}; "
                       f"outputs: {', '.join(self.outputs)}")

    def series(self, member: int) -> tuple[np.ndarray, np.ndarray]:
        """Member ``member``'s output times t (k,) [s] and recorded columns (k, c) (named ``names``); only for a
        sweep run with series."""
        if member not in self._series and self._loader is not None:
            got = self._loader(member)
            if got is not None:
                self._series[member] = got
        if member not in self._series:
            raise KeyError(f"member {member} has no series (run the sweep with series = true, and the member must "
                           f"have run)")
        return self._series[member]

    def table(self) -> tuple[list[str], list[str], list[list[Any]]]:
        """(column names, units, rows) of the summary table, as sweep.csv holds it."""
        cols = ["member", "variant", *self.paths, "status", "steps", "wall_s", *self.outputs, "message"]
        units = ["", "", *self.units, "", "", "s", *self.output_units, ""]
        rows = []
        for i in range(len(self)):
            rows.append([i, self.variant[i] or "", *self.values[i].tolist(), self.status[i], int(self.steps[i]),
                         float(self.wall_s[i]), *self.summary[i].tolist(), self.message[i]])
        return cols, units, rows

    # ----- pandas and xarray --------------------------------------------------------------------------
    def to_pandas(self) -> Any:
        """The summary table as a pandas DataFrame, one row per member (index ``member``); the units in
        ``df.attrs["units"]``. Needs pandas."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("SweepResult.to_pandas needs pandas: pip install pandas") from None
        cols, units, rows = self.table()
        df = pd.DataFrame(rows, columns=cols).set_index("member")
        df.attrs["units"] = {c: u for c, u in zip(cols, units) if u}
        return df

    def to_xarray(self) -> Any:
        """The sweep as an xarray Dataset: each summary output and ``status``, ``steps``, ``wall_s`` over the
        sweep's dimensions (module docstring), each varied path as a coordinate, and with series each
        recorded column over those dimensions and ``time``. Needs xarray."""
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("SweepResult.to_xarray needs xarray: pip install xarray") from None
        grid = [a for a in self.axes]
        dims = list(grid) + (["member"] if self._member_dim() else [])
        shape = [len(self.axes[a]) for a in grid] + ([self._member_dim()] if self._member_dim() else [])
        pos = [self._position(i) for i in range(len(self))]

        def cube(values: Any, dtype: Any = float, fill: Any = math.nan) -> np.ndarray:
            out = np.full(shape, fill, dtype=dtype)
            for i, p in enumerate(pos):
                out[p] = values[i]
            return out

        data_vars: dict[str, Any] = {}
        for j, name in enumerate(self.outputs):
            data_vars[name] = (dims, cube(self.summary[:, j]), {"units": self.output_units[j]})
        data_vars["status"] = (dims, cube(self.status, object, ""))
        data_vars["steps"] = (dims, cube(self.steps, float))
        data_vars["wall_s"] = (dims, cube(self.wall_s), {"units": "s"})
        coords: dict[str, Any] = {}
        for a in grid:
            vals = self.axes[a]
            unit = self.units[self.paths.index(a)] if a in self.paths else ""
            coords[a] = (a, np.array([_num(v) for v in vals]) if a != "variant" else np.array(vals, dtype=object),
                         {"units": unit} if unit else {})
        if self._member_dim():
            coords["member"] = ("member", np.arange(self._member_dim()))
            for j, p in enumerate(self.paths):
                if p not in grid:
                    coords[p] = (dims, cube(self.values[:, j]), {"units": self.units[j]})
        if self.names:
            got = {}
            for i in range(len(self)):
                try:
                    got[i] = self.series(i)
                except KeyError:
                    pass
            if got:
                t = next(iter(got.values()))[0]
                for k, name in enumerate(self.names):
                    arr = np.full(shape + [len(t)], math.nan)
                    for i, (ti, di) in got.items():
                        arr[pos[i]][: len(ti)] = di[:, k]
                    data_vars[name] = (dims + ["time"], arr, {"units": self.series_units[k]})
                coords["time"] = ("time", t, {"units": "s"})
        return xr.Dataset(data_vars, coords=coords, attrs={"sweep_status": self.sweep_status})

    def _member_dim(self) -> int:
        """The length of the ``member`` dimension: the samples of a sweep with random paths, the points of a
        zipped one; 0 for a grid."""
        if self.random:
            return max((c.get("sample", 0) for c in self.coords), default=-1) + 1
        return max((c.get("point", -1) for c in self.coords), default=-1) + 1

    def _position(self, i: int) -> tuple[int, ...]:
        c = self.coords[i]
        p = []
        for a in self.axes:
            p.append(self.axes["variant"].index(self.variant[i]) if a == "variant" else c[a])
        if self._member_dim():
            p.append(c["sample"] if self.random else c["point"])
        return tuple(p)

    # ----- a picture --------------------------------------------------------------------------------
    def plot(self, path: Any, output: str | None = None, against: str | None = None) -> Any:
        """A PNG of a summary output (default the first) against a varied path (default the first of the grid,
        else the first sampled): a line per variant for a grid, the median and 5-95 % / 25-75 % quantile bands
        for random samples (over the samples at each grid point, or over bins of the sampled value), with the
        samples as dots. Returns the path, or None without matplotlib or without a number to plot."""
        try:
            import matplotlib

            matplotlib.use("Agg", force=False)
            import matplotlib.pyplot as plt
        except ImportError:
            return None
        if not self.outputs or not self.paths:
            return None
        output = output or self.outputs[0]
        grid_paths = [a for a in self.axes if a != "variant"]
        against = against or (grid_paths[0] if grid_paths else (self.random[0] if self.random else self.paths[0]))
        y = self[output]
        x = self[against]
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            return None
        fig, ax = plt.subplots(figsize=(7, 4.2))
        variants = list(dict.fromkeys(self.variant))
        for v in variants:
            sel = ok & np.array([vv == v for vv in self.variant])
            label = v or output
            if self.random:
                xs, ys = x[sel], y[sel]
                if against in grid_paths:
                    centers = np.unique(xs)
                    groups = [ys[xs == c] for c in centers]
                else:
                    edges = np.quantile(xs, np.linspace(0, 1, min(12, max(2, len(xs) // 15)) + 1))
                    which = np.clip(np.searchsorted(edges, xs, side="right") - 1, 0, len(edges) - 2)
                    centers = np.array([np.median(xs[which == b]) for b in range(len(edges) - 1) if (which == b).any()])
                    groups = [ys[which == b] for b in range(len(edges) - 1) if (which == b).any()]
                q = np.array([np.quantile(g, [0.05, 0.25, 0.5, 0.75, 0.95]) for g in groups])
                line, = ax.plot(centers, q[:, 2], label=f"{label}: median")
                ax.fill_between(centers, q[:, 0], q[:, 4], alpha=0.18, color=line.get_color(), label="5-95 %")
                ax.fill_between(centers, q[:, 1], q[:, 3], alpha=0.3, color=line.get_color(), label="25-75 %")
                ax.plot(xs, ys, ".", ms=2.5, alpha=0.4, color=line.get_color())
            else:
                order = np.argsort(x[sel], kind="stable")
                ax.plot(x[sel][order], y[sel][order], "o-", ms=3, label=label)
        if against in self.axes and len(self.axes[against]) > 2:
            vals = np.array([_num(v) for v in self.axes[against]])
            if np.all(vals > 0) and vals.max() / vals.min() > 50:
                ax.set_xscale("log")
        xu = self.units[self.paths.index(against)]
        yu = self.output_units[self.outputs.index(output)]
        ax.set_xlabel(f"{against} [{xu}]" if xu else against)
        ax.set_ylabel(f"{output} [{yu}]" if yu else output)
        failed = sum(1 for s in self.status if s not in ("success", "stopped"))
        ax.set_title(f"{len(self)} members" + (f", {failed} not successful" if failed else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return path


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan
