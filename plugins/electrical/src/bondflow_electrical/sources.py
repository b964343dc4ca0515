"""Voltage and current sources: constant, step, sine, pulse, piecewise-linear, signal-driven.

Conventions: a voltage source sets ``v = p.e - n.e``; a current source drives
the current ``I`` *out of its p pin* into the circuit (it enters at n), like a
battery's positive terminal, so ``p.f = -I`` (the core's SF convention: the
flow delivered leaves the source).

Waveforms with a jump or a corner (step, pulse, piecewise-linear, a delayed
sine) declare their switching instants as events, so the solver restarts
exactly there instead of stepping over a discontinuity, and switch their law
through a mode changed only at those events (``on``, ``high``, ``segment``), so
the residual is smooth between events. The pulse edges are the rising zero
crossings of gated sines (a floor()-based formula of t could round to the wrong
side of an edge at the located event time).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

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


class _Pulse:
    modes = (Mode("high", 0.0, "1 while the pulse is high, 0 while low (toggled at the edges)"),)

    def value(self, s):
        return s.offset + getattr(s, _KIND[self.kind][0]) * s.high

    def events(self, s):
        return [(_gated_sine(s.t, s.start, s.period), 1, "rising edge"),
                (_gated_sine(s.t, s.start + s.width, s.period), 1, "falling edge")]

    def on_event(self, which, ctx):
        ctx.modes["high"] = 1.0 if which == 0 else 0.0

    def mode_initial(self, mode):
        start, period, width = _si(self, "start", "s"), _si(self, "period", "s"), _si(self, "width", "s")
        where = self.path or type(self).__name__
        if not period > 0 or not 0 < width < period:
            raise ModelError(f"{where}: expected period > 0 and 0 < width < period, got period = {period} s, "
                             f"width = {width} s")
        if mode.name in self.values:
            return float(self.values[mode.name])
        return 1.0 if start <= 0.0 and (-start) % period < width else 0.0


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
                Param("start", "s", 0.0, "first rising edge"))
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
            kind, _Pulse, f"Periodic rectangular pulse {kind} source (events at every edge).",
            _params(kind, "Pulse"), f"``u = offset + {amp} high``",
            modes_doc="\nModes: high (1 from start + k period to start + k period + width, else 0).")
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
an event at every breakpoint.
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
