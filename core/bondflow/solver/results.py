"""What a run returns: :class:`Results` (the output points, status, message, statistics, events
and initialisations) and :class:`EventRecord`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any
from collections.abc import Callable

import numpy as np

from .initial import InitRecord


@dataclass
class EventRecord:
    """One handled event: time [s], ``which`` (indices of the functions that
    fired), ``names`` (their names if the DAE gives ``event_names``),
    ``message`` (the EventAction's), ``stop``."""

    t: float
    which: list[int]
    names: list[str]
    message: str = ""
    stop: bool = False


@dataclass
class Results:
    """Output of :func:`solve`.

    ``t`` (m,) [s]; ``y``, ``yp`` (m, n) in the variables' SI units (per
    second for yp); ``names``/``units`` (n,); ``status``: "success",
    "failed", "interrupted" or "stopped" (an event asked to stop);
    ``message``; ``stats``: steps, failed_steps, error_test_failures,
    convergence_failures, nre (difference quotients included), nje, nlu,
    newton_iters, events, stops (stop times reached), init_nre, init_nje,
    jacobian ("analytic", or how difference quotients made them:
    :mod:`bondflow.solver.differences`), nre_jacobian (the residual
    evaluations those took), time_s, linear_solver ("dense" or "sparse"), lu
    ("dense", "banded" or "superlu": what factored the last matrix), stepper
    ("specialised": the rules specialised to the system's size,
    :mod:`bondflow.solver.specialise`, or "numpy"), max_order, error_filter,
    error_filter_from;
    ``events``: list
    of :class:`EventRecord`; ``initial``:
    list of :class:`InitRecord` (the start, then one per event restart);
    ``exception``: the exception text if one ended the run; ``modes``: the
    DAE's ``mode_state()`` where the run ended.
    ``result["a.b"]`` is the column (m,) of the variable named "a.b".
    """

    t: np.ndarray
    y: np.ndarray
    yp: np.ndarray
    names: list[str]
    units: list[str]
    status: str
    message: str
    stats: dict[str, Any]
    events: list[EventRecord] = field(default_factory=list)
    initial: list[InitRecord] = field(default_factory=list)
    exception: str = ""
    _dense: list[tuple[float, float, int, np.ndarray, np.ndarray]] | None = field(default=None, repr=False)
    #: name -> (index, sign) for every alias of a variable (a compiled model's ``lookup``), or None
    lookup: Callable[[str], tuple[int, int]] | None = field(default=None, repr=False)
    #: name, y (m, n) -> column (m,) of a variable that is not a column of y (one the compiler
    #: eliminated by substitution: ReducedDAE.derive), or None
    derive: Callable[[str, np.ndarray], np.ndarray] | None = field(default=None, repr=False)
    #: the DAE's ``mode_state()`` where the run ended (the DAE itself is put back as it was before
    #: the run), or None for a DAE without modes
    modes: Any = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status == "success"

    def _find(self, name: str) -> tuple[int, int] | None:
        pos = self.__dict__.get("_pos")
        if pos is None:
            pos = self.__dict__["_pos"] = {nm: i for i, nm in enumerate(self.names)}
        if name in pos:
            return pos[name], 1
        if self.lookup is not None:
            try:
                return self.lookup(name)
            except KeyError:
                pass
        return None

    def _signed_index(self, name: str) -> tuple[int, int]:
        found = self._find(name)
        if found is None:
            close = [n for n in self.names if name.split(".")[-1] in n][:5]
            hint = f"; similar: {', '.join(close)}" if close else ""
            raise KeyError(f"no variable named {name!r} in the results ({len(self.names)} variables{hint})")
        return found

    def index(self, name: str) -> int:
        return self._signed_index(name)[0]

    def __getitem__(self, name: str) -> np.ndarray:
        """The column (m,) of variable ``name`` (any alias of it: ``tf.p2.f`` is ``-J2.port.f``)."""
        if not isinstance(name, str):
            raise TypeError(f"results are indexed by a variable's name, e.g. res[{self.names[0]!r}], not by "
                            f"{type(name).__name__} {name!r}; the output point i is res.t[i], res.y[i]"
                            if self.names else f"results are indexed by a variable's name, not by {name!r}")
        found = self._find(name)
        if found is None:
            if self.derive is None:
                self._signed_index(name)  # raises, with similar names
            return self.derive(name, self.y)
        i, sign = found
        return self.y[:, i] if sign == 1 else sign * self.y[:, i]

    def unit(self, name: str) -> str:
        """SI unit string of the variable ``name`` ("" for dimensionless)."""
        return self.units[self.index(name)]

    def derivative(self, name: str) -> np.ndarray:
        """Column (m,) of y' of ``name`` [unit/s]."""
        return self.yp[:, self.index(name)]

    def sol(self, t: float | np.ndarray) -> np.ndarray:
        """Dense output: y at t (scalar -> (n,), array (m,) -> (m, n)).

        Available when ``solve(..., dense_output=True)``; between steps it
        is the BDF interpolating polynomial of the step covering t.
        """
        if self._dense is None:
            raise RuntimeError("dense output was not kept: call solve(..., dense_output=True)")
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((len(ts), len(self.names)))
        ends = np.array([d[1] for d in self._dense])
        for j, tt in enumerate(ts):
            i = int(np.searchsorted(ends, tt))
            i = min(max(i, 0), len(self._dense) - 1)
            t_end, _, kold, psi, phi = self._dense[i]  # (base time, valid until, ...)
            out[j] = _interp(t_end, kold, psi, phi, tt)
        return out[0] if np.ndim(t) == 0 else out

    def __repr__(self) -> str:
        return (f"Results(status={self.status!r}, points={len(self.t)}, n={len(self.names)}, "
                f"steps={self.stats.get('steps')}, message={self.message!r})")


def _interp(t: float, kold: int, psi: np.ndarray, phi: np.ndarray, tt: float) -> np.ndarray:
    dt = tt - t
    out = phi[0].copy()
    c, gam = 1.0, dt / psi[0] if kold > 0 else 0.0
    for j in range(1, kold + 1):
        c *= gam
        gam = (dt + psi[j - 1]) / psi[j]
        out += c * phi[j]
    return out
