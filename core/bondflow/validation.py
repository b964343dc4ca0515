"""The settings of a simulation, checked once for every way into the solver.

``bondflow check`` and ``bondflow run`` (through :func:`bondflow.scenes.run.solver_settings`) and the
Python API (:meth:`bondflow.CompiledDAE.simulate`) all pass their end time, tolerances, output times and
solver options through :func:`simulation_settings`, so that what one refuses the others refuse too, with
the same words: a scene reports the error at the line of the setting, the Python API raises it.

Times are floats in seconds or anything :func:`bondflow.units.to_si` reads as a time (``"5 ms"``, a pint
quantity). An error is a :class:`SettingError` (a ``ValueError``) naming the setting (``.option``), what
was expected and what was given; a value of the wrong dimension is a :class:`SettingUnitError`, which is
also a :class:`~bondflow.units.UnitError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .dae import MAX_FILTER_PASSES, MAX_ORDER
from .units import UnitError, to_si

#: The most output times a run may ask for (points, interval or times): each is a row of every
#: recorded column in memory and on disk (10^7 rows of 10 columns: 800 MB). Without points, interval or
#: times every solver step is written instead, with no such bound.
MAX_OUTPUT_POINTS = 10_000_000
#: Tolerances at or above 1 ask for no accuracy at all; rtol below ~100 unit roundoffs cannot be met.
RTOL_MIN = 100 * float(np.finfo(float).eps)
#: What solve() takes, and the kind of each (checked below); anything else is a TypeError.
OPTIONS = ("rtol", "atol", "t_eval", "max_order", "max_step", "h0", "index2", "linear_solver", "max_steps",
           "progress", "on_step", "dense_output", "chatter_count", "chatter_window", "initialize", "error_filter",
           "tstops")


class SettingError(ValueError):
    """A setting of a simulation that cannot be used: ``option`` names it (``"t_end"``, ``"max_step"``,
    ``"t_eval"``), the message says what was expected and what was given."""

    def __init__(self, option: str, message: str):
        self.option = option
        super().__init__(message)


class SettingUnitError(SettingError, UnitError):
    """A setting with units of the wrong dimension (``max_step = "1 kg"``)."""


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def time_value(value: Any, option: str, *, allow_inf: bool = False) -> float:
    """A time [s] from a float (seconds) or a quantity (``"5 ms"``), finite unless ``allow_inf`` (then +inf
    is allowed, NaN never). Raises :class:`SettingError` / :class:`SettingUnitError`."""
    if isinstance(value, (bool, np.bool_)) or value is None:
        raise SettingError(option, f"{option}: expected a time (a number of seconds or a string such as "
                                   f"\"5 ms\"), got {value!r}")
    try:
        t = float(value) if _is_number(value) else to_si(value, "s", option)
    except UnitError as exc:
        raise SettingUnitError(option, str(exc)) from None
    except (TypeError, ValueError):
        raise SettingError(option, f"{option}: expected a time (a number of seconds or a string such as "
                                   f"\"5 ms\"), got {value!r}") from None
    if math.isnan(t) or (math.isinf(t) and not (allow_inf and t > 0)):
        what = "a finite time" if not allow_inf else "a time, or inf for no limit"
        raise SettingError(option, f"{option} must be {what}, got {value!r}")
    return t


def _tolerance(value: Any, option: str, n: int | None) -> float | np.ndarray:
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "fiu":
        value = float(value)
    if _is_number(value):
        x = float(value)
        arr = None
    elif isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
        raise SettingError(option, f"{option} must be a positive number (or one per unknown), got {value!r}")
    else:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise SettingError(option, f"{option} must be a positive number (or one per unknown), "
                                       f"got {value!r}") from None
        if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
            shape = f"({n},)" if n is not None else "(n,)"
            raise SettingError(option, f"{option} must be a positive number or an array of shape {shape}, one "
                                       f"per unknown; got shape {arr.shape}")
        x = float(arr.min()) if arr.size else 1.0
        if arr.size and not np.isfinite(arr).all():
            x = math.nan
    if not (math.isfinite(x) and x > 0):
        raise SettingError(option, f"{option} must be positive and finite, got {value!r}"
                                   + (" (an absolute tolerance of zero cannot be met where a variable passes "
                                      "through zero)" if option == "atol" and x == 0 else ""))
    if option == "rtol":
        hi = float(arr.max()) if arr is not None and arr.size else x
        if hi >= 1:
            raise SettingError(option, f"rtol must be below 1 (a relative error of 100 % or more asks for no "
                                       f"accuracy), got {value!r}")
        if x < RTOL_MIN:
            raise SettingError(option, f"rtol must be at least {RTOL_MIN:.1e} (100 units of roundoff: a "
                                       f"smaller relative error cannot be met in double precision), got {value!r}")
    return x if arr is None else arr


def _integer(value: Any, option: str, lo: int, hi: int | None = None) -> int:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))) \
            and not (isinstance(value, float) and value.is_integer()):
        raise SettingError(option, f"{option} must be an integer, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f"{lo} to {hi}" if hi is not None else f"at least {lo}"
        raise SettingError(option, f"{option} must be {rng}, got {value!r}")
    return v


def _choice(value: Any, option: str, choices: tuple[Any, ...]) -> Any:
    if not any(value is c or (isinstance(c, str) and value == c) for c in choices):
        shown = ", ".join(repr(c) if isinstance(c, str) else str(c) for c in choices)
        raise SettingError(option, f"{option} must be one of {shown}, got {value!r}")
    return value


def output_times(value: Any, t0: float, t_end: float, option: str = "t_eval") -> np.ndarray:
    """Output times [s] (ascending, within [t0, t_end], each a float or a quantity), as an array."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise SettingError(option, f"{option} must be a list of times, got {value!r}")
    if len(value) > MAX_OUTPUT_POINTS:
        raise SettingError(option, f"{option}: at most {MAX_OUTPUT_POINTS:,} output times, got {len(value):,}")
    arr = np.asarray(value) if isinstance(value, np.ndarray) else None
    if arr is not None and arr.dtype.kind in "fiu":
        ts = arr.astype(float).ravel()
        if not np.isfinite(ts).all():
            raise SettingError(option, f"{option}: every output time must be finite")
    else:
        try:
            ts = np.array([time_value(v, f"{option}[{i}]") for i, v in enumerate(value)], dtype=float)
        except SettingError as exc:  # (the option is the list; the message names the element)
            raise type(exc)(option, str(exc)) from None
    if len(ts) and ((ts[1:] < ts[:-1]).any() or ts[0] < t0 or ts[-1] > t_end):
        raise SettingError(option, f"{option} must be ascending and lie within [t0, t_end] = [{t0:g}, {t_end:g}] s")
    return ts


def check_output_count(count: float, option: str) -> None:
    """Refuse more than :data:`MAX_OUTPUT_POINTS` output times before any array of them is made."""
    if not count <= MAX_OUTPUT_POINTS:
        raise SettingError(option, f"{option} asks for {count:.3g} output times; at most {MAX_OUTPUT_POINTS:,} (for "
                                   f"more, leave out points, interval and times: every solver step is written)")


def simulation_settings(t_end: Any, *, t0: float = 0.0, n: int | None = None, **options: Any) -> dict[str, Any]:
    """The checked keyword arguments of :func:`bondflow.solver.solve`: ``{"t_end": float, ...}``.

    ``t_end`` and the time options (``max_step``, ``h0``, ``chatter_window``, ``t_eval``) may carry units;
    ``t0`` [s] is the DAE's start; ``n`` its number of unknowns (for per-variable tolerances). Options not
    given are left out (solve's defaults hold). Raises :class:`SettingError` (a ValueError) for a value that
    cannot be used, :class:`SettingUnitError` (also a UnitError) for one of the wrong dimension, and
    TypeError for an option solve does not take.
    """
    for key in options:
        if key not in OPTIONS:
            from .components import did_you_mean

            raise TypeError(f"simulate() got an unexpected option {key!r}{did_you_mean(key, OPTIONS)}; it takes "
                            f"{', '.join(OPTIONS)}")
    end = time_value(t_end, "t_end")
    if not end > t0:
        raise SettingError("t_end", f"t_end must be after the start t0 = {t0:g} s, got {t_end!r}")
    kw: dict[str, Any] = {"t_end": end}
    for key, value in options.items():
        if key in ("rtol", "atol"):
            kw[key] = _tolerance(value, key, n)
        elif key == "t_eval":
            kw[key] = None if value is None else output_times(value, t0, end)
        elif key == "tstops":  # (times the solver must land on, in any order)
            if value is None:
                kw[key] = None
                continue
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
                raise SettingError(key, f"tstops must be a list of times, got {value!r}")
            stops = sorted(time_value(v, f"tstops[{i}]") for i, v in enumerate(value))
            if stops and (stops[0] < t0 or stops[-1] > end):
                raise SettingError(key, f"tstops must lie within [t0, t_end] = [{t0:g}, {end:g}] s, got "
                                        f"{stops[0] if stops[0] < t0 else stops[-1]:g} s")
            kw[key] = stops
        elif key == "max_step":
            step = time_value(value, key, allow_inf=True)
            if not step > 0:
                raise SettingError(key, f"max_step must be positive (the largest step the solver may take), got "
                                        f"{value!r}")
            kw[key] = step
        elif key in ("h0", "chatter_window"):
            if value is None:
                kw[key] = None
                continue
            step = time_value(value, key)
            if not step > 0:
                raise SettingError(key, f"{key} must be positive, got {value!r}")
            kw[key] = step
        elif key == "max_order":
            kw[key] = _integer(value, key, 1, MAX_ORDER)
        elif key in ("max_steps", "chatter_count"):
            kw[key] = _integer(value, key, 1)
        elif key == "index2":
            kw[key] = _choice(value, key, ("exclude", "scale"))
        elif key == "linear_solver":
            kw[key] = _choice(value, key, ("auto", "dense", "sparse"))
        elif key in ("initialize", "dense_output"):
            kw[key] = _choice(value, key, (True, False))
        elif key == "error_filter":  # (or the number of times it is applied)
            kw[key] = (_integer(value, key, 1, MAX_FILTER_PASSES) if type(value) is int
                       else _choice(value, key, (None, True, False, "auto")))
        elif key in ("progress", "on_step"):
            if value is not None and not isinstance(value, Callable):
                raise SettingError(key, f"{key} must be a function or None, got {value!r}")
            kw[key] = value
    return kw


__all__ = ["SettingError", "SettingUnitError", "simulation_settings", "time_value", "output_times",
           "check_output_count", "MAX_OUTPUT_POINTS", "RTOL_MIN", "OPTIONS"]
