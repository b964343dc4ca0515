"""Accuracy scores of the Test Set for IVP Solvers (Mazzia & Magherini,
release 2.4, section I.3).

- scd = -log10 max_i |(y_i - yref_i) / yref_i| (significant correct digits);
- mescd = -log10 max_i |y_i - yref_i| / (atol/rtol + |yref_i|)
  (mixed-error significant correct digits).

For scd, a component whose reference is exactly 0 uses the absolute error
(as the test set's report software does), so a zero reference never divides
by zero. An exact match scores +inf.
"""

from __future__ import annotations

import numpy as np


def _errs(y: np.ndarray, yref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    y = np.asarray(y, dtype=float).ravel()
    yref = np.asarray(yref, dtype=float).ravel()
    if y.shape != yref.shape:
        raise ValueError(f"y has shape {y.shape}, yref has shape {yref.shape}: they must match")
    return y, yref


def _neglog10(e: float) -> float:
    if not np.isfinite(e):
        return -np.inf
    return np.inf if e == 0.0 else float(-np.log10(e))


def scd(y: np.ndarray, yref: np.ndarray) -> float:
    """Significant correct digits of y against yref (both shape (m,)).

    Returns -log10 max_i |(y_i - yref_i)/yref_i|, with the absolute error
    where yref_i == 0; +inf for an exact match, -inf if y holds NaN/inf.
    """
    y, yref = _errs(y, yref)
    scale = np.where(yref == 0.0, 1.0, np.abs(yref))
    e = np.abs(y - yref) / scale
    return _neglog10(float(np.max(e)) if np.all(np.isfinite(e)) else np.nan)


def mescd(y: np.ndarray, yref: np.ndarray, rtol: float | np.ndarray, atol: float | np.ndarray) -> float:
    """Mixed-error significant correct digits.

    -log10 max_i |y_i - yref_i| / (atol_i/rtol_i + |yref_i|); rtol and atol
    scalars or arrays shaped like y.
    """
    y, yref = _errs(y, yref)
    rtol = np.broadcast_to(np.asarray(rtol, dtype=float), y.shape)
    atol = np.broadcast_to(np.asarray(atol, dtype=float), y.shape)
    e = np.abs(y - yref) / (atol / rtol + np.abs(yref))
    return _neglog10(float(np.max(e)) if np.all(np.isfinite(e)) else np.nan)
