"""The DAE protocol: what a solver needs of a system F(t, y, y') = 0 of index two or less.

A DAE has n unknowns y and n equations. **What every DAE must give** (a user-written one too;
``docs/own-dae.md`` walks through one):

1. ``n``; ``names``, one canonical dotted name per variable; ``units``, SI unit strings ("" for
   dimensionless); ``t0`` [s].
2. ``kinds``: int8 array (n,), the class of each *variable*: ``DIFFERENTIAL`` (its derivative
   appears), ``ALGEBRAIC`` (index 1: fixed by the algebraic equations given the differential
   states) or ``INDEX2`` (fixed only through differentiated constraints, e.g. a Lagrange
   multiplier or a constraint force of the velocity formulation).
3. ``eq_kinds``: int8 array (n,), the class of each *equation*: ``DIFFERENTIAL`` (contains some
   y'), ``ALGEBRAIC`` (no y') or ``CONSTRAINT`` (no y', and it constrains differential
   variables: it must be differentiated once to fix the INDEX2 variables).
4. ``y0``, ``yp0``: arrays (n,), initial values and a guess of the derivatives; they need not be
   consistent (the solver makes them so).
5. ``residual(t, y, yp)`` -> F, array (n,).

**What a DAE may give**, with what the solver does without it:

6. ``jacobians(t, y, yp)`` -> (dF/dy, dF/dy') as scipy.sparse CSC (n, n), each on a pattern that
   never changes between calls, and ``jacobian(t, y, yp, c)`` -> dF/dy + c dF/dy' (CSC, fixed
   pattern; :class:`DAEBase` makes it from ``jacobians``). Without them: column-grouped difference
   quotients of the residual (:mod:`bondflow.solver.differences`) on the pattern of
   ``jacobian_patterns`` (a pair (dF/dy, dF/dy') of (rows, cols) arrays, boolean arrays or sparse
   matrices) or on one detected at the start; ``stats["jacobian"]`` says which.
7. Events: ``n_events`` (default 0); ``event_directions`` int8 (n_events,) with -1 (only falling
   zero crossings count), +1 (only rising) or 0 (both); ``events(t, y, yp)`` the event functions
   (n_events,); ``on_event(t, y, yp, fired)``, called once at a located event with ``fired`` a
   bool array (n_events,), may switch internal modes and returns an :class:`EventAction`;
   ``event_names`` (default "event i") for messages and the event log; ``event_owners`` int
   (n_events,), the component each function belongs to: after an action the solver fires, at
   the same instant, the functions of *other* components that the action made cross zero (a
   cascade), while a component's own functions may jump as its mode changes and are left to it
   (default: every unfired function counts).
8. Modes: ``mode_state()`` / ``set_mode_state(state)`` save and restore the discrete state that
   ``on_event`` changes (default: none), so that a run can put the DAE back as it found it.
9. ``stop_times(t0, t_end)`` -> times [s] the solver must hit exactly and not step across (the
   corners of piecewise inputs), joined to the run's ``tstops`` (default: none).
10. Hints: ``constant_jacobian`` (default False): F is affine in (y, y') with constant dF/dy and
   dF/dy', so one Newton iteration with a matrix at the current c solves the corrector;
   ``max_order`` (default 5): the highest BDF order the model's components allow;
   ``error_filter`` (default False): the model asks for the filtered error estimate (components
   whose undamped high-frequency modes need not be resolved); ``error_test`` (default None: every
   unknown): a bool mask (n,), False for the unknowns the local error test leaves out (derived
   quantities, :class:`bondflow.components.Var`); ``lookup(name)`` -> (index, sign)
   and ``derive(name, y)`` -> column: results found by names that are not columns of y (aliases,
   eliminated variables).
11. ``fast``: a :class:`FastPaths`, the faster forms of items 5-7 that a compiled model gives for
   small systems. A user-written DAE never needs it.

A DAE with no events sets ``n_events = 0``; :class:`DAEBase` gives the defaults of items 6-8.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse as sp

DIFFERENTIAL = 0
ALGEBRAIC = 1
INDEX2 = 2
CONSTRAINT = 2  # equation class: a constraint to differentiate once

KIND_NAMES = {DIFFERENTIAL: "differential", ALGEBRAIC: "algebraic", INDEX2: "index-2"}

#: Highest BDF order, the bound of ``max_order`` (BDF6 and above are not zero-stable; Brenan, Campbell &
#: Petzold 1996, 5.1).
MAX_ORDER = 5
#: The error filter is applied at most this many times (``error_filter`` as a number of passes;
#: docs/solver.md, "Error filter").
MAX_FILTER_PASSES = 8


@dataclass
class EventAction:
    """What to do after an event.

    ``y`` / ``yp``: new values (None keeps the current ones; the solver
    re-initialises consistently either way). ``stop``: end the integration
    here. ``message``: said in the results' event log.
    """

    y: np.ndarray | None = None
    yp: np.ndarray | None = None
    stop: bool = False
    message: str = ""


@dataclass(frozen=True)
class FastPaths:
    """Faster forms of the residual, the iteration matrix and the event functions, for the solver's
    small systems (each None where a DAE does not give it). Each equals its protocol counterpart to
    roundoff. ``y`` and ``yp`` given as lists are n Python floats, not to be modified.

    ``residual_floats(t, y, yp)``: F as a sequence of n floats (the specialised stepper keeps its
    state as floats: :mod:`bondflow.solver.specialise`).
    ``events_floats(t, y, yp)``: the event functions as a sequence of floats.
    ``iteration_matrix_floats(t, y, yp, c)``: dF/dy + c dF/dy' as a fresh list of its n * n entries,
    column by column.
    ``iteration_matrix_dense(t, y, yp, c)``: the same as a fresh Fortran-ordered (n, n) array, y and yp
    arrays (no scipy.sparse for a dense LU).
    ``jacobians_dense(t, y, yp)``: (dF/dy, dF/dy') as fresh dense (n, n) arrays.
    ``coo_patterns()``: ((rows, cols) of dF/dy, (rows, cols) of dF/dy'), the fixed patterns as int
    arrays, duplicates possible.
    """

    residual_floats: Callable[[float, list[float], list[float]], Sequence[float]] | None = None
    events_floats: Callable[[float, list[float], list[float]], Sequence[float]] | None = None
    iteration_matrix_floats: Callable[[float, list[float], list[float], float], list[float]] | None = None
    iteration_matrix_dense: Callable[[float, np.ndarray, np.ndarray, float], np.ndarray] | None = None
    jacobians_dense: Callable[[float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
    coo_patterns: Callable[[], tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]] | None = None


NO_FAST_PATHS = FastPaths()


def fast_paths(dae: Any) -> FastPaths:
    """The DAE's :class:`FastPaths`, or one with none."""
    fast = getattr(dae, "fast", None)
    return fast if isinstance(fast, FastPaths) else NO_FAST_PATHS


@runtime_checkable
class DAE(Protocol):
    """The attributes every DAE gives (items 1-5 of the module docstring); the rest are optional."""

    n: int
    names: Sequence[str]
    units: Sequence[str]
    kinds: np.ndarray
    eq_kinds: np.ndarray
    t0: float
    y0: np.ndarray
    yp0: np.ndarray

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray: ...


def _union_pattern(n: int, a: sp.csc_matrix, b: sp.csc_matrix):
    """CSC (indices, indptr) of the union of two patterns, and where each one's entries go in it."""
    def keys(m: sp.csc_matrix) -> np.ndarray:
        cols = np.repeat(np.arange(m.shape[1]), np.diff(m.indptr))
        return cols.astype(np.int64) * n + m.indices

    ka, kb = keys(a), keys(b)
    uniq = np.unique(np.concatenate([ka, kb]))
    indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)
    return (uniq % n).astype(np.int32), indptr, np.searchsorted(uniq, ka), np.searchsorted(uniq, kb)


class DAEBase:
    """Defaults for the optional parts of the protocol (no events, no modes),
    and ``jacobian`` from ``jacobians``.

    A hand-written DAE subclasses this and sets ``n``, ``names``, ``units``,
    ``kinds``, ``eq_kinds``, ``t0``, ``y0``, ``yp0`` and defines ``residual``
    (and, optionally, ``jacobians``).
    """

    n_events: int = 0
    event_directions: np.ndarray = np.zeros(0, dtype=np.int8)

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix:
        """dF/dy + c dF/dy' on the union of the two fixed patterns (a plain sparse sum would drop
        entries that happen to cancel, and the pattern would change between calls)."""
        jy, jyp = self.jacobians(t, y, yp)
        jy, jyp = sp.csc_matrix(jy), sp.csc_matrix(jyp)
        maps = self.__dict__.get("_iteration_maps")
        if maps is None or maps[0] != (jy.nnz, jyp.nnz):
            maps = self.__dict__["_iteration_maps"] = (
                (jy.nnz, jyp.nnz), *_union_pattern(self.n, jy, jyp))
        _, indices, indptr, pos_y, pos_yp = maps
        data = np.zeros(len(indices))
        np.add.at(data, pos_y, jy.data)
        np.add.at(data, pos_yp, c * jyp.data)
        return sp.csc_matrix((data, indices, indptr), shape=(self.n, self.n))

    def events(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def on_event(self, t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray) -> EventAction:
        return EventAction()

    def mode_state(self) -> Any:
        return None

    def set_mode_state(self, state: Any) -> None:
        return None
