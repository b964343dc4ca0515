"""Ideal switches, opened and closed by events: by a control signal or at given times."""

from __future__ import annotations

from bondflow import Mode, Param, Signal

from .interfaces import TwoPin, pin


#: A time that never comes [s] (a finite default, as parameters must have one).
NEVER = 1e30


def _switch_law(s, v, i):
    return [s.closed * (v - s.Ron * i) + (1 - s.closed) * (i - s.Goff * v)]


_LOSSES = (Param("Ron", "ohm", 0.0, "resistance when closed", bounds=">=0"),
           Param("Goff", "S", 0.0, "conductance when open", bounds=">=0"))


class IdealSwitch(TwoPin):
    """Ideal switch controlled by a signal: closed while ``control > threshold``.

    Ports: p, n (pins); control (signal in, dimensionless).
    Parameters: Ron [ohm] = 0 (resistance when closed); Goff [S] = 0 (conductance when open);
    threshold [1] = 0.5.
    States: none.
    Modes: closed = 0 (give ``closed=1`` if the control starts above the threshold).
    Effects: none.
    Equations: ``p.f + n.f = 0``; closed: ``v = Ron i``; open: ``i = Goff v``.
    Events: open and the control rises through threshold -> closed; closed and it falls
    through the threshold -> open.
    """

    ports = (pin("p"), pin("n"), Signal("control", "in", "", "closed while above the threshold"))
    parameters = (*_LOSSES, Param("threshold", "", 0.5, "control level at which the switch changes"))
    modes = (Mode("closed", 0.0, "1 while closed"),)

    def law(self, s, v, i):
        return _switch_law(s, v, i)

    def events(self, s):
        # each crossing is armed only in the mode it leaves, so a restart right at the
        # threshold cannot fire the same switch twice
        level = s.control - s.threshold
        return [((1 - s.closed) * level - s.closed, 1, "closes"), (s.closed * level + (1 - s.closed), -1, "opens")]

    def on_event(self, which, ctx):
        ctx.modes["closed"] = 1.0 if which == 0 else 0.0

    def dissipation(self, s):
        return (s.p.e - s.n.e) * s.p.f


class TimedSwitch(TwoPin):
    """Ideal switch that closes at ``t_close`` and opens at ``t_open`` (events at both).

    Ports: p, n (pins).
    Parameters: Ron [ohm] = 0; Goff [S] = 0; t_close [s] = 0 (closing time);
    t_open [s] = 1e30 (opening time; the default never comes). The state at the start follows the
    times given at construction (closed iff t_close <= 0 < t_open).
    States: none.
    Modes: closed.
    Effects: none.
    Equations: ``p.f + n.f = 0``; closed: ``v = Ron i``; open: ``i = Goff v``.
    Events: t = t_close -> closed; t = t_open -> open.
    """

    parameters = (*_LOSSES, Param("t_close", "s", 0.0, "closing time"),
                  Param("t_open", "s", NEVER, "opening time (default: never)"))
    modes = (Mode("closed", 0.0, "1 while closed"),)

    def mode_initial(self, mode):
        if mode.name in self.values:
            return float(self.values[mode.name])
        tc = self.si_value(self.parameters[2], "s")
        to = self.si_value(self.parameters[3], "s")
        return 1.0 if tc <= 0.0 < to else 0.0

    def law(self, s, v, i):
        return _switch_law(s, v, i)

    def events(self, s):
        return [(s.t - s.t_close, 1, "closes"), (s.t - s.t_open, 1, "opens")]

    def on_event(self, which, ctx):
        ctx.modes["closed"] = 1.0 if which == 0 else 0.0

    def dissipation(self, s):
        return (s.p.e - s.n.e) * s.p.f


__all__ = ["IdealSwitch", "TimedSwitch"]
