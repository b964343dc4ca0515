"""The output points of a run: a buffer that starts small and doubles when full."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

#: Rows of a buffer for output at every step before it first doubles
EVERY_STEP_START = 64


class OutputBuffer:
    """Times (m,), y and y' (m, n) of a run's output points. ``expected``: the number of points asked
    for (``len(t_eval)`` plus the start), or None for output at every step; the buffer starts with
    room for that many (at most EVERY_STEP_START for every step) and doubles when full.
    ``on_step(t, y)`` is called with every point as it is added (a copy of y (n,))."""

    def __init__(self, n: int, expected: int | None, on_step: Callable[[float, np.ndarray], Any] | None) -> None:
        self.n = n
        cap = EVERY_STEP_START if expected is None else max(1, min(expected, EVERY_STEP_START * 16))
        self.t = np.empty(cap)
        self.y = np.empty((cap, n))
        self.yp = np.empty((cap, n))
        self.m = 0
        self.on_step = on_step

    def _room(self, k: int) -> None:
        cap = len(self.t)
        if self.m + k <= cap:
            return
        cap = max(2 * cap, self.m + k)
        for name in ("t", "y", "yp"):
            old = getattr(self, name)
            new = np.empty((cap,) + old.shape[1:])
            new[: self.m] = old[: self.m]
            setattr(self, name, new)

    def add(self, t: np.ndarray | float, y: np.ndarray, yp: np.ndarray) -> None:
        """Points at times t (k,) with y, yp (k, n), or one point (t a float, y and yp (n,))."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        y, yp = np.atleast_2d(y), np.atleast_2d(yp)
        k = len(t)
        self._room(k)
        self.t[self.m:self.m + k] = t
        self.y[self.m:self.m + k] = y
        self.yp[self.m:self.m + k] = yp
        self.m += k
        if self.on_step is not None:
            for i in range(k):
                self.on_step(float(t[i]), y[i].copy())

    def add1(self, t: float, y: Sequence[float], yp: Sequence[float]) -> None:
        """One point, y and yp arrays (n,) or lists of n floats (the per-step path)."""
        if self.m == len(self.t):
            self._room(1)
        m = self.m
        self.t[m] = t
        self.y[m] = y
        self.yp[m] = yp
        self.m = m + 1
        if self.on_step is not None:
            self.on_step(float(t), np.array(y, dtype=float))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of t (m,), y and y' (m, n)."""
        return self.t[: self.m].copy(), self.y[: self.m].copy(), self.yp[: self.m].copy()
