"""Transistor amplifier (index 1, 8 variables).

Test Set for IVP Solvers (Mazzia & Magherini, release 2.4), problem
"Transistor Amplifier" (file Ex_transistor.f of the deTestSet package,
revision transamp.F 1.3; originally Rentrop, Roche & Steinebach 1989 and
Hairer, Lubich & Roche 1989). Node voltages U1..U8 [V], t in [0, 0.2] s::

    M U' = f(t, U),     F(t, U, U') = M U' - f(t, U)

with the test set's mass matrix (C_k in F)::

    M = [[-C1,  C1,   0,   0,   0,   0,   0,   0],
         [ C1, -C1,   0,   0,   0,   0,   0,   0],
         [  0,   0, -C2,   0,   0,   0,   0,   0],
         [  0,   0,   0, -C3,  C3,   0,   0,   0],
         [  0,   0,   0,  C3, -C3,   0,   0,   0],
         [  0,   0,   0,   0,   0, -C4,   0,   0],
         [  0,   0,   0,   0,   0,   0, -C5,  C5],
         [  0,   0,   0,   0,   0,   0,  C5, -C5]]

and, with U_e(t) = 0.1 sin(200 pi t) [V] and the transistor currents
g(a) = beta (exp(a / U_F) - 1) [A]::

    f1 = (U1 - U_e)/R0
    f2 = U2/R1 + (U2 - U_b)/R2 + (1 - alpha) g(U2 - U3)
    f3 = U3/R3 - g(U2 - U3)
    f4 = (U4 - U_b)/R4 + alpha g(U2 - U3)
    f5 = U5/R5 + (U5 - U_b)/R6 + (1 - alpha) g(U5 - U6)
    f6 = U6/R7 - g(U5 - U6)
    f7 = (U7 - U_b)/R8 + alpha g(U5 - U6)
    f8 = U8/R9

Constants: U_b = 6 V, U_F = 0.026 V, alpha = 0.99, beta = 1e-6 A,
R0 = 1000 Ohm, R1..R9 = 9000 Ohm, C_k = k * 1e-6 F.

M has rank 5: rows 1+2, 4+5 and 7+8 are the three algebraic equations
f1 + f2 = 0, f4 + f5 = 0, f7 + f8 = 0. The test set numbers each of the 8
equations as written (all contain some U'), so ``eq_kinds`` marks them all
DIFFERENTIAL; by the variables, U3, U6 (capacitor to ground) and the
differences U1 - U2, U4 - U5, U7 - U8 are the 5 differential quantities and
the test set classes all 8 variables as index 1 (nind = (8, 0, 0)). Here
``kinds`` marks every U DIFFERENTIAL (each one's derivative appears).

Initial values (test set): U(0) = (0, Ub/(R2/R1+1), Ub/(R2/R1+1), Ub,
Ub/(R6/R5+1), Ub/(R6/R5+1), Ub, 0), consistent. ``yp0`` is computed
(:meth:`Transistor.consistent_yp`) from M U' = f together with the time
derivatives of the three algebraic equations, so it also satisfies the hidden
constraints. The test set prints U'(0) = (51.338775, 51.338775, -U2/(C2 R3),
-24.9757667, -24.9757667, -U5/(C4 R7), -10.00564453, -10.00564453); those
give F = 0 as well (F only sees U1' - U2', U4' - U5', U7' - U8'), but their
common values of U1' = U2' etc. differ from the consistent ones
(51.3392765, -24.9703285, -10.0002764) by 1e-5 to 5e-4 relative.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from bondflow.dae import DIFFERENTIAL

from ._base import FLOAT_MATH, ODEForm, Reference, ReferenceProblem, _math_for

# pi as the test set's Fortran parameter (3.1415926535897931086244d0 is pi in double).
PI = np.pi

#: Reference at t = 0.2 (test set: PSIDE on a Cray C90, rtol = atol = 1e-14).
TRANSISTOR_REFERENCE = Reference(
    t_end=0.2,
    y=np.array([
        -0.005562145012262709, 3.006522471903042, 2.849958788608128, 2.926422536206241,
        2.704617865010554, 2.761837778393145, 4.770927631616772, 1.236995868091548,
    ]),
    indices=np.arange(8),
    source="Test Set for IVP Solvers 2.4, transamp (PSIDE, tol 1e-14)",
    rtol=1e-6, atol=1e-6,
)

#: U'(0) as printed by the test set (R interface ex_transistor.R), for comparison.
TESTSET_YP0_PRINTED = np.array([51.338775, 51.338775, np.nan, -24.9757667, -24.9757667, np.nan,
                                -10.00564453, -10.00564453])


class Transistor(ReferenceProblem):
    """Transistor amplifier, n = 8 node voltages U1..U8 [V].

    Parameters (keywords, SI): ub, uf, alpha, beta, r (R0..R9, shape (10,)),
    c (C1..C5, shape (5,)); defaults from the test set. Reference at 0.2 s.
    """

    title = "Transistor amplifier (index 1)"

    def __init__(self, ub: float = 6.0, uf: float = 0.026, alpha: float = 0.99, beta: float = 1e-6,
                 r: np.ndarray | None = None, c: np.ndarray | None = None) -> None:
        self.ub, self.uf, self.alpha, self.beta = float(ub), float(uf), float(alpha), float(beta)
        self.r = np.array([1000.0] + [9000.0] * 9) if r is None else np.asarray(r, dtype=float)
        self.c = np.arange(1, 6) * 1e-6 if c is None else np.asarray(c, dtype=float)
        if self.r.shape != (10,) or self.c.shape != (5,):
            raise ValueError(f"r must have shape (10,) and c shape (5,), got {self.r.shape} and {self.c.shape}")
        self._r, self._c = self.r.tolist(), self.c.tolist()  # (floats: numpy scalars cost ~5x in arithmetic)
        self.n = 8
        self.names = [f"U{i}" for i in range(1, 9)]
        self.units = ["V"] * 8
        self.kinds = np.full(8, DIFFERENTIAL, dtype=np.int8)
        self.eq_kinds = np.full(8, DIFFERENTIAL, dtype=np.int8)
        self.t0 = 0.0
        r1, r2, r5, r6 = self.r[1], self.r[2], self.r[5], self.r[6]
        u2 = self.ub / (r2 / r1 + 1.0)
        u5 = self.ub / (r6 / r5 + 1.0)
        self.y0 = np.array([0.0, u2, u2, self.ub, u5, u5, self.ub, 0.0])
        self.reference = TRANSISTOR_REFERENCE

        # M from its product, column by column (U' = e_j): one statement of the capacitances
        self.mass = sp.csc_matrix(np.array([self._mass_times_minus(e.tolist(), [0.0] * 8) for e in np.eye(8)]).T)
        # dF/dy = -df/dy: pattern (row, col) in the order used by _dfdy_values
        self._jy_rows = [0, 1, 1, 2, 2, 3, 3, 3, 4, 4, 5, 5, 6, 6, 6, 7]
        self._jy_cols = [0, 1, 2, 1, 2, 1, 2, 3, 4, 5, 4, 5, 4, 5, 6, 7]
        self._set_patterns(self._jy_rows, self._jy_cols, self.mass.toarray())
        self.yp0 = self.consistent_yp(0.0, self.y0)
        self._check()

    # -- the model -----------------------------------------------------------
    def f(self, t: float, y: np.ndarray) -> np.ndarray:
        """Right-hand side f(t, U) (8,) [A] of M U' = f."""
        return np.array(self._currents(float(t), np.asarray(y, dtype=float).tolist(), FLOAT_MATH))

    def _dfdy_values(self, y: np.ndarray) -> np.ndarray:
        r, uf, a, b = self._r, self.uf, self.alpha, self.beta
        y = np.asarray(y, dtype=float).tolist()
        g1p = b * float(np.exp((y[1] - y[2]) / uf)) / uf
        g2p = b * float(np.exp((y[4] - y[5]) / uf)) / uf
        return np.array([
            1.0 / r[0],
            1.0 / r[1] + 1.0 / r[2] + (1.0 - a) * g1p, -(1.0 - a) * g1p,
            -g1p, 1.0 / r[3] + g1p,
            a * g1p, -a * g1p, 1.0 / r[4],
            1.0 / r[5] + 1.0 / r[6] + (1.0 - a) * g2p, -(1.0 - a) * g2p,
            -g2p, 1.0 / r[7] + g2p,
            a * g2p, -a * g2p, 1.0 / r[8],
            1.0 / r[9],
        ])

    def dfdy(self, t: float, y: np.ndarray) -> sp.csc_matrix:
        """df/dy, CSC (8, 8) [A/V], fixed pattern."""
        return self._jy.fill(self._dfdy_values(y))

    def _dfdy_floats(self, t: float, y: list[float]) -> list[float]:
        """dF/dy = -df/dy on its pattern."""
        return (-self._dfdy_values(y)).tolist()

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual M U' - f(t, U) as a list of 8 expressions, generic in the number type."""
        return self._mass_times_minus(yp, self._currents(t, y, _math_for(t, y, yp)))

    def residual_floats(self, t: float, y: list[float], yp: list[float]) -> list[float]:
        """F = M U' - f(t, U) (8 floats) [A] on Python floats (a fast path: bondflow.dae.FastPaths)."""
        return self._mass_times_minus(yp, self._currents(t, y, FLOAT_MATH))

    def _mass_times_minus(self, v, i):  # noqa: ANN001, ANN202 - generic
        """M v - i (8 expressions), M v written out in the order of a CSC product (the same bits)."""
        c1, c2, c3, c4, c5 = self._c
        return [-c1 * v[0] + c1 * v[1] - i[0], c1 * v[0] - c1 * v[1] - i[1], -c2 * v[2] - i[2],
                -c3 * v[3] + c3 * v[4] - i[3], c3 * v[3] - c3 * v[4] - i[4], -c4 * v[5] - i[5],
                -c5 * v[6] + c5 * v[7] - i[6], c5 * v[6] - c5 * v[7] - i[7]]

    def _currents(self, t, y, mth):  # noqa: ANN001, ANN202 - generic
        """f(t, U) (8 expressions) [A], with the math functions ``mth`` of the number type."""
        r, ub, uf, a, b = self._r, self.ub, self.uf, self.alpha, self.beta
        g1 = b * (mth.exp((y[1] - y[2]) / uf) - 1.0)
        g2 = b * (mth.exp((y[4] - y[5]) / uf) - 1.0)
        ue = 0.1 * mth.sin(200.0 * PI * t)  # the input voltage U_e(t) [V]
        return [
            (y[0] - ue) / r[0],
            y[1] / r[1] + (y[1] - ub) / r[2] + (1.0 - a) * g1,
            y[2] / r[3] - g1,
            (y[3] - ub) / r[4] + a * g1,
            y[4] / r[5] + (y[4] - ub) / r[6] + (1.0 - a) * g2,
            y[5] / r[7] - g2,
            (y[6] - ub) / r[8] + a * g2,
            y[7] / r[9],
        ]

    # -- consistent derivatives and the underlying ODE -------------------------
    _ALG_PAIRS = ((0, 1), (3, 4), (6, 7))  # rows whose sum has no U'
    _DIFF_ROWS = (0, 2, 3, 5, 6)

    def consistent_yp(self, t: float, y: np.ndarray) -> np.ndarray:
        """U' (8,) [V/s] consistent with U at t: solves the 5 independent rows
        of M U' = f with the time derivatives of the 3 algebraic equations
        f_i + f_j = 0 (i, j the row pairs), i.e. (df_i + df_j)/dU U' = -d(f_i + f_j)/dt.
        Assumes U itself satisfies the algebraic equations."""
        fv = self.f(t, y)
        if not hasattr(self, "_cyp_A"):
            self._cyp_A = np.zeros((8, 8))
            self._cyp_A[:5] = self.mass.toarray()[list(self._DIFF_ROWS)]
            self._cyp_rows = np.asarray(self._jy_rows)
            self._cyp_cols = np.asarray(self._jy_cols)
        J = np.zeros((8, 8))
        J[self._cyp_rows, self._cyp_cols] = self._dfdy_values(y)
        A = self._cyp_A.copy()
        rhs = np.empty(8)
        rhs[:5] = fv[list(self._DIFF_ROWS)]
        dfdt0 = -0.1 * 200.0 * PI * np.cos(200.0 * PI * t) / self.r[0]  # only f1 depends on t
        for k, (i, j) in enumerate(self._ALG_PAIRS):
            A[5 + k] = J[i] + J[j]
            rhs[5 + k] = -(dfdt0 if i == 0 else 0.0)
        return np.linalg.solve(A, rhs)

    def ode_form(self) -> ODEForm:
        """The underlying ODE U' = consistent_yp(t, U) (index reduction by one
        differentiation of the three algebraic equations). The algebraic
        equations then hold only up to the integration error (they drift);
        use a tight tolerance."""

        def fun(t: float, z: np.ndarray) -> np.ndarray:
            return self.consistent_yp(t, z)

        return ODEForm(fun, None, self.y0.copy(), lambda t, z: np.asarray(z).copy(),
                       note="underlying ODE (algebraic equations differentiated once)")
