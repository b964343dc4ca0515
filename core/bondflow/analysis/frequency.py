"""Frequency responses of a linearised model, with units, and Bode plots.

H(j w) = C (j w E - A)^{-1} B + D with w = 2 pi f, from the descriptor form
(one LU of j w E - A per frequency: sparse above a few thousand unknowns) or
from a reduced state space (reduced to Hessenberg form once, then a solve per
frequency: after Laub, IEEE Trans. Automat. Control 26, 1981). The descriptor form
needs no reduction, so it also gives the response of an improper transfer
function (an output that depends on an input's derivative).

The magnitude carries the unit output unit / input unit (``unit``); the
phase is in degrees, unwrapped along the frequencies.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any
from collections.abc import Sequence

import numpy as np

from ..units import parse_unit
from .linearize import Channel, LinearizationError, _transfer


def ratio_unit(out_unit: str, in_unit: str) -> str:
    """The unit of an output per input (``"rad/s"`` per ``"V"`` -> ``"rad/(V*s)"``), compact SI; "" when
    dimensionless."""
    u = parse_unit(out_unit or "") / parse_unit(in_unit or "")
    if u.dimensionless and str(u) in ("", "dimensionless"):
        return ""
    try:
        text = format(u, "~C")
    except Exception:  # noqa: BLE001 - pint's compact format cannot spell every unit
        text = str(u)
    return "" if text in ("", "dimensionless") else text


@dataclass
class FrequencyResponse:
    """H at frequencies ``f`` (nf,) [Hz]: ``H`` complex (nf, p, m) for the ``outputs`` (p) and ``inputs`` (m).

    ``magnitude(o, i)`` is |H| in ``unit(o, i)`` (output unit per input unit); ``db(o, i)`` is
    20 log10 |H| of the magnitude in those SI units; ``phase_deg(o, i)`` the phase in degrees, unwrapped.
    Outputs and inputs are given by name or position (default 0)."""

    f: np.ndarray
    H: np.ndarray
    inputs: list[Channel]
    outputs: list[Channel]

    def _pair(self, output: Any, input: Any) -> tuple[int, int]:
        def pos(which: Any, chans: list[Channel], what: str) -> int:
            if isinstance(which, (int, np.integer)):
                if not 0 <= which < len(chans):
                    raise IndexError(f"{what} {which}: there are {len(chans)}")
                return int(which)
            names = [c.name for c in chans]
            if which not in names:
                raise KeyError(f"no {what} {which!r}; the {what}s are {', '.join(names) or 'none'}")
            return names.index(which)

        return pos(output, self.outputs, "output"), pos(input, self.inputs, "input")

    def response(self, output: Any = 0, input: Any = 0) -> np.ndarray:
        """H (nf,) complex of one output per one input."""
        o, i = self._pair(output, input)
        return self.H[:, o, i]

    def magnitude(self, output: Any = 0, input: Any = 0) -> np.ndarray:
        return np.abs(self.response(output, input))

    def db(self, output: Any = 0, input: Any = 0) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.magnitude(output, input))

    def phase_deg(self, output: Any = 0, input: Any = 0) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response(output, input))))

    def unit(self, output: Any = 0, input: Any = 0) -> str:
        o, i = self._pair(output, input)
        return ratio_unit(self.outputs[o].unit, self.inputs[i].unit)

    def write_csv(self, path: str | Path, output: Any = 0, input: Any = 0) -> Path:
        """Write f [Hz], |H| [unit], |H| [dB], phase [deg] (and Re, Im of H) of one pair to ``path``."""
        path = Path(path)
        unit = self.unit(output, input)
        u = f" [{unit}]" if unit else ""
        H = self.response(output, input)
        data = np.column_stack([self.f, np.abs(H), self.db(output, input), self.phase_deg(output, input),
                                H.real, H.imag])
        header = f"f [Hz],magnitude{u},magnitude [dB],phase [deg],real{u},imag{u}"
        np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")
        return path


def frequency_response(system: Any, f_hz: Sequence[float] | np.ndarray, *, inputs: Sequence[Any] | None = None,
                       outputs: Sequence[Any] | None = None) -> FrequencyResponse:
    """H(j 2 pi f) of a :class:`~bondflow.analysis.linearize.DescriptorSystem` or
    :class:`~bondflow.analysis.linearize.StateSpaceSystem` at the frequencies ``f_hz`` [Hz] (positive).
    ``inputs``/``outputs``: names or positions to keep (default all)."""
    f = np.asarray(f_hz, dtype=float).ravel()
    if not len(f) or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise LinearizationError(f"frequencies must be positive and finite [Hz], got {f_hz!r}")
    if not system.inputs or not system.outputs:
        raise LinearizationError("a frequency response needs at least one input and one output; linearise with "
                                 "inputs=[...] and outputs=[...]")
    H = _transfer(system, 2j * np.pi * f)
    fr = FrequencyResponse(f, H, list(system.inputs), list(system.outputs))
    if inputs is not None or outputs is not None:
        oi = [fr._pair(o, 0)[0] for o in (outputs if outputs is not None else range(len(fr.outputs)))]
        ii = [fr._pair(0, i)[1] for i in (inputs if inputs is not None else range(len(fr.inputs)))]
        fr = FrequencyResponse(f, H[:, oi][:, :, ii], [fr.inputs[i] for i in ii], [fr.outputs[o] for o in oi])
    return fr


def log_frequencies(f_from: float, f_to: float, points: int = 200) -> np.ndarray:
    """``points`` frequencies [Hz] evenly spaced in log from ``f_from`` to ``f_to``."""
    if not (f_from > 0 and f_to > f_from):
        raise LinearizationError(f"frequency range: expected 0 < from < to, got from {f_from:g} Hz, to {f_to:g} Hz")
    if points < 2:
        raise LinearizationError(f"frequency range: at least 2 points, got {points}")
    return np.logspace(np.log10(f_from), np.log10(f_to), int(points))


def bode_plot(fr: FrequencyResponse, path: str | Path | None = None, output: Any = 0, input: Any = 0,
              title: str | None = None) -> Any:
    """A Bode plot (magnitude in its unit on a log axis, phase in degrees) of one output per one input;
    written to ``path`` (PNG) when given. Returns the matplotlib figure (needs matplotlib:
    ``pip install bondflow[plot]``)."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    o, i = fr._pair(output, input)
    unit = fr.unit(o, i)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    ax1.loglog(fr.f, fr.magnitude(o, i))
    ratio = f"{fr.outputs[o].name} / {fr.inputs[i].name}"
    ax1.set_ylabel(f"|{ratio}|" + (f" [{unit}]" if unit else ""))
    ax1.grid(True, which="both", alpha=0.3)
    ax2.semilogx(fr.f, fr.phase_deg(o, i))
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax2.grid(True, which="both", alpha=0.3)
    ax1.set_title(title or f"Bode: {ratio}")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


__all__ = ["FrequencyResponse", "bode_plot", "frequency_response", "log_frequencies", "ratio_unit"]
