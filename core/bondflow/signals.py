"""Signal blocks: sources of signals in time, and the effort and flow sensors.

Each block has one control output ``y``. Time functions with a corner or a
jump (Step, Ramp) declare it as an event, so the solver restarts there.
"""

from __future__ import annotations

from typing import Any

import sympy

from .components import Component, Mode, ModelError, Param
from .ports import Power, Signal


class Constant(Component):
    """A constant signal.

    Ports: y (signal out).
    Parameters: k [] = 0.
    States: none.
    Effects: none.
    Equations: y = k.
    """

    ports = (Signal("y", "out"),)
    parameters = (Param("k", "", 0.0, "value"),)

    def equations(self, s):
        return [s.y - s.k]


class _Switched(Component):
    """A time function that switches on at t0: the mode ``on`` changes only at the event, so the
    residual stays smooth between events (a Heaviside in the residual would stall the step at t0)."""

    modes = (Mode("on", 0.0, "0 before t0, 1 after"),)

    def events(self, s):
        return [(s.t - s.t0, 1, "switches on at t0")]

    def on_event(self, which, ctx):
        ctx.modes["on"] = 1.0

    def mode_initial(self, mode: Mode) -> float:
        t0 = self.si_value(next(p for p in self.parameters if p.name == "t0"), "s")
        return 1.0 if t0 <= 0.0 else 0.0


class Step(_Switched):
    """A step: offset before t0, offset + height from t0 on (an event at t0 switches it).

    Ports: y (signal out).
    Parameters: height [] = 1; t0 [s] = 0; offset [] = 0.
    States: none (mode ``on``: 0 before t0, 1 after).
    Effects: none.
    Equations: y = offset + height on.
    """

    ports = (Signal("y", "out"),)
    parameters = (Param("height", "", 1.0), Param("t0", "s", 0.0), Param("offset", "", 0.0))

    def equations(self, s):
        return [s.y - s.offset - s.height * s.on]


class Ramp(_Switched):
    """A ramp: offset before t0, then rising with slope (an event at t0 switches it).

    Ports: y (signal out).
    Parameters: slope [1/s] = 1; t0 [s] = 0; offset [] = 0.
    States: none (mode ``on``: 0 before t0, 1 after).
    Effects: none.
    Equations: y = offset + slope (t - t0) on.
    """

    ports = (Signal("y", "out"),)
    parameters = (Param("slope", "1/s", 1.0), Param("t0", "s", 0.0), Param("offset", "", 0.0))

    def equations(self, s):
        return [s.y - s.offset - s.slope * (s.t - s.t0) * s.on]


class Sine(Component):
    """A sine wave.

    Ports: y (signal out).
    Parameters: amplitude [] = 1; frequency [Hz] = 1; phase [rad] = 0; offset [] = 0.
    States: none.
    Effects: none.
    Equations: y = offset + amplitude sin(2 pi frequency t + phase).
    """

    ports = (Signal("y", "out"),)
    parameters = (Param("amplitude", "", 1.0), Param("frequency", "Hz", 1.0, bounds=">=0"), Param("phase", "rad", 0.0),
                  Param("offset", "", 0.0))

    def equations(self, s):
        return [s.y - s.offset - s.amplitude * sympy.sin(2 * sympy.pi * s.frequency * s.t + s.phase)]


class Expression(Component):
    """A signal given by an expression of t, of inputs u1..un and of named SI parameters:
    ``Expression(expr="A*sin(w*t) + u1", inputs=1, A=2.0, w=3.0)``.

    Ports: y (signal out); u1 .. un (signal in).
    Parameters: the names the expression uses, given by keyword (SI).
    States: none.
    Effects: none.
    Equations: y = expr(t, u1, .., un).
    """

    parameters = ()

    def __init__(self, name: str | None = None, /, *, expr: str, inputs: int = 0, **values: Any):
        self.expr = expr
        self.n_inputs = int(inputs)
        self._expr_params = tuple(values)
        allowed = {"t", *self._expr_params, *(f"u{i + 1}" for i in range(self.n_inputs))}
        try:
            parsed = sympy.sympify(expr, locals={n: sympy.Symbol(n, real=True) for n in allowed})
        except (sympy.SympifyError, SyntaxError, TypeError) as exc:
            raise ModelError(f"Expression {name or ''}: cannot read {expr!r}: {exc}") from None
        unknown = {str(x) for x in parsed.free_symbols} - allowed
        if unknown:
            raise ModelError(f"Expression {name or ''}: {expr!r} uses {sorted(unknown)}; it may use t, "
                             f"{', '.join(sorted(allowed - {'t'})) or 'no inputs or parameters'}")
        super().__init__(name, **values)

    def port_specs(self):
        return (Signal("y", "out"), *(Signal(f"u{i + 1}", "in") for i in range(self.n_inputs)))

    def active_parameters(self):
        return [Param(n, "", None, "expression parameter (SI)") for n in getattr(self, "_expr_params", ())]

    def options(self):
        return (self.expr, self.n_inputs, self._expr_params)

    def equations(self, s):
        env = {n: getattr(s, n) for n in (*self._expr_params, *(f"u{i + 1}" for i in range(self.n_inputs)))}
        env["t"] = s.t
        return [s.y - sympy.sympify(self.expr, locals=env)]


class EffortSensor(Component):
    """Measures the effort at its port and draws no flow.

    Ports: port (generic power port); y (signal out, in the unit of port's effort).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.f = 0; y = port.e.
    """

    ports = (Power("port"), Signal("y", "out", "{port.e}", "the effort at port"))

    def equations(self, s):
        return [s.port.f, s.y - s.port.e]


class FlowSensor(Component):
    """Measures the flow into its port with no effort drop.

    Ports: port (generic power port); y (signal out, in the unit of port's flow).
    Parameters: none.
    States: none.
    Effects: none.
    Equations: port.e = 0; y = port.f.
    """

    ports = (Power("port"), Signal("y", "out", "{port.f}", "the flow into port"))

    def equations(self, s):
        return [s.port.e, s.y - s.port.f]
