"""The options of a run and of a stepper, checked once where they are given: a bad value raises
ValueError (or TypeError) naming the option, what was expected and what was given."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bondflow.dae import MAX_FILTER_PASSES, MAX_ORDER


def per_variable(v: float | np.ndarray, n: int, what: str = "tolerance") -> np.ndarray:
    """A tolerance given as a scalar or an array (n,), as a fresh float array (n,).

    Raises ValueError, naming ``what``, for a wrong shape or a value that is negative or not finite.
    """
    if type(v) is float or type(v) is int:  # (the usual case, checked without numpy)
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{what} must be finite and >= 0, got {v}")
        return np.full(n, float(v))
    a = np.asarray(v, dtype=float)
    if a.size == 1:
        out = np.full(n, float(a.reshape(())))
    elif a.shape == (n,):
        out = a.copy()
    else:
        raise ValueError(f"{what} must be a scalar or an array of shape ({n},), got shape {a.shape}")
    if not np.isfinite(out).all() or (out < 0).any():
        bad = out[~(np.isfinite(out) & (out >= 0))][0]
        raise ValueError(f"{what} must be finite and >= 0, got {bad}")
    return out


def check_tolerances(rtol: np.ndarray, atol: np.ndarray, names: list[str]) -> None:
    """rtol and atol (n,) may not both be zero for any variable: its error weight would be infinite."""
    both = np.flatnonzero((rtol <= 0) & (atol <= 0))
    if len(both):
        shown = ", ".join(names[i] for i in both[:3]) + (" ..." if len(both) > 3 else "")
        raise ValueError(f"rtol and atol are both 0 for {shown}: give at least one of them > 0 for every variable")


def seconds(value: Any, what: str) -> float:
    """A time [s] given as a number (a finite float); a string such as "1 s" is refused with a pointer to
    the API that takes units."""
    if isinstance(value, str):
        raise TypeError(f"{what} must be a number of seconds, got the string {value!r} (CompiledDAE.simulate "
                        "and scenes take times with units)")
    try:
        t = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a number of seconds, got {value!r}") from None
    if not math.isfinite(t):
        raise ValueError(f"{what} must be finite, got {t}")
    return t


def check_stepper_options(max_order: int, max_step: float, index2: str, error_filter: Any,
                          h0: float | None = None) -> None:
    """The stepper's options: max_order in 1..MAX_ORDER, max_step > 0 (inf allowed), index2 "exclude" or
    "scale", error_filter True, False, "auto" or a number of passes, h0 None or a finite number > 0."""
    if isinstance(max_order, bool) or not isinstance(max_order, (int, np.integer)) or not 1 <= max_order <= MAX_ORDER:
        raise ValueError(f"max_order must be an integer in 1..{MAX_ORDER}, got {max_order!r}")
    if not float(max_step) > 0:
        raise ValueError(f"max_step must be > 0 [s], got {max_step!r}")
    if index2 not in ("exclude", "scale"):
        raise ValueError(f"index2 must be 'exclude' or 'scale', got {index2!r}")
    if error_filter not in (True, False, "auto") and not (
            isinstance(error_filter, (int, np.integer)) and 1 <= error_filter <= MAX_FILTER_PASSES):
        raise ValueError(f"error_filter must be True, False, 'auto' or the number of filter passes "
                         f"1..{MAX_FILTER_PASSES}, got {error_filter!r}")
    if h0 is not None and not (math.isfinite(float(h0)) and float(h0) != 0):
        raise ValueError(f"h0 must be a finite, non-zero first step [s] or None, got {h0!r}")
