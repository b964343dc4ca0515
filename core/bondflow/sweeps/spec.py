"""What a sweep varies and what it reports: the ``[sweep]`` table of a scene, the options of
``bondflow sweep`` and the arguments of :meth:`bondflow.scenes.Scene.sweep`, read into one
:class:`SweepSpec`.

One grammar for a varied path (a parameter ``r.R`` or an initial value ``c.q``), in the scene, on the
command line and in Python:

* a list: a TOML array ``["1 kohm", "2 kohm", 3000.0]``, a Python list, or on the command line
  ``"1 kohm, 2 kohm, 3000"``;
* a range: ``"1 kN/m .. 100 kN/m, 21"`` (21 values, evenly spaced), ``"1 kN/m .. 100 kN/m, 21, log"``
  (evenly spaced in the logarithm); a bare number at one end takes the other end's unit;
* random samples: ``"normal 5 %"`` (mean the nominal value, the scene's, standard deviation 5 % of
  it), ``"normal 50 ohm"`` (an absolute standard deviation), ``"normal 10 kohm +- 5 %"`` (another
  mean), ``"uniform 5 %"`` (nominal +- 5 %), ``"uniform 8 kohm .. 10 kohm"``, ``"lognormal 5 %"`` (the
  nominal as median, 0.05 the standard deviation of the logarithm). ``samples`` of them are drawn,
  by ``sampling`` = ``"random"`` (numpy's PCG64 generator), ``"lhs"`` (a Latin hypercube,
  :class:`scipy.stats.qmc.LatinHypercube`) or ``"sobol"`` (a scrambled Sobol sequence,
  :class:`scipy.stats.qmc.Sobol`), each from ``seed``; a unit-cube point becomes a value by the
  distribution's inverse CDF (:func:`scipy.special.ndtri` for the normal ones), so that the quasi-random designs keep
  their stratification.

Listed and ranged values make a full grid (every combination), or with ``mode = "zip"`` the i-th
value of each. Random samples multiply the grid. Every value is converted to SI and checked against
the parameter's bounds when the members are made (:mod:`.members`), before anything runs; an error
names the scene line or the option.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from ..scenes.schema import SceneError

__all__ = ["SweepError", "Where", "Vary", "RandomSpec", "Variant", "SummarySpec", "SweepSpec", "parse_vary",
           "parse_summary", "parse_variant", "from_table", "DISTRIBUTIONS", "STATISTICS", "SAMPLINGS"]

DISTRIBUTIONS = ("uniform", "normal", "lognormal")
SAMPLINGS = ("random", "lhs", "sobol")
#: the statistics a summary output takes of a column over the output times
STATISTICS = {"final": "the value at the last output time", "initial": "the value at the first output time",
              "min": "the smallest value", "max": "the largest value", "peak": "the largest absolute value",
              "mean": "the mean over the output times", "rms": "the root mean square over the output times",
              "ptp": "max - min", "tmax": "the time [s] of the largest value",
              "tmin": "the time [s] of the smallest value"}
EXECUTORS = ("serial", "processes", "dask")
#: a summary output: STAT(NAME) or STAT(NAME, FROM .. TO)
_SUMMARY = re.compile(r"^\s*([A-Za-z_]\w*)\s*\(\s*([A-Za-z_][\w.]*)\s*(?:,\s*([^)]*?)\s*)?\)\s*$")


class SweepError(SceneError):
    """A bad sweep: a SceneError naming the scene line or the command-line option."""


@dataclass(frozen=True)
class Where:
    """Where a sweep setting was given: ``label`` (``[sweep.vary] "r.R"`` or ``--vary r.R=...``), the scene
    file and its line (None for an option)."""

    label: str
    file: str = "<sweep>"
    line: int | None = None

    def error(self, message: str) -> SweepError:
        return SweepError(self.file, self.line, f"{self.label}: {message}")


@dataclass
class RandomSpec:
    """A distribution of one varied path: ``dist`` (uniform, normal, lognormal); ``center`` (None: the
    scene's value); ``spread`` (a standard deviation, or uniform's half-width) as given, relative
    (``relative``: a fraction) or absolute; or uniform's ``low`` and ``high``."""

    dist: str
    center: Any = None
    spread: Any = None
    relative: bool = True
    low: Any = None
    high: Any = None


@dataclass
class Vary:
    """One varied path: its ``values`` as given (list, range) or its distribution ``random``."""

    path: str
    where: Where
    values: list[Any] | None = None
    random: RandomSpec | None = None
    #: "list", "range" or "random"
    kind: str = "list"
    #: the text it was read from (for the manifest)
    text: str = ""


@dataclass
class Variant:
    """A structural variant: the effects switched on and off for the whole scene (as ``[effects]``)."""

    name: str
    on: list[str] = field(default_factory=list)
    off: list[str] = field(default_factory=list)
    where: Where = field(default_factory=lambda: Where("variant"))


@dataclass
class SummarySpec:
    """A scalar output of every member: ``stat`` of the column ``column`` (a recorded output, an
    expression of ``[outputs]`` or any variable) over the output times (within ``window``, (from, to) [s],
    when given), named ``name``."""

    name: str
    stat: str
    column: str
    where: Where = field(default_factory=lambda: Where("summary"))
    window: tuple[float, float] | None = None


@dataclass
class SweepSpec:
    """A whole sweep (see the module docstring)."""

    vary: list[Vary] = field(default_factory=list)
    mode: str = "grid"
    samples: int | None = None
    sampling: str = "random"
    seed: int | None = None
    variants: list[Variant] = field(default_factory=list)
    summary: list[SummarySpec] = field(default_factory=list)
    series: bool = False
    timeout: float | None = None
    executor: str | None = None
    workers: int | None = None
    batch: str = "auto"
    eliminate: bool = False
    where_mode: Where = field(default_factory=lambda: Where("mode"))
    where_samples: Where = field(default_factory=lambda: Where("samples"))


# ----- one varied path ----------------------------------------------------------------------------
def _number_or_text(text: str) -> Any:
    """A float where the text is a plain number (SI), else the text (a quantity for pint)."""
    t = text.strip()
    try:
        return float(t)
    except ValueError:
        return t


def _quantity(text: str, where: Where) -> Any:
    """A pint Quantity or a float from ``text``."""
    from ..units import Quantity

    v = _number_or_text(text)
    if isinstance(v, float):
        return v
    try:
        q = Quantity(v)
    except Exception as exc:  # noqa: BLE001 - pint raises several kinds for unparsable text
        raise where.error(f"cannot read {text.strip()!r} as a quantity (a number with units, e.g. '2 kohm'): "
                          f"{exc}") from None
    return float(q) if isinstance(q, (int, float)) else q


def _range(text: str, where: Where) -> list[Any]:
    """``A .. B, N[, lin|log]`` as a list of quantities (in A's unit) or floats."""
    import numpy as np

    from ..units import Quantity

    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3) or ".." not in parts[0]:
        raise where.error(f"expected a range 'FROM .. TO, COUNT' or 'FROM .. TO, COUNT, log', got {text!r}")
    lo_t, _, hi_t = parts[0].partition("..")
    try:
        count = int(parts[1])
    except ValueError:
        raise where.error(f"the count of a range must be an integer >= 2, got {parts[1]!r} in {text!r}") from None
    if count < 2:
        raise where.error(f"the count of a range must be an integer >= 2, got {count} in {text!r}")
    spacing = parts[2].lower() if len(parts) == 3 else "lin"
    if spacing not in ("lin", "log"):
        raise where.error(f"the spacing of a range is 'lin' or 'log', got {parts[2]!r} in {text!r}")
    lo, hi = _quantity(lo_t, where), _quantity(hi_t, where)
    unit = getattr(lo, "units", None) or getattr(hi, "units", None)
    try:
        lo_m = float(lo.to(unit).magnitude) if hasattr(lo, "units") else float(lo)
        hi_m = float(hi.to(unit).magnitude) if hasattr(hi, "units") else float(hi)
    except Exception as exc:  # noqa: BLE001 - pint's DimensionalityError
        raise where.error(f"the ends of {text!r} are in different dimensions: {exc}") from None
    if spacing == "log":
        if not (lo_m > 0 and hi_m > 0) and not (lo_m < 0 and hi_m < 0):
            raise where.error(f"a logarithmic range needs ends of one sign, not zero; got {text!r}")
        mags = np.geomspace(lo_m, hi_m, count)
    else:
        mags = np.linspace(lo_m, hi_m, count)
    return [Quantity(float(m), unit) if unit is not None else float(m) for m in mags]


def _random(text: str, where: Where) -> RandomSpec:
    """``DIST SPREAD``, ``DIST CENTER +- SPREAD`` or ``uniform LOW .. HIGH``."""
    dist, _, rest = text.strip().partition(" ")
    dist = dist.lower()
    rest = rest.strip().replace("±", "+-")
    if not rest:
        raise where.error(f"{dist} needs a spread, e.g. '{dist} 5 %' or '{dist} 50 ohm'")
    if dist == "uniform" and ".." in rest:
        lo, _, hi = rest.partition("..")
        return RandomSpec(dist, low=_quantity(lo, where), high=_quantity(hi, where), relative=False)
    center = None
    if "+-" in rest:
        c, _, rest = rest.partition("+-")
        center = _quantity(c, where)
        rest = rest.strip()
    m = re.match(r"^([-+]?[\d.]+(?:[eE][-+]?\d+)?)\s*%$", rest)
    if m:
        frac = float(m.group(1)) / 100.0
        if not frac > 0:
            raise where.error(f"the spread must be positive, got {rest!r}")
        return RandomSpec(dist, center=center, spread=frac, relative=True)
    if dist == "lognormal":
        raise where.error(f"lognormal takes a relative spread (the standard deviation of the logarithm), e.g. "
                          f"'lognormal 5 %', got {rest!r}")
    spread = _quantity(rest, where)
    return RandomSpec(dist, center=center, spread=spread, relative=False)


def parse_vary(path: str, value: Any, where: Where) -> Vary:
    """One varied path from a TOML value, a Python value or a command-line string (module docstring)."""
    if not isinstance(path, str) or not all(p.isidentifier() for p in path.split(".")) or "." not in path:
        raise where.error(f"{path!r} is not a dotted path to a parameter or initial value (e.g. 'r.R', 'c.q')")
    if isinstance(value, (list, tuple)):
        if not value:
            raise where.error("an empty list of values")
        vals = []
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float, str)) and not hasattr(x, "units"):
                raise where.error(f"a value must be a number (SI) or a quantity string such as '2 kohm', got {x!r}")
            vals.append(_number_or_text(x) if isinstance(x, str) else (x if hasattr(x, "units") else float(x)))
        return Vary(path, where, values=vals, kind="list", text=repr(list(value)))
    if isinstance(value, bool) or not isinstance(value, (int, float, str)) and not hasattr(value, "units"):
        raise where.error(f"expected a list of values, a range 'FROM .. TO, COUNT[, log]' or a distribution such as "
                          f"'normal 5 %', got {value!r}")
    if not isinstance(value, str):
        return Vary(path, where, values=[value if hasattr(value, "units") else float(value)], kind="list",
                    text=repr(value))
    text = value.strip()
    head = text.split(" ", 1)[0].lower()
    if head in DISTRIBUTIONS:
        return Vary(path, where, random=_random(text, where), kind="random", text=text)
    if ".." in text.split(",", 1)[0]:
        return Vary(path, where, values=_range(text, where), kind="range", text=text)
    if re.match(r"^[A-Za-z]+\s", text) and head not in ("inf", "nan"):
        from ..components import did_you_mean

        raise where.error(f"unknown distribution {head!r}{did_you_mean(head, DISTRIBUTIONS)}; expected one of "
                          f"{', '.join(DISTRIBUTIONS)}, a range 'FROM .. TO, COUNT' or a list of values")
    return Vary(path, where, values=[_number_or_text(x) for x in text.split(",") if x.strip()], kind="list", text=text)


def parse_summary(name: str | None, text: Any, where: Where) -> SummarySpec:
    """``STAT(NAME)`` or ``STAT(NAME, FROM .. TO)`` (a summary output over a window of time), named ``name``
    (default: the text itself)."""
    if not isinstance(text, str):
        raise where.error(f"a summary output is 'STAT(NAME)', e.g. 'peak(tip_deflection)', got {text!r}")
    m = _SUMMARY.match(text)
    if not m:
        raise where.error(f"a summary output is 'STAT(NAME)' or 'STAT(NAME, FROM .. TO)' with STAT one of "
                          f"{', '.join(STATISTICS)}, e.g. 'max(J.port.f)', 'ptp(u.y, 0.1 s .. 0.2 s)', got {text!r}")
    stat, column = m.group(1).lower(), m.group(2)
    window = None
    if m.group(3):
        from ..validation import SettingError, time_value

        lo, dots, hi = m.group(3).partition("..")
        if not dots:
            raise where.error(f"a time window is 'FROM .. TO', e.g. '0.1 s .. 0.2 s', got {m.group(3)!r}")
        try:
            window = (time_value(_number_or_text(lo), "from"), time_value(_number_or_text(hi), "to"))
        except SettingError as exc:
            raise where.error(f"the window of {text!r}: {exc}") from None
        if not window[0] < window[1]:
            raise where.error(f"the window of {text!r} must run forward (FROM < TO)")
    if stat not in STATISTICS:
        from ..components import did_you_mean

        raise where.error(f"unknown statistic {stat!r}{did_you_mean(stat, STATISTICS)}; expected one of "
                          f"{', '.join(STATISTICS)}")
    return SummarySpec(name or text.strip().replace(" ", ""), stat, column, where, window)


def parse_variant(name: str, value: Any, where: Where) -> Variant:
    """A variant from ``{ on = [...], off = [...] }`` (TOML, Python) or ``"on a b off c"`` (the command line)."""
    if not name.isidentifier():
        raise where.error(f"variant name {name!r} must be an identifier")
    if isinstance(value, str):
        on: list[str] = []
        off: list[str] = []
        target = None
        for word in value.replace(",", " ").split():
            if word in ("on", "off"):
                target = on if word == "on" else off
            elif target is None:
                raise where.error(f"expected 'on EFFECT ...' and/or 'off EFFECT ...', got {value!r}")
            else:
                target.append(word)
        return Variant(name, on, off, where)
    if not isinstance(value, dict):
        raise where.error(f"a variant is a table {{ on = [...], off = [...] }}, got {value!r}")
    bad = [k for k in value if k not in ("on", "off")]
    if bad:
        raise where.error(f"unknown key {bad[0]!r} in a variant; expected on, off")
    lists = {}
    for k in ("on", "off"):
        v = value.get(k, [])
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise where.error(f"{k} must be a list of effect names, got {v!r}")
        lists[k] = list(v)
    return Variant(name, lists["on"], lists["off"], where)


# ----- the [sweep] table -------------------------------------------------------------------------
SWEEP_KEYS = ("vary", "mode", "samples", "sampling", "seed", "variants", "summary", "series", "timeout",
              "executor", "workers", "batch", "eliminate")


def from_table(table: Any, src: Any) -> SweepSpec:
    """The ``[sweep]`` table of a scene (already parsed by tomllib), every error at its line (``src``: the
    scene's :class:`~bondflow.scenes.schema.Source`)."""
    from ..components import did_you_mean

    def at(*path: Any, label: str) -> Where:
        return Where(label, src.file, src.line(("sweep", *path)))

    if not isinstance(table, dict):
        raise at(label="[sweep]").error("must be a table")
    for k in table:
        if k not in SWEEP_KEYS:
            raise at(k, label="[sweep]").error(f"unknown key {k!r}{did_you_mean(k, SWEEP_KEYS)}; expected one of "
                                               f"{', '.join(SWEEP_KEYS)}")
    spec = SweepSpec()
    vary = table.get("vary", {})
    if not isinstance(vary, dict):
        raise at("vary", label="[sweep.vary]").error("must be a table of dotted paths, e.g. \"r.R\" = [...]")

    def walk(d: dict[str, Any], prefix: str, p: tuple[Any, ...]) -> None:
        for k, v in d.items():
            if isinstance(v, dict):  # (an unquoted dotted key: r.R = ... is the table r with key R)
                walk(v, f"{prefix}{k}.", p + (k,))
            else:
                spec.vary.append(parse_vary(prefix + k, v, at("vary", *p, k, label=f"[sweep.vary] {prefix + k!r}")))

    walk(vary, "", ())
    if "mode" in table:
        spec.mode = table["mode"]
        if spec.mode not in ("grid", "zip"):
            raise at("mode", label="[sweep] mode").error(f"expected 'grid' or 'zip', got {spec.mode!r}")
    spec.where_mode = at("mode", label="[sweep] mode")
    if "samples" in table:
        s = table["samples"]
        if isinstance(s, bool) or not isinstance(s, int) or s < 1:
            raise at("samples", label="[sweep] samples").error(f"expected an integer >= 1, got {s!r}")
        spec.samples = s
    spec.where_samples = at("samples", label="[sweep] samples")
    if "sampling" in table:
        spec.sampling = table["sampling"]
        if spec.sampling not in SAMPLINGS:
            raise at("sampling", label="[sweep] sampling").error(f"expected one of {', '.join(SAMPLINGS)}, got "
                                                                 f"{spec.sampling!r}")
    if "seed" in table:
        s = table["seed"]
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise at("seed", label="[sweep] seed").error(f"expected an integer >= 0, got {s!r}")
        spec.seed = s
    variants = table.get("variants", {})
    if not isinstance(variants, dict):
        raise at("variants", label="[sweep.variants]").error("must be a table name = { on = [...], off = [...] }")
    for name, v in variants.items():
        spec.variants.append(parse_variant(name, v, at("variants", name, label=f"[sweep.variants] {name}")))
    summary = table.get("summary", [])
    if isinstance(summary, list):
        for i, s in enumerate(summary):
            spec.summary.append(parse_summary(None, s, at("summary", i, label=f"[sweep] summary[{i}]")))
    elif isinstance(summary, dict):
        for name, s in summary.items():
            if not name.isidentifier():
                raise at("summary", name, label="[sweep.summary]").error(f"name {name!r} must be an identifier")
            spec.summary.append(parse_summary(name, s, at("summary", name, label=f"[sweep.summary] {name}")))
    else:
        raise at("summary", label="[sweep] summary").error("expected a list of 'STAT(NAME)' or a table "
                                                           "name = 'STAT(NAME)'")
    for key in ("series", "eliminate"):
        if key in table:
            if not isinstance(table[key], bool):
                raise at(key, label=f"[sweep] {key}").error(f"expected true or false, got {table[key]!r}")
            setattr(spec, key, table[key])
    if "timeout" in table:
        spec.timeout = timeout_value(table["timeout"], at("timeout", label="[sweep] timeout"))
    if "executor" in table:
        spec.executor = executor_value(table["executor"], at("executor", label="[sweep] executor"))
    if "workers" in table:
        spec.workers = workers_value(table["workers"], at("workers", label="[sweep] workers"))
    if "batch" in table:
        spec.batch = batch_value(table["batch"], at("batch", label="[sweep] batch"))
    return spec


def timeout_value(value: Any, where: Where) -> float:
    from ..validation import SettingError, time_value

    try:
        t = time_value(value, "timeout")
    except SettingError as exc:
        raise where.error(str(exc)) from None
    if not t > 0:
        raise where.error(f"the timeout per member must be positive, got {value!r}")
    return t


def executor_value(value: Any, where: Where) -> str:
    if value not in EXECUTORS:
        raise where.error(f"expected one of {', '.join(EXECUTORS)}, got {value!r}")
    return value


def workers_value(value: Any, where: Where) -> int:
    if isinstance(value, str):
        try:
            value = int(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise where.error(f"expected an integer >= 1, got {value!r}")
    return value


def batch_value(value: Any, where: Where) -> str:
    v = {True: "on", False: "off"}.get(value, value) if isinstance(value, bool) else value
    if v not in ("auto", "on", "off"):
        raise where.error(f"expected 'auto', 'on' or 'off' (or true / false), got {value!r}")
    return v
