"""The DAE protocol every solver consumes.

A DAE is F(t, y, y') = 0 with n unknowns and n equations, of index two or
less. What a solver may rely on:

1. ``n``, ``names`` (one canonical dotted name per variable), ``units`` (SI
   unit strings, "" for dimensionless), ``t0``.
2. ``kinds``: int8 array of shape (n,), the class of each *variable*:
   ``DIFFERENTIAL`` (its derivative appears), ``ALGEBRAIC`` (index 1: fixed
   by the algebraic equations given the differential states) or ``INDEX2``
   (fixed only through differentiated constraints, e.g. a Lagrange
   multiplier or a constraint force of the velocity formulation).
3. ``eq_kinds``: int8 array of shape (n,), the class of each *equation*:
   ``DIFFERENTIAL`` (contains some y'), ``ALGEBRAIC`` (no y') or
   ``CONSTRAINT`` (no y', and it constrains differential variables: it must be
   differentiated once to fix the INDEX2 variables).
4. ``y0``, ``yp0``: arrays (n,), the user's initial values and a guess of the
   derivatives; not necessarily consistent.
5. ``residual(t, y, yp)`` returns F, shape (n,).
6. ``jacobians(t, y, yp)`` returns (dF/dy, dF/dy') as scipy.sparse CSC
   matrices of shape (n, n), each with a sparsity pattern that never changes
   between calls; ``jacobian(t, y, yp, c)`` returns the iteration matrix
   dF/dy + c dF/dy' (CSC, fixed pattern).
7. Events: ``n_events``; ``event_directions`` int8 (n_events,) with -1
   (only falling zero crossings count), +1 (only rising) or 0 (both);
   ``events(t, y, yp)`` the event functions, shape (n_events,);
   ``on_event(t, y, yp, fired)`` is called once at a located event with
   ``fired`` a bool array (n_events,); it may switch internal modes and
   returns an :class:`EventAction`.
8. ``set_mode_state(state)`` / ``mode_state()`` save and restore the
   discrete state that ``on_event`` may change (so a solver can roll back).
9. Optional: ``event_owners`` int (n_events,), the component each event
   function belongs to. After an event's action a solver fires, at the same
   instant, the functions of *other* components that the action made cross
   zero (a cascade); a component's own functions may jump as its mode
   changes and are left to it. Without it, every unfired function counts.
10. Optional: ``constant_jacobian`` True when F is affine in (y, y') with
   dF/dy and dF/dy' that do not change during a run (a linear time-invariant
   model): a Newton step with an iteration matrix made at the current c then
   solves the corrector exactly, and a solver may stop after it.
11. Optional, for a solver's dense LU of small systems (each saves the
   ~40 us a scipy.sparse matrix costs to build): ``iteration_matrix_dense(t,
   y, yp, c)``, dF/dy + c dF/dy' as a fresh dense (n, n) array (compiled
   models), and/or ``jacobians_dense(t, y, yp)``, (dF/dy, dF/dy') as fresh
   dense (n, n) arrays (the reference problems and compiled models; the
   error filter and the consistent initialisation use them); each equal to
   its CSC counterpart to roundoff.
12. Optional, for the solver's generated stepper of small systems
   (:mod:`bondflow.solver.unrolled`, whose state is Python floats):
   ``residual_floats(t, y, yp)`` with t a float and y, yp lists of n floats
   (not to be modified), returning F as a sequence of n floats equal to
   ``residual``; it spares two arrays made and one taken apart per call
   (~1.5 us, against a small model's ~2 us residual). Likewise
   ``iteration_matrix_floats(t, y, yp, c)``, the n * n entries of the matrix
   of item 11, column by column, as a fresh list of floats (the stepper
   factors matrices of up to 5 unknowns in float code), and ``events_floats(t,
   y, yp)``, the event functions as a sequence of floats, which the solver
   reads after every step of a model with events.

A DAE with no events sets ``n_events = 0``; :class:`DAEBase` gives these
defaults.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np
import scipy.sparse as sp

DIFFERENTIAL = 0
ALGEBRAIC = 1
INDEX2 = 2
CONSTRAINT = 2  # equation class: a constraint to differentiate once

KIND_NAMES = {DIFFERENTIAL: "differential", ALGEBRAIC: "algebraic", INDEX2: "index-2"}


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


@runtime_checkable
class DAE(Protocol):
    n: int
    names: Sequence[str]
    units: Sequence[str]
    kinds: np.ndarray
    eq_kinds: np.ndarray
    t0: float
    y0: np.ndarray
    yp0: np.ndarray
    n_events: int
    event_directions: np.ndarray

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray: ...

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]: ...

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix: ...

    def events(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray: ...

    def on_event(self, t: float, y: np.ndarray, yp: np.ndarray, fired: np.ndarray) -> EventAction: ...

    def mode_state(self) -> Any: ...

    def set_mode_state(self, state: Any) -> None: ...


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
    and ``jacobians``.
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
