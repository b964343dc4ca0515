"""Voltage and current sources: constant, step, sine, pulse, piecewise-linear, signal-driven.

Conventions: a voltage source sets ``v = p.e - n.e``; a current source drives
the current ``I`` *out of its p pin* into the circuit (it enters at n), like a
battery's positive terminal, so ``p.f = -I`` (the core's SF convention: the
flow delivered leaves the source).

Waveforms with a jump or a corner (step, pulse, piecewise-linear, a delayed
sine) declare their switching instants as events, so the solver restarts
exactly there instead of stepping over a discontinuity, and switch their law
through a mode changed only at those events (``on``, ``phase``, ``segment``), so
the residual is smooth between events. The pulse's corners are the rising zero
crossings of gated sines (a floor()-based formula of t could round to the wrong
side of an edge at the located event time). The pulse and piecewise-linear
sources also hand their corners to the solver as stop times
(:meth:`bondflow.Component.stop_times`), so that no step straddles one: the
solver lands on each, and the event there is found at once.
"""

from __future__ import annotations

import math
from typing import Any
from collections.abc import Sequence

import sympy

from bondflow import Mode, ModelError, Param, Signal
from bondflow.units import to_si

from .interfaces import TwoPin, pin

_KIND = {"voltage": ("V", "V", "voltage p - n"), "current": ("I", "A", "current driven out of p")}


class VoltageSource(TwoPin):
    """Partial base of voltage sources: ``v = p.e - n.e = value(t)``; subclasses give :meth:`value`."""

    kind = "voltage"

    def value(self, s: Any) -> sympy.Expr:
        raise NotImplementedError

    def law(self, s, v, i):
        return [v - self.value(s)]


class CurrentSource(TwoPin):
    """Partial base of current sources: the current ``value(t)`` leaves at p (``p.f = -value``)."""

    kind = "current"

    def value(self, s: Any) -> sympy.Expr:
        raise NotImplementedError

    def law(self, s, v, i):
        return [i + self.value(s)]


# ----- waveforms (mixins: they read parameters named by the source's kind) ----------------------
class _Constant:
    def value(self, s):
        return getattr(s, _KIND[self.kind][0])


class _Started:
    """A waveform that switches on at ``start``: the mode ``on`` changes only at that event, so
    the residual is smooth between events (a Heaviside of t would make the step across
    ``start`` fail its error test until h is tiny)."""

    modes = (Mode("on", 0.0, "0 before start, 1 after"),)

    def events(self, s):
        return [(s.t - s.start, 1, "starts")]

    def on_event(self, which, ctx):
        ctx.modes["on"] = 1.0

    def mode_initial(self, mode):
        if mode.name in self.values:
            return float(self.values[mode.name])
        return 1.0 if _si(self, "start", "s") <= 0.0 else 0.0


def _si(comp: Any, name: str, unit: str) -> float:
    decl = next(p for p in comp.active_parameters() if p.name == name)
    return comp.si_value(decl, unit)


class _Step(_Started):
    def value(self, s):
        return s.offset + getattr(s, _KIND[self.kind][0]) * s.on


class _Sine(_Started):
    def value(self, s):
        a = getattr(s, _KIND[self.kind][0])
        return s.offset + a * s.on * sympy.sin(2 * sympy.pi * s.f * (s.t - s.start) + s.phase)


def _gated_sine(t: sympy.Expr, at: sympy.Expr, period: sympy.Expr) -> sympy.Expr:
    """A function whose rising zero crossings are exactly at ``at + k*period``, k >= 0.

    sin(2 pi (t - at) / period) rises through 0 at at + k*period; before
    at - period/2 the function is held at -1, so earlier crossings do not fire.
    """
    gate = sympy.Heaviside(t - at + period / 2, 1)
    return gate * sympy.sin(2 * sympy.pi * (t - at) / period) - (1 - gate)


#: the phases of a pulse, in the order its corners end them: low, rising, high, falling
_LOW, _RISING, _HIGH, _FALLING = 0.0, 1.0, 2.0, 3.0
#: more corners than this in a run is an error (a run of them would need four times as many steps)
MAX_CORNERS = 1_000_000


def pulse_phase(t: float, p: dict[str, float]) -> tuple[float, float]:
    """(phase, the time it began) of a pulse with parameters ``p`` (SI, by name) just after time t [s]:
    the corners at t itself are passed (an event at a corner switches to what follows it)."""
    start, period = p["start"], p["period"]
    rise, width, fall = p.get("rise", 0.0), p["width"], p.get("fall", 0.0)
    tol = 1e-12 * (abs(t) + period)  # (a located event time is within ~1e-14 relative of its corner)
    if t + tol < start:
        return _LOW, start - period
    k = math.floor((t - start + tol) / period)
    base = start + k * period
    tau = t - base + tol
    for phase, begin, end in ((_RISING, 0.0, rise), (_HIGH, rise, rise + width),
                              (_FALLING, rise + width, rise + width + fall)):
        if begin <= tau < end:
            return phase, base + begin
    return _LOW, base + rise + width + fall


class _Pulse:
    """A trapezoidal pulse (SPICE's PULSE): low, a linear rise over ``rise``, high for ``width``, a
    linear fall over ``fall``, low to the end of the period; rise = fall = 0 makes it rectangular.
    The mode ``phase`` (0 low, 1 rising, 2 high, 3 falling) and ``edge`` (when it began) switch at the
    four corners of each period, which are events (rising zero crossings of gated sines) and stop times."""

    modes = (Mode("phase", 0.0, "0 low, 1 rising, 2 high, 3 falling (switched at the corners)"),
             Mode("edge", 0.0, "the time the phase began [s]", unit="s"))

    def value(self, s):
        amp = getattr(s, _KIND[self.kind][0])
        # (the slopes are parameter-only, so the kernel computes them once per value; 1e-300 periods keep a
        # zero rise or fall, whose phase never lasts, from dividing by zero, and change no other)
        up = amp / (s.rise + 1e-300 * s.period)
        down = amp / (s.fall + 1e-300 * s.period)
        return sympy.Piecewise((s.offset + up * (s.t - s.edge), sympy.Eq(s.phase, _RISING)),
                               (s.offset + amp, sympy.Eq(s.phase, _HIGH)),
                               (s.offset + amp - down * (s.t - s.edge), sympy.Eq(s.phase, _FALLING)),
                               (s.offset, True))

    def events(self, s):
        corners = (0, s.rise, s.rise + s.width, s.rise + s.width + s.fall)
        names = ("starts rising", "reaches its top", "starts falling", "reaches its base")
        return [(_gated_sine(s.t, s.start + c, s.period), 1, name) for c, name in zip(corners, names)]

    def on_event(self, which, ctx):
        # every corner that fires at one instant sets the phase that follows that instant (two meet where
        # rise or fall is 0, or where a fall ends as the next rise begins)
        ctx.modes["phase"], ctx.modes["edge"] = pulse_phase(ctx.t, ctx.params)

    def stop_times(self, p, t0, t_end):
        start, period = p["start"], p["period"]
        offsets = sorted({0.0, p["rise"], p["rise"] + p["width"], p["rise"] + p["width"] + p["fall"]})
        k0 = max(0, math.floor((t0 - start) / period))
        k1 = math.floor((t_end - start) / period) + 1
        if 4 * (k1 - k0) > MAX_CORNERS:
            raise ModelError(f"{self.path or type(self).__name__}: {4 * (k1 - k0)} corners of the pulse in "
                             f"({t0:g}, {t_end:g}] s (period {period:g} s), more than {MAX_CORNERS}")
        return [start + k * period + c for k in range(k0, k1) for c in offsets]

    def _timing(self) -> dict[str, float]:
        return {n: _si(self, n, "s") for n in ("start", "period", "width", "rise", "fall")}

    def mode_initial(self, mode):
        p = self._timing()
        where = self.path or type(self).__name__
        busy = p["rise"] + p["width"] + p["fall"]
        if not (p["period"] > 0 and min(p["rise"], p["width"], p["fall"]) >= 0 and 0 < busy <= p["period"]):
            raise ModelError(f"{where}: expected period > 0, rise, width, fall >= 0 and 0 < rise + width + fall "
                             f"<= period, got period = {p['period']} s, rise = {p['rise']} s, width = "
                             f"{p['width']} s, fall = {p['fall']} s")
        if mode.name in self.values:
            return float(self.values[mode.name])
        # at t = 0: the phase after the corners at 0 (a pulse starting at 0 starts rising, or high)
        phase, edge = pulse_phase(0.0, p)
        return phase if mode.name == "phase" else edge


class _PWL:
    """Piecewise-linear in time through the points (times[k], values[k])."""

    def _table(self, times: Sequence[Any], values: Sequence[Any]) -> None:
        unit = _KIND[self.kind][1]
        where = type(self).__name__
        if len(times) != len(values) or len(times) < 1:
            raise ModelError(f"{where}: times and values must be equally long and non-empty, got "
                             f"{len(times)} times and {len(values)} values")
        ts = tuple(to_si(x, "s", f"{where}: times[{k}]") for k, x in enumerate(times))
        vs = tuple(to_si(x, unit, f"{where}: values[{k}]") for k, x in enumerate(values))
        for k in range(1, len(ts)):
            if ts[k] < ts[k - 1]:
                raise ModelError(f"{where}: times must not decrease; times[{k}] = {ts[k]} s < "
                                 f"times[{k - 1}] = {ts[k - 1]} s")
        if not all(math.isfinite(x) for x in ts + vs):
            raise ModelError(f"{where}: times and values must be finite")
        self.times, self.table = ts, vs

    def options(self):
        return (self.times, self.table)

    modes = (Mode("segment", 0.0, "k: between times[k-1] and times[k] (0: before times[0])"),)

    def value(self, s):
        ts, vs = self.times, self.table
        pieces = [(sympy.Float(vs[0]), sympy.Eq(s.segment, 0))]
        for k in range(1, len(ts)):
            dt = ts[k] - ts[k - 1]
            if dt > 0:
                expr = vs[k - 1] + (vs[k] - vs[k - 1]) / dt * (s.t - ts[k - 1])
            else:  # a jump: the segment lasts no time
                expr = sympy.Float(vs[k])
            pieces.append((expr, sympy.Eq(s.segment, k)))
        pieces.append((sympy.Float(vs[-1]), True))
        return sympy.Piecewise(*pieces)

    def events(self, s):
        return [(s.t - tk, 1, f"breakpoint t = {tk:g} s") for tk in self.times]

    def on_event(self, which, ctx):
        ctx.modes["segment"] = max(ctx.modes["segment"], float(which + 1))

    def stop_times(self, p, t0, t_end):
        return [tk for tk in self.times if t0 < tk <= t_end]  # the corners: every breakpoint

    def mode_initial(self, mode):
        return float(sum(1 for tk in self.times if tk <= 0.0))


# ----- the concrete sources -------------------------------------------------------------------
_DOC = """{title}

Ports: p, n (pins).
Parameters: {params}.
States: none.{modes}
Effects: none.
Equations: ``p.f + n.f = 0``; {law} with {wave}.{note}
"""


def _make(kind: str, wave: type, title: str, params: tuple[Param, ...], wave_doc: str,
          modes_doc: str = "", note: str = "") -> type:
    amp, unit, what = _KIND[kind]
    base = VoltageSource if kind == "voltage" else CurrentSource
    name = f"{wave.__name__.strip('_')}{kind.capitalize()}"
    plist = "; ".join(f"{p.name} [{p.unit or '1'}] = {p.default:g} ({p.doc})" for p in params)
    law = "``p.e - n.e = u(t)``" if kind == "voltage" else "``p.f = -u(t)`` (u leaves at p)"
    doc = _DOC.format(title=title, params=plist, modes=modes_doc, law=law, wave=wave_doc, note=note)
    return type(name, (wave, base), {"parameters": params, "__doc__": doc, "__module__": __name__})


def _params(kind: str, which: str) -> tuple[Param, ...]:
    amp, unit, what = _KIND[kind]
    if which == "Constant":
        return (Param(amp, unit, 1.0, f"{kind}"),)
    if which == "Step":
        return (Param(amp, unit, 1.0, "height of the step"), Param("offset", unit, 0.0, "value before the step"),
                Param("start", "s", 0.0, "time of the step"))
    if which == "Sine":
        return (Param(amp, unit, 1.0, "amplitude"), Param("f", "Hz", 50.0, "frequency", bounds=">=0"),
                Param("phase", "rad", 0.0, "phase at the start"), Param("offset", unit, 0.0, "offset"),
                Param("start", "s", 0.0, "the sine starts at this time; offset before"))
    if which == "Pulse":
        return (Param(amp, unit, 1.0, "height of the pulse"), Param("offset", unit, 0.0, "low level"),
                Param("period", "s", 1.0, "period", bounds=">0"),
                Param("width", "s", 0.5, "time high in each period", bounds=">=0"),
                Param("start", "s", 0.0, "first rising edge"), Param("rise", "s", 0.0, "rise time", bounds=">=0"),
                Param("fall", "s", 0.0, "fall time", bounds=">=0"))
    return ()


def _define() -> dict[str, type]:
    out: dict[str, type] = {}
    for kind in ("voltage", "current"):
        amp = _KIND[kind][0]
        out[f"Constant{kind.capitalize()}"] = _make(
            kind, _Constant, f"Constant (DC) {kind} source.", _params(kind, "Constant"), f"``u = {amp}``")
        started = "\nModes: on (0 before start, 1 after; switched by the event at start)."
        out[f"Step{kind.capitalize()}"] = _make(
            kind, _Step, f"Step {kind} source (an event at ``start``).", _params(kind, "Step"),
            f"``u = offset + {amp} on``", modes_doc=started)
        out[f"Sine{kind.capitalize()}"] = _make(
            kind, _Sine, f"Sine {kind} source.", _params(kind, "Sine"),
            f"``u = offset + {amp} on sin(2 pi f (t - start) + phase)``", modes_doc=started)
        out[f"Pulse{kind.capitalize()}"] = _make(
            kind, _Pulse, f"Periodic trapezoidal pulse {kind} source, SPICE's PULSE (events and stop times at "
                          f"every corner).",
            _params(kind, "Pulse"), f"``u = offset`` (low), rising linearly to ``offset + {amp}`` over ``rise`` "
                                    f"from ``start + k period``, high for ``width``, falling over ``fall``, low to "
                                    f"the end of the period (rise = fall = 0: rectangular)",
            modes_doc="\nModes: phase (0 low, 1 rising, 2 high, 3 falling), edge (when the phase began), "
                      "switched at the corners, which are also the source's stop times.")
    return out


_generated = _define()
ConstantVoltage = _generated["ConstantVoltage"]
StepVoltage = _generated["StepVoltage"]
SineVoltage = _generated["SineVoltage"]
PulseVoltage = _generated["PulseVoltage"]
ConstantCurrent = _generated["ConstantCurrent"]
StepCurrent = _generated["StepCurrent"]
SineCurrent = _generated["SineCurrent"]
PulseCurrent = _generated["PulseCurrent"]


class _PWLSource:
    def __init__(self, name: str | None = None, /, *, times: Sequence[Any] = (0.0,),
                 values: Sequence[Any] = (0.0,), effects: Any = None) -> None:
        self._table(times, values)
        super().__init__(name, effects=effects)


_PWL_DOC = """Piecewise-linear {kind} source through the points (times[k], values[k]).

Ports: p, n (pins).
Parameters: (structural, given by keyword, not changeable after the build) times [s] = (0,)
(non-decreasing; a repeated time is a jump), values [{unit}] = (0,) (same length). The value is
values[0] before times[0] and values[-1] after times[-1].
States: none.
Effects: none.
Modes: segment (which interval of the table t is in; switched at the breakpoint events).
Equations: ``p.f + n.f = 0``; {law} with u the linear interpolation of the table;
an event and a stop time at every breakpoint.
"""


class PWLVoltage(_PWLSource, _PWL, VoltageSource):
    __doc__ = _PWL_DOC.format(kind="voltage", unit="V", law="``p.e - n.e = u(t)``")


class PWLCurrent(_PWLSource, _PWL, CurrentSource):
    __doc__ = _PWL_DOC.format(kind="current", unit="A", law="``p.f = -u(t)`` (u leaves at p)")


class SignalVoltage(VoltageSource):
    """Voltage source driven by a signal.

    Ports: p, n (pins); u (signal in, V).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.e - n.e = u``.
    """

    ports = (pin("p"), pin("n"), Signal("u", "in", "V", "voltage p - n"))

    def value(self, s):
        return s.u


class SignalCurrent(CurrentSource):
    """Current source driven by a signal; the current leaves at p.

    Ports: p, n (pins); u (signal in, A).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: ``p.f + n.f = 0``; ``p.f = -u``.
    """

    ports = (pin("p"), pin("n"), Signal("u", "in", "A", "current driven out of p"))

    def value(self, s):
        return s.u


__all__ = ["VoltageSource", "CurrentSource", "ConstantVoltage", "StepVoltage", "SineVoltage", "PulseVoltage",
           "PWLVoltage", "SignalVoltage", "ConstantCurrent", "StepCurrent", "SineCurrent", "PulseCurrent",
           "PWLCurrent", "SignalCurrent"]
