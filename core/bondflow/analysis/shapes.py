"""Mode shapes of planar models drawn from the components' own point positions.

A component that knows where its ports are (``point_position(get, port)`` ->
(x, y) [m], which the planar bodies, point masses, grounds and beam elements of
the joint and beam plugins define) is drawn as a line through its ports, at the
operating point (grey) and moved along a mode's shape (colour). The core needs
no knowledge of the plugins for it: ``get(name)`` hands the component its own
parameters and variables by name, here at y* + a Re(phase * shape), so the same
method that reports positions in a run draws the shapes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any
from collections.abc import Callable

import numpy as np

from .modes import Modes, _tidy


def _planar_components(dae: Any) -> list[tuple[Any, str, list[str]]]:
    """(component, path, planar port names) of every leaf with ``point_position`` and planar ports."""
    out = []
    for leaf, path in zip(dae.leaves, dae.paths):
        fn = getattr(leaf, "point_position", None)
        if fn is None:
            continue
        ports = [s.name for s in leaf.port_specs() if getattr(s, "kind", "") == "power"
                 and getattr(s, "domain", None) == "planar"]
        if ports:
            out.append((leaf, path, ports))
    return out


def has_planar_points(dae: Any) -> bool:
    """Whether a mode-shape plot can be drawn: some component of the model reports point positions."""
    return bool(_planar_components(dae))


def _getter(dae: Any, path: str, y: np.ndarray) -> Callable[[str], float]:
    def get(name: str) -> float:
        full = f"{path}.{name}" if path else name
        try:
            return dae.param(full)
        except KeyError:
            pass
        i, sign = dae.lookup(full)
        return float(sign * y[i])
    return get


def _points(dae: Any, comps: list[tuple[Any, str, list[str]]], y: np.ndarray) -> list[np.ndarray]:
    lines = []
    for comp, path, ports in comps:
        get = _getter(dae, path, y)
        pts = []
        for p in ports:
            try:
                x, yy = comp.point_position(get, p)
            except Exception:  # noqa: BLE001 - a component whose position needs what is not a variable
                continue
            pts.append((float(np.asarray(x)), float(np.asarray(yy))))
        if pts:
            lines.append(np.array(pts))
    return lines


def mode_shape_plot(m: Modes, dae: Any, path: str | Path, count: int | None = None, title: str = "") -> Path | None:
    """PNG of the first ``count`` mode shapes of a planar model at ``path``; None without matplotlib or
    without components that report point positions. Each shape is scaled so that its largest point
    displacement is a tenth of the model's extent."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    comps = _planar_components(dae)
    if not comps or not len(m) or m.point is None:
        return None
    y0 = m.point.y
    base = _points(dae, comps, y0)
    allpts = np.vstack(base)
    extent = max(float(np.ptp(allpts[:, 0])), float(np.ptp(allpts[:, 1])), 1e-12)
    k = len(m) if count is None else min(count, len(m))
    fig, axes = plt.subplots(k, 1, figsize=(8, 1.9 * k + 0.8), squeeze=False)
    for j in range(k):
        ax = axes[j, 0]
        shape = m.shapes[j]
        # the phase that makes the position part real: the largest component of the displacement
        unit_step = 1e-6 * extent
        disp = []
        for ph in (1.0, 1j):
            moved = _points(dae, comps, y0 + unit_step * np.real(ph * shape) / max(np.abs(shape).max(), 1e-300))
            disp.append(max(float(np.abs(a - b).max()) for a, b in zip(moved, base)))
        phase = 1.0 if disp[0] >= disp[1] else 1j
        d = max(disp)
        scale = (0.1 * extent / d * unit_step / max(np.abs(shape).max(), 1e-300)) if d > 0 else 0.0
        moved = _points(dae, comps, y0 + scale * np.real(phase * shape))
        for a in base:
            ax.plot(a[:, 0], a[:, 1], "-o", color="0.75", ms=2, lw=1)
        for a in moved:
            ax.plot(a[:, 0], a[:, 1], "-o", color="C0", ms=2.5, lw=1.6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_ylabel("y [m]")
        if j == 0:
            ax.text(0.01, 0.04, "grey: at the operating point; blue: moved along the shape (scaled)",
                    transform=ax.transAxes, fontsize="x-small", color="0.4")
        ax.set_title(f"mode {j + 1}: {m.frequency_hz[j]:.5g} Hz, zeta = {_tidy(m.damping[j]):.3g}", fontsize="medium")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("x [m]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
