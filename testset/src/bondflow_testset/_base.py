"""Shared pieces of the reference problems: the reference record, the optional
ODE form, and the base class.

Every problem is a :class:`bondflow.dae.DAEBase` with analytic sparse
Jacobians of fixed sparsity pattern. A problem may also offer

- ``ode_form()``: an equivalent explicit ODE z' = f(t, z) (possibly in other
  coordinates) and the map back to the DAE's y, so that scipy's ``solve_ivp``
  can reproduce the reference;
- ``casadi_residual(t, y, yp)``: the residual written with generic arithmetic
  and the math functions of :func:`_math_for`, so that the same code builds a
  CasADi SX expression (the benchmarks use it). Nothing here imports casadi
  unless such an expression is passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse as sp

from bondflow.cache import generated_module
from bondflow.dae import DAEBase, FastPaths


@dataclass(frozen=True)
class Reference:
    """A published reference solution at one time.

    ``t_end``: end time [s or the problem's time unit]. ``y``: reference
    values, shape (len(indices),), of the variables ``indices`` (indices into
    the DAE's y; all of them when the whole state is known). ``source``: where
    the numbers come from. ``rtol``/``atol``: the error weights the published
    scores use (scalars or arrays shaped like ``y``), ``None`` when the
    problem states none.
    """

    t_end: float
    y: np.ndarray
    indices: np.ndarray
    source: str
    rtol: float | np.ndarray | None = None
    atol: float | np.ndarray | None = None

    def select(self, y_full: np.ndarray) -> np.ndarray:
        """The components of a full DAE state (n,) that this reference covers."""
        return np.asarray(y_full)[self.indices]


@dataclass
class ODEForm:
    """An explicit ODE equivalent to a DAE, for scipy's ``solve_ivp``.

    ``fun(t, z)`` -> z' (m,); ``jac(t, z)`` -> dense or sparse (m, m) or None;
    ``z0`` (m,); ``to_y(t, z)`` maps z (m,) to the DAE's full state y (n,).
    """

    fun: Callable[[float, np.ndarray], np.ndarray]
    jac: Callable[[float, np.ndarray], Any] | None
    z0: np.ndarray
    to_y: Callable[[float, np.ndarray], np.ndarray]
    note: str = ""


def _on_floats(name: str) -> Callable[[float], float]:
    f, g = getattr(math, name), getattr(np, name)

    def on_floats(x: float) -> float:
        try:
            return f(x)
        except (OverflowError, ValueError):  # (numpy's inf or nan, with its warning)
            return float(g(x))

    on_floats.__name__ = name
    return on_floats


#: exp, sin, cos and sqrt for the generic residuals evaluated on Python floats: math's (~0.1 us a
#: call with the guard, against ~0.8 us for numpy's on a float, whose numpy scalar result costs
#: ~5x a float in arithmetic), numpy's where math's raises (an overflowing trial Newton iterate
#: gives inf, which the solver rejects, as numpy's arrays would). math's may differ from numpy's
#: vectorised functions in the last bit (numpy's AVX-512 loops round differently); a problem's
#: residual on arrays evaluates these same floats, so its two residuals stay equal.
FLOAT_MATH = SimpleNamespace(**{name: _on_floats(name) for name in ("exp", "sin", "cos", "sqrt")})


def _math_for(*xs: Any) -> Any:
    """The math functions for the arguments' number type: casadi when any
    argument is a CasADi symbol (SX/MX/DM; casadi is imported only in that
    case), :data:`FLOAT_MATH` when all are Python floats or lists, else numpy
    (arrays, numpy scalars)."""
    mth = FLOAT_MATH
    for x in xs:
        module = type(x).__module__
        if module != "builtins":
            if module.startswith("casadi"):
                import casadi  # noqa: PLC0415 - optional, benchmarks only

                return casadi
            mth = np
    return mth


def csc_from_pattern(n: int, rows: np.ndarray, cols: np.ndarray) -> tuple[sp.csc_matrix, np.ndarray]:
    """A CSC matrix (n, n) with the structural nonzeros (rows, cols), all
    stored (even where a value is 0), and the permutation ``perm`` such that
    ``mat.data[:] = values[perm]`` fills it from values listed in the order of
    (rows, cols). The pattern then never changes between calls."""
    rows = np.asarray(rows, dtype=np.int64)
    cols = np.asarray(cols, dtype=np.int64)
    order = np.lexsort((rows, cols))  # column-major, rows sorted within a column
    r, c = rows[order], cols[order]
    if len(r) > 1 and np.any((np.diff(c) == 0) & (np.diff(r) == 0)):
        raise ValueError("duplicate (row, col) in a Jacobian pattern")
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.add.at(indptr, c + 1, 1)
    indptr = np.cumsum(indptr).astype(np.int32)
    mat = sp.csc_matrix((np.zeros(len(r)), r.astype(np.int32), indptr), shape=(n, n))
    return mat, order


class PatternMatrix:
    """A sparse matrix with a fixed pattern, refilled from a value vector.

    Build it once from the structural (rows, cols); ``fill(values)`` returns
    a fresh CSC matrix (a copy, so callers may keep it) with those values.
    """

    def __init__(self, n: int, rows: Sequence[int], cols: Sequence[int]):
        self.n = n
        self._mat, self._perm = csc_from_pattern(n, np.asarray(rows), np.asarray(cols))

    @property
    def nnz(self) -> int:
        return self._mat.nnz

    def fill(self, values: np.ndarray) -> sp.csc_matrix:
        m = self._mat.copy()
        m.data[:] = np.asarray(values, dtype=float)[self._perm]
        return m


class ReferenceProblem(DAEBase):
    """Base of the reference problems: names, units, kinds, initial values,
    a :class:`Reference`, and a check that the protocol attributes agree."""

    title: str = ""
    n: int
    names: list[str]
    units: list[str]
    kinds: np.ndarray
    eq_kinds: np.ndarray
    t0: float = 0.0
    y0: np.ndarray
    yp0: np.ndarray
    reference: Reference

    # -- the Jacobians --------------------------------------------------------
    # A problem defines ``_dfdy(t, y)``, dF/dy as a fresh dense (n, n) array that is zero outside its
    # fixed pattern, or ``_dfdy_floats(t, y)``, its values on the pattern (a list, y a list of floats,
    # from which the small-system stepper's matrix is made without numpy: ~1 us where _dfdy and the
    # sum with c dF/dy' cost ~4), and calls ``_set_patterns`` with that pattern and its constant dF/dy'. The CSC
    # Jacobians of the protocol and the dense ones of the small-system path (``jacobians_dense``,
    # without scipy.sparse construction, which costs ~40 us a matrix) then hold the same values. A
    # problem may instead define its own ``jacobians`` (CSC), which ``jacobians_dense`` then expands.
    _jy: PatternMatrix
    _jy_rows: np.ndarray
    _jy_cols: np.ndarray
    _jyp_dense: np.ndarray
    _jyp_csc: sp.csc_matrix

    def _set_patterns(self, rows: Sequence[int], cols: Sequence[int], jyp: np.ndarray) -> None:
        """dF/dy's fixed pattern (rows, cols) and the constant dF/dy' (n, n) (its nonzeros are its pattern)."""
        self._jy_rows, self._jy_cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
        self._jy = PatternMatrix(self.n, self._jy_rows, self._jy_cols)
        self._jyp_dense = np.array(jyp, dtype=float)
        self._jyp_csc = sp.csc_matrix(self._jyp_dense)
        self._matrix_of_values = _matrix_code(self.n, self._jy_rows, self._jy_cols, self._jyp_dense)

    @property
    def fast(self) -> FastPaths:
        """The solver's fast paths (:class:`bondflow.dae.FastPaths`): the residual on floats where the
        problem has one, the dense Jacobians and the matrix on floats, the fixed patterns (made once)."""
        fast = self.__dict__.get("_fast")
        if fast is None:
            fast = self._fast = FastPaths(
                residual_floats=getattr(self, "residual_floats", None),
                iteration_matrix_floats=self.iteration_matrix_floats,
                jacobians_dense=self.jacobians_dense,
                coo_patterns=self.coo_patterns if "_jy_rows" in self.__dict__ else None)
        return fast

    @property
    def coo_patterns(self) -> Callable[[], tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]]:
        """() -> ((rows, cols) of dF/dy, (rows, cols) of dF/dy'): the fixed patterns, as a compiled
        model offers them (consistent initialisation reads them); absent for a problem with its own
        ``jacobians``."""
        if "_jy_rows" not in self.__dict__:
            raise AttributeError(f"{type(self).__name__} has no fixed Jacobian patterns")
        return self._fixed_patterns

    def _fixed_patterns(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        return (self._jy_rows, self._jy_cols), np.nonzero(self._jyp_dense)

    _dfdy_floats: Callable[[float, list[float]], list[float]] | None = None

    def _dfdy(self, t: float, y: np.ndarray) -> np.ndarray:
        if self._dfdy_floats is None:
            raise NotImplementedError(f"{type(self).__name__} defines neither _dfdy nor its own jacobians")
        J = np.zeros((self.n, self.n))
        J[self._jy_rows, self._jy_cols] = self._dfdy_floats(t, y.tolist())
        return J

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """F (n,): the problem's ``residual_floats`` (a fast path: bondflow.dae.FastPaths) on Python floats, where
        unpacking arrays and numpy-scalar arithmetic cost ~5x as much (a problem without it defines
        its own ``residual``)."""
        return np.array(self.residual_floats(float(t), np.asarray(y, dtype=float).tolist(),
                                             np.asarray(yp, dtype=float).tolist()))

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(dF/dy, dF/dy'), CSC (n, n), fixed patterns."""
        J = self._dfdy(t, np.asarray(y, dtype=float))
        return self._jy.fill(J[self._jy_rows, self._jy_cols]), self._jyp_csc.copy()

    def jacobians_dense(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dF/dy, dF/dy') as fresh dense (n, n) arrays, equal to :meth:`jacobians`."""
        if "_jyp_dense" not in self.__dict__:  # a problem with its own CSC jacobians
            jy, jyp = self.jacobians(t, y, yp)
            return jy.toarray(), jyp.toarray()
        return self._dfdy(t, np.asarray(y, dtype=float)), self._jyp_dense.copy()

    def iteration_matrix_floats(self, t: float, y: list[float], yp: list[float], c: float) -> list[float]:
        """The n * n entries of dF/dy + c dF/dy', column by column, at y, yp given as lists of floats
        (a fast path: bondflow.dae.FastPaths), equal to :meth:`jacobians_dense`'s jy + c jyp."""
        if "_jyp_dense" not in self.__dict__:  # a problem with its own CSC jacobians
            jy, jyp = self.jacobians_dense(t, np.array(y), np.array(yp))
            return np.add(jy, c * jyp, order="F").ravel(order="F").tolist()
        if self._dfdy_floats is None:
            a = self._dfdy(t, np.array(y))
            a += c * self._jyp_dense
            return a.ravel(order="F").tolist()
        return self._matrix_of_values(self._dfdy_floats(t, y), c)

    def _check(self) -> None:
        n = self.n
        for attr in ("names", "units", "kinds", "eq_kinds", "y0", "yp0"):
            if len(getattr(self, attr)) != n:
                raise ValueError(f"{type(self).__name__}.{attr} has length {len(getattr(self, attr))}, "
                                 f"expected n = {n}")

    # -- the iteration matrix with a fixed pattern --------------------------------
    # DAEBase.jacobian computes jy + c*jyp with scipy, whose sparse addition
    # drops entries that happen to be 0 (e.g. Robertson at y0): the pattern
    # would change between calls. Here the union of the two fixed patterns is
    # built once and filled by index maps.
    _union: tuple[sp.csc_matrix, np.ndarray, np.ndarray] | None = None

    def _union_maps(self, jy: sp.csc_matrix, jyp: sp.csc_matrix) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
        n = self.n
        cy = jy.tocoo()
        cp = jyp.tocoo()
        keys_y = cy.col.astype(np.int64) * n + cy.row
        keys_p = cp.col.astype(np.int64) * n + cp.row
        keys = np.union1d(keys_y, keys_p)  # sorted: column-major, rows ascending
        rows, cols = keys % n, keys // n
        indptr = np.searchsorted(cols, np.arange(n + 1)).astype(np.int32)
        mat = sp.csc_matrix((np.zeros(len(keys)), rows.astype(np.int32), indptr), shape=(n, n))
        # maps from the CSC data order of jy / jyp into mat.data
        order_y = np.searchsorted(keys, (jy.indices.astype(np.int64) + n * np.repeat(np.arange(n), np.diff(jy.indptr))))
        order_p = np.searchsorted(keys, jyp.indices.astype(np.int64) + n * np.repeat(np.arange(n), np.diff(jyp.indptr)))
        return mat, order_y, order_p

    def iteration_pattern(self) -> sp.csc_matrix:
        """The fixed pattern of :meth:`jacobian` (CSC (n, n), values 1)."""
        m = self.jacobian(self.t0, self.y0, self.yp0, 1.0)
        m.data[:] = 1.0
        return m

    def jacobian(self, t: float, y: np.ndarray, yp: np.ndarray, c: float) -> sp.csc_matrix:
        """Iteration matrix dF/dy + c dF/dy' (CSC (n, n)); its pattern is the
        union of the two Jacobians' fixed patterns and never changes."""
        jy, jyp = self.jacobians(t, y, yp)
        if self._union is None:
            self._union = self._union_maps(jy, jyp)
        mat, oy, op = self._union
        data = np.zeros(mat.nnz)
        np.add.at(data, oy, jy.data)
        np.add.at(data, op, c * jyp.data)
        out = mat.copy()
        out.data[:] = data
        return out

    def ode_form(self) -> ODEForm | None:
        """An equivalent explicit ODE, or None when the problem has none."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n})"


def _matrix_code(n: int, rows: np.ndarray, cols: np.ndarray,
                 jyp: np.ndarray) -> Callable[[list[float], float], list[float]]:
    """A function (values of dF/dy on its pattern (rows, cols), c) -> the n * n entries of
    dF/dy + c dF/dy' column by column, written out (each entry jy + c jyp as numpy sums them; a
    pattern position given twice takes the last value, as an array assignment does)."""
    at = {(int(r), int(c)): k for k, (r, c) in enumerate(zip(rows.tolist(), cols.tolist()))}
    terms = []
    for j in range(n):
        for i in range(n):
            parts = ([f"v[{at[i, j]}]"] if (i, j) in at else []) + ([f"c * {float(jyp[i, j])!r}"] if jyp[i, j] else [])
            terms.append(" + ".join(parts) or "0.0")
    header = ("# Generated by bondflow_testset._base._matrix_code: a reference problem's iteration matrix\n"
              f"# dF/dy + c dF/dy' ({n} x {n}, column by column) from the values v of dF/dy on its pattern.\n"
              "# Do not edit: bondflow writes it again (a file named by a hash of its text).\n\n\n")
    source = f"def matrix(v, c):\n    return [{', '.join(terms)}]\n"
    return generated_module(f"reference_matrix_n{n}", source, header).matrix
