"""Natural frequencies of a compiled model linearised about a rest state: the core's linear analysis.

Kept for the beam plugin's callers; new code uses :func:`bondflow.analysis.modes` (every mode with its
damping ratio and shape by name, any operating point, the sparse shift-invert way for large models) or
``bondflow modes SCENE`` on the command line.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bondflow.analysis import OperatingPoint, linearize, modes


def natural_frequencies(dae: Any, y: np.ndarray | None = None, t: float = 0.0, count: int = 3,
                        min_hz: float = 1e-6) -> np.ndarray:
    """The lowest ``count`` undamped natural frequencies [Hz] of the DAE linearised at (t, y, y' = 0).

    The oscillatory modes (Im lambda > 0) of :func:`bondflow.analysis.modes` at that point, by
    natural frequency |lambda| / (2 pi); zero modes (rigid motions, duplicated position states) below
    ``min_hz`` are dropped. ``y`` defaults to the model's y0, taken as it is (not made consistent).
    Shape (count,) or fewer.
    """
    full = getattr(dae, "full", dae)
    y = full.y0 if y is None else np.asarray(y, dtype=float)
    point = OperatingPoint(float(t), y, np.zeros(full.n), "given")
    found = modes(linearize(full, at=point), count=full.n, method="dense", zero_hz=min_hz)
    osc = found.frequency_hz[found.eigenvalues.imag > 0]
    return np.sort(osc)[:count]
