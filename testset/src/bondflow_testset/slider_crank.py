"""Flexible slider crank (Simeon), index 2, 24 variables.

Test Set for IVP Solvers (Mazzia & Magherini, release 2.4), problem "Slider
Crank" (file Ex_crank.f of the deTestSet package, revision crank.F 1.2,
subroutine RESMBS by B. Simeon). Source model: B. Simeon, Modelling a
flexible slider crank mechanism by a mixed system of DAEs and PDEs, Math.
Modelling of Systems 2, 1-18 (1996).

A rigid crank (angle phi1, driven at phi1 = omega t through a constraint)
drives an elastic connecting rod (angle phi2, discretised by 2 lateral modal
functions q1, q2 and 2 longitudinal nodes q3, q4 of a quadratic ansatz) and a
sliding block (x3). Variables (SI: rad, m, and their rates)::

    y = [p (3) = (phi1, phi2, x3),  q (4),
         v (3) = p',  qd (4) = q',
         w (7) = (p, q)'' ,  lambda (3)]

Equations (ITYP = 1 of RESMBS, the index-2 system)::

    F[0:7]   = (p, q)' - (v, qd)
    F[7:14]  = (v, qd)' - w
    F[14:21] = M(p, q) w - f(p, q, v, qd) + G(p, q)^T lambda
    F[21:24] = G(p, q) (v, qd) - (0, 0, omega)          (velocity-level constraints)

with the mass matrix M (7 x 7, symmetric), the forces f and the constraint
matrix G (3 x 7) exactly as RESMBS builds them (see the methods below; the
finite-element matrices MQ, KQ, BQ and vectors c1, c2, c12, c21 are those of
the file, with its constant PI = 3.1415927, which this module keeps so that
the reference holds to all its digits). Gravity is 0 and omega = 150 rad/s in
the test set. The position-level constraints (PLC of RESMBS)::

    L1 sin phi1 + (L2 + q4) sin phi2 = 0,
    x3 - L1 cos phi1 - (L2 + q4) cos phi2 = 0,    phi1 - omega t = 0

are not imposed; :meth:`SliderCrank.position_constraints` reports their drift.

Classes: p, q, v, qd DIFFERENTIAL; w and lambda INDEX2 (the test set's
nind = (14, 10, 0): w inherits the index of lambda through M w = f - G^T
lambda, so both are fixed only through the differentiated constraints and
should be left out of, or scaled in, the error test). Equations 0-13
DIFFERENTIAL, 14-20 ALGEBRAIC, 21-23 CONSTRAINT.

Options (RESMBS's IPAR): ``nonlinear_stiffness`` (IPAR(1) = 1) and ``damping``
(IPAR(2) = 1, the file's 0.5 per cent damping matrix); both off in the test
set's reference run.

Initial values: the test set's default set (ini = 1), consistent to the
printed digits (residual about 1e-6 of the force scale); ``initial = 2``
gives the test set's second set. ``yp0`` = (y[7:21], 0) as the test set sets it.
"""

from __future__ import annotations

import numpy as np

from bondflow.dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2

from ._base import ODEForm, Reference, ReferenceProblem, _math_for

#: The test set's value of pi in RESMBS (single-precision digits, kept on purpose).
PI_TESTSET = 3.1415927

#: Reference at t = 0.1 (test set: MEBDFI, rtol = atol = 1e-14): all 24 values.
CRANK_REFERENCE_FULL = np.array([
    0.1500000000000104e+02, -0.3311734988256260e+00, 0.1697373328427860e+00, 0.1893192899613509e-03,
    0.2375751249879174e-04, -0.5323896770569702e-05, -0.8363313279112129e-05, 0.1500000000000000e+03,
    0.6025346755138369e+02, -0.8753116326670527e+01, -0.3005541400289738e-01, -0.5500431812571696e-02,
    0.4974111734266989e-03, 0.1105560003626645e-02, 0.0, 0.6488737541276957e+04,
    0.2167938629509884e+04, 0.3391137060286523e+02, 0.1715134772216488e+00, -0.1422449408912512e+01,
    0.1003946428124810e+01, -0.6232935833287916e+02, -0.1637920993367306e+03, 0.2529857947066878e+02,
])

#: Reference used for scores: the seven positions (the Test Set for IVP Solvers, release 2.4).
CRANK_REFERENCE = Reference(
    t_end=0.1,
    y=CRANK_REFERENCE_FULL[:7].copy(),
    indices=np.arange(7),
    source="Test Set for IVP Solvers 2.4, crank (MEBDFI, tol 1e-14)",
)

_Y0_INI1 = np.array([
    0.0, 0.0, 0.450016933, 0.0, 0.0, 0.103339863e-4, 0.169327969e-4,
    0.150000000e3, -0.749957670e2, -0.268938672e-5, 0.444896105, 0.463434311e-2, -0.178591076e-5,
    -0.268938672e-5,
    0.0, -1.344541576008661e-3, -5.062194923138079e3, -6.833142732779555e-5, 1.449382650173157e-8,
    -4.268463211410861, 2.098334687947376e-1,
    -6.397251492537153e-08, 3.824589508329281e2, -4.376060460948886e-09,
])


def _y0_ini2() -> np.ndarray:
    y = np.zeros(24)
    y[[2, 7, 8, 16, 19, 20, 22]] = [0.45, 150.0, -75.0, -3.789473684210526e3, 1.924342105263158e2,
                                    1.273026315789474e3, 2.863023157894737e2]
    return y


class SliderCrank(ReferenceProblem):
    """Simeon's flexible slider crank, index 2, n = 24 (see the module doc).

    Parameters (keywords, SI): m1, m2, m3 [kg], l1, l2 [m], j1, j2 [kg m^2],
    ee [Pa], bb, hh [m] (rod cross-section), rho [kg/m^3], grav [m/s^2],
    omega [rad/s]; defaults of the test set (nue = 0.3 is listed there but
    unused). ``nonlinear_stiffness``, ``damping``: RESMBS's IPAR options.
    ``initial``: 1 or 2, the test set's two initial sets.
    """

    title = "Slider crank, flexible (Simeon; index 2)"

    def __init__(self, *, m1: float = 0.36, m2: float = 0.151104, m3: float = 0.075552, l1: float = 0.15,
                 l2: float = 0.30, j1: float = 0.002727, j2: float = 0.0045339259, ee: float = 0.20e12,
                 bb: float = 0.0080, hh: float = 0.0080, rho: float = 7870.0, grav: float = 0.0,
                 omega: float = 150.0, nonlinear_stiffness: bool = False, damping: bool = False,
                 initial: int = 1) -> None:
        self.m1, self.m2, self.m3, self.l1, self.l2 = m1, m2, m3, l1, l2
        self.j1, self.j2, self.ee, self.bb, self.hh = j1, j2, ee, bb, hh
        self.rho, self.grav, self.omega = rho, grav, omega
        self.nonlinear_stiffness, self.damping = bool(nonlinear_stiffness), bool(damping)
        self._fe_matrices()

        self.n = 24
        self.names = (["phi1", "phi2", "x3", "q1", "q2", "q3", "q4"]
                      + ["v_phi1", "v_phi2", "v_x3", "v_q1", "v_q2", "v_q3", "v_q4"]
                      + ["a_phi1", "a_phi2", "a_x3", "a_q1", "a_q2", "a_q3", "a_q4"]
                      + ["lambda1", "lambda2", "lambda3"])
        self.units = (["rad", "rad", "m", "m", "m", "m", "m"]
                      + ["rad/s", "rad/s", "m/s", "m/s", "m/s", "m/s", "m/s"]
                      + ["rad/s**2", "rad/s**2", "m/s**2", "m/s**2", "m/s**2", "m/s**2", "m/s**2"]
                      + ["N", "N", "N*m"])
        self.kinds = np.array([DIFFERENTIAL] * 14 + [INDEX2] * 10, dtype=np.int8)
        self.eq_kinds = np.array([DIFFERENTIAL] * 14 + [ALGEBRAIC] * 7 + [CONSTRAINT] * 3, dtype=np.int8)
        self.t0 = 0.0
        if initial == 1:
            self.y0 = _Y0_INI1.copy()
        elif initial == 2:
            self.y0 = _y0_ini2()
        else:
            raise ValueError(f"initial must be 1 or 2 (the test set's two initial sets), got {initial!r}")
        self.yp0 = np.r_[self.y0[7:21], np.zeros(10)]
        self.reference = CRANK_REFERENCE

        rows: list[int] = []
        cols: list[int] = []
        for i in range(14):  # F[0:14] = y'[i] - y[i + 7]
            rows.append(i)
            cols.append(i + 7)
        dyn_cols = [0, 1, 3, 4, 5, 6, 7, 8, 10, 11, 12, 13] + list(range(14, 24))
        for i in range(14, 21):
            rows += [i] * len(dyn_cols)
            cols += dyn_cols
        con_cols = [0, 1, 6] + list(range(7, 14))
        for i in range(21, 24):
            rows += [i] * len(con_cols)
            cols += con_cols
        self._set_patterns(rows, cols, np.diag(np.r_[np.ones(14), np.zeros(10)]))
        self._check()

    # -- finite-element data of RESMBS (NQ = 4, KU = 4, KV = 0) -----------------
    def _fe_matrices(self) -> None:
        pi = PI_TESTSET
        bb, hh, l2 = self.bb, self.hh, self.l2
        facm = self.rho * bb * hh * l2
        fack = self.ee * bb * hh / l2
        facb = bb * hh * l2
        MQ = np.zeros((4, 4))
        MQ[0, 0] = facm * 0.5
        MQ[1, 1] = facm * 0.5
        MQ[2, 2] = facm * 8.0
        MQ[2, 3] = MQ[3, 2] = facm * 1.0
        MQ[3, 3] = facm * 2.0
        KQ = np.zeros((4, 4))
        KQ[0, 0] = fack * pi ** 4 / 24.0 * (hh / l2) ** 2
        KQ[1, 1] = fack * pi ** 4 * 2.0 / 3.0 * (hh / l2) ** 2
        KQ[2, 2] = fack * 16.0 / 3.0
        KQ[2, 3] = KQ[3, 2] = -fack * 8.0 / 3.0
        KQ[3, 3] = fack * 7.0 / 3.0
        BQ = np.zeros((4, 4))
        BQ[0, 2] = -facb * 16.0 / pi ** 3
        BQ[0, 3] = facb * (8.0 / pi ** 3 - 1.0 / pi)
        BQ[1, 3] = facb * 0.5 / pi
        BQ[2, 0] = facb * 16.0 / pi ** 3
        BQ[3, 0] = -facb * (8.0 / pi ** 3 - 1.0 / pi)
        BQ[3, 1] = -facb * 0.5 / pi
        c1 = np.array([0.0, 0.0, facb * 2.0 / 3.0, facb / 6.0])
        c2 = np.array([facb * 2.0 / pi, 0.0, 0.0, 0.0])
        c12 = np.array([0.0, 0.0, l2 * facb / 3.0, l2 * facb / 6.0])
        c21 = np.array([l2 * facb / pi, -l2 * facb * 0.5 / pi, 0.0, 0.0])
        DQ = np.zeros((4, 4))
        if self.damping:  # the file's damping matrix (its comment says 0.5 per cent)
            DQ[0, 0] = 5.0
            DQ[1, 1] = 25.0
            DQ[2, 2] = 0.5 * 2.308375455264791e2
            DQ[2, 3] = -0.5 * 2.62688487992052e2
            DQ[3, 2] = -0.5 * 2.626884879920526e2
            DQ[3, 3] = 0.5 * 4.217421837156818e2
        self.MQ, self.KQ, self.BQ, self.DQ = MQ, KQ, BQ, DQ
        self.c1, self.c2, self.c12, self.c21 = c1, c2, c12, c21
        # nonlinear stiffness constants (RESMBS overwrites FACK, FACB with these)
        self._nl_fack = 0.5 * self.ee * bb * hh / l2 ** 2 * pi ** 2
        self._nl_facb = 80.0 / (pi ** 2 * 9.0)

    # -- the multibody terms ------------------------------------------------------
    def _nl(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nonlinear stiffness force (4,) (subtracted from f) and its q-Jacobian (4, 4)."""
        k, b = self._nl_fack, self._nl_facb
        q1, q2, q3, q4 = q
        s = -4.0 * q3 + 2.0 * q4
        nl = k * np.array([q1 * q4 - b * q2 * s, 4 * q2 * q4 - b * q1 * s, 4.0 * b * q1 * q2,
                           0.5 * q1 ** 2 + 2 * q2 ** 2 - 2 * b * q1 * q2])
        d = k * np.array([
            [q4, -b * s, 4 * b * q2, q1 - 2 * b * q2],
            [-b * s, 4 * q4, 4 * b * q1, 4 * q2 - 2 * b * q1],
            [4 * b * q2, 4 * b * q1, 0.0, 0.0],
            [q1 - 2 * b * q2, 4 * q2 - 2 * b * q1, 0.0, 0.0],
        ])
        return nl, d

    def mass_matrix(self, y: np.ndarray) -> np.ndarray:
        """M(p, q), dense (7, 7) symmetric [kg, kg m, kg m^2 by entry]."""
        rho, l1 = self.rho, self.l1
        p12 = y[0] - y[1]
        s, c = np.sin(p12), np.cos(p12)
        q = y[3:7]
        M = np.zeros((7, 7))
        M[0, 0] = self.j1 + self.m2 * l1 * l1
        M[0, 1] = 0.5 * l1 * self.l2 * self.m2 * c + rho * l1 * (s * (self.c2 @ q) + c * (self.c1 @ q))
        M[1, 1] = self.j2 + q @ self.MQ @ q + 2.0 * rho * (self.c12 @ q)
        M[2, 2] = self.m3
        M[0, 3:] = rho * l1 * (-s * self.c1 + c * self.c2)
        M[1, 3:] = rho * self.c21 + rho * (q @ self.BQ)
        M[3:, 3:] = self.MQ
        M[1, 0] = M[0, 1]
        M[3:, 0] = M[0, 3:]
        M[3:, 1] = M[1, 3:]
        return M

    def constraint_matrix(self, y: np.ndarray) -> np.ndarray:
        """G(p, q), dense (3, 7): the velocity constraints are G (v, qd) = (0, 0, omega)."""
        c1, s1 = np.cos(y[0]), np.sin(y[0])
        c2, s2 = np.cos(y[1]), np.sin(y[1])
        lq = self.l2 + y[6]
        G = np.zeros((3, 7))
        G[0, 0], G[0, 1], G[0, 6] = self.l1 * c1, lq * c2, s2
        G[1, 0], G[1, 1], G[1, 2], G[1, 6] = self.l1 * s1, lq * s2, 1.0, -c2
        G[2, 0] = 1.0
        return G

    def forces(self, y: np.ndarray) -> np.ndarray:
        """f(p, q, v, qd) (7,): gravity, Coriolis/centrifugal, elastic and damping terms."""
        rho, l1, l2, m2, g = self.rho, self.l1, self.l2, self.m2, self.grav
        p1, p2 = y[0], y[1]
        s, c = np.sin(p1 - p2), np.cos(p1 - p2)
        q, v1, v2, qd = y[3:7], y[7], y[8], y[10:14]
        c1q, c2q, c1qd, c2qd, c12qd = self.c1 @ q, self.c2 @ q, self.c1 @ qd, self.c2 @ qd, self.c12 @ qd
        mqq = self.MQ @ q
        f = np.zeros(7)
        f[0] = (-0.5 * l1 * g * (self.m1 + 2.0 * m2) * np.cos(p1) - 0.5 * l1 * l2 * m2 * v2 * v2 * s
                + rho * l1 * v2 * v2 * (-s * c1q + c * c2q) - 2.0 * rho * l1 * v2 * (c * c1qd + s * c2qd))
        f[1] = (-0.5 * l2 * g * m2 * np.cos(p2) + 0.5 * l1 * l2 * m2 * v1 * v1 * s
                + rho * l1 * v1 * v1 * (s * c1q - c * c2q) - 2.0 * rho * v2 * c12qd - 2.0 * v2 * (qd @ mqq)
                - rho * (qd @ self.BQ @ qd) - rho * g * (np.cos(p2) * c1q - np.sin(p2) * c2q))
        f[3:] = (v2 * v2 * mqq
                 + rho * (v2 * v2 * self.c12 + l1 * v1 * v1 * (c * self.c1 + s * self.c2) + 2.0 * v2 * (self.BQ @ qd))
                 - rho * g * (np.sin(p2) * self.c1 + np.cos(p2) * self.c2)
                 - self.KQ @ q - self.DQ @ qd)
        if self.nonlinear_stiffness:
            f[3:] -= self._nl(q)[0]
        return f

    def position_constraints(self, t: float, y: np.ndarray) -> np.ndarray:
        """The position-level constraints (3,) [m, m, rad]: their drift."""
        lq = self.l2 + y[6]
        return np.array([self.l1 * np.sin(y[0]) + lq * np.sin(y[1]),
                         y[2] - self.l1 * np.cos(y[0]) - lq * np.cos(y[1]),
                         y[0] - self.omega * t])

    # -- the DAE ----------------------------------------------------------------------
    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """F (24,) of the index-2 system (module doc)."""
        F = np.empty(24)
        F[:14] = yp[:14] - y[7:21]
        F[14:21] = self.mass_matrix(y) @ y[14:21] - self.forces(y) + self.constraint_matrix(y).T @ y[21:24]
        F[21:24] = self.constraint_matrix(y) @ y[7:14] - np.array([0.0, 0.0, self.omega])
        return F

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual as a list of 24 scalar expressions, generic in the
        number type (the same terms as :meth:`residual`, written with scalar
        loops so that CasADi SX symbols pass through)."""
        mth = _math_for(t, y, yp)
        rho, l1, l2, m2, g = self.rho, self.l1, self.l2, self.m2, self.grav
        MQ, KQ, BQ, DQ = self.MQ, self.KQ, self.BQ, self.DQ
        C1, C2, C12, C21 = self.c1, self.c2, self.c12, self.c21
        yl = [y[i] for i in range(24)]
        p1, p2 = yl[0], yl[1]
        q, qd, w, lam = yl[3:7], yl[10:14], yl[14:21], yl[21:24]
        v1, v2 = yl[7], yl[8]
        s, c = mth.sin(p1 - p2), mth.cos(p1 - p2)
        sp1, cp1, sp2, cp2 = mth.sin(p1), mth.cos(p1), mth.sin(p2), mth.cos(p2)
        R4 = range(4)

        def dot(a, b):  # noqa: ANN001, ANN202
            return sum(a[i] * b[i] for i in R4)

        def matvec(A, x):  # noqa: ANN001, ANN202 - A constant (4, 4)
            return [sum(A[i, j] * x[j] for j in R4 if A[i, j] != 0.0) for i in R4]

        c1q, c2q, c1qd, c2qd, c12qd, c12q = dot(C1, q), dot(C2, q), dot(C1, qd), dot(C2, qd), dot(C12, qd), dot(C12, q)
        mqq, bqd = matvec(MQ, q), matvec(BQ, qd)
        qtb = matvec(BQ.T, q)
        # mass matrix (symmetric), upper part
        M = [[0.0] * 7 for _ in range(7)]
        M[0][0] = self.j1 + m2 * l1 * l1
        M[0][1] = 0.5 * l1 * l2 * m2 * c + rho * l1 * (s * c2q + c * c1q)
        M[1][1] = self.j2 + dot(q, mqq) + 2.0 * rho * c12q
        M[2][2] = self.m3
        for i in R4:
            M[0][3 + i] = rho * l1 * (-s * C1[i] + c * C2[i])
            M[1][3 + i] = rho * C21[i] + rho * qtb[i]
            for j in R4:
                M[3 + j][3 + i] = MQ[j, i]
        for i in range(7):
            for j in range(i + 1, 7):
                if j >= 3 and i >= 3:
                    continue  # MQ block already full
                M[j][i] = M[i][j]
        lq = l2 + q[3]
        G = [[l1 * cp1, lq * cp2, 0.0, 0.0, 0.0, 0.0, sp2],
             [l1 * sp1, lq * sp2, 1.0, 0.0, 0.0, 0.0, -cp2],
             [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
        f = [0.0] * 7
        f[0] = (-0.5 * l1 * g * (self.m1 + 2.0 * m2) * cp1 - 0.5 * l1 * l2 * m2 * v2 * v2 * s
                + rho * l1 * v2 * v2 * (-s * c1q + c * c2q) - 2.0 * rho * l1 * v2 * (c * c1qd + s * c2qd))
        f[1] = (-0.5 * l2 * g * m2 * cp2 + 0.5 * l1 * l2 * m2 * v1 * v1 * s
                + rho * l1 * v1 * v1 * (s * c1q - c * c2q) - 2.0 * rho * v2 * c12qd - 2.0 * v2 * dot(qd, mqq)
                - rho * dot(qd, bqd) - rho * g * (cp2 * c1q - sp2 * c2q))
        kq, dqd = matvec(KQ, q), matvec(DQ, qd)
        for i in R4:
            f[3 + i] = (v2 * v2 * mqq[i]
                        + rho * (v2 * v2 * C12[i] + l1 * v1 * v1 * (c * C1[i] + s * C2[i]) + 2.0 * v2 * bqd[i])
                        - rho * g * (sp2 * C1[i] + cp2 * C2[i]) - kq[i] - dqd[i])
        if self.nonlinear_stiffness:
            k, b = self._nl_fack, self._nl_facb
            q1, q2, q3, q4 = q
            ss = -4.0 * q3 + 2.0 * q4
            nl = [q1 * q4 - b * q2 * ss, 4 * q2 * q4 - b * q1 * ss, 4.0 * b * q1 * q2,
                  0.5 * q1 * q1 + 2 * q2 * q2 - 2 * b * q1 * q2]
            for i in R4:
                f[3 + i] = f[3 + i] - k * nl[i]
        out = [yp[i] - yl[i + 7] for i in range(14)]
        for i in range(7):
            out.append(sum(M[i][j] * w[j] for j in range(7)) - f[i] + sum(G[k][i] * lam[k] for k in range(3)))
        vel = yl[7:14]
        for k in range(3):
            out.append(sum(G[k][j] * vel[j] for j in range(7)) - (self.omega if k == 2 else 0.0))
        return out

    def _dfdy(self, t: float, y: np.ndarray) -> np.ndarray:
        """dF/dy, dense (24, 24), derived by hand from the terms above."""
        rho, l1, l2, m2, g = self.rho, self.l1, self.l2, self.m2, self.grav
        p1, p2 = y[0], y[1]
        s, c = np.sin(p1 - p2), np.cos(p1 - p2)
        sp1, cp1, sp2, cp2 = np.sin(p1), np.cos(p1), np.sin(p2), np.cos(p2)
        q, v1, v2, qd = y[3:7], y[7], y[8], y[10:14]
        w, wq, lam = y[14:21], y[17:21], y[21:24]
        C1, C2, C12, MQ, KQ, BQ, DQ = self.c1, self.c2, self.c12, self.MQ, self.KQ, self.BQ, self.DQ
        c1q, c2q, c1qd, c2qd, c12qd = C1 @ q, C2 @ q, C1 @ qd, C2 @ qd, C12 @ qd
        c1w, c2w = C1 @ wq, C2 @ wq
        mqq, mqqd = MQ @ q, MQ @ qd
        lq = l2 + q[3]

        J = np.zeros((24, 24))
        J[np.arange(14), np.arange(7, 21)] = -1.0
        G = self.constraint_matrix(y)
        J[14:21, 14:21] = self.mass_matrix(y)
        J[14:21, 21:24] = G.T

        # derivatives w.r.t. p12 = phi1 - phi2 (d/dphi1 = +, d/dphi2 = -) and explicit ones
        # row 0 (equation 14)
        dA12_dp12 = -0.5 * l1 * l2 * m2 * s + rho * l1 * (c * c2q - s * c1q)
        dA12_dq = rho * l1 * (s * C2 + c * C1)
        dE1_dp12 = -c * c1w - s * c2w  # E1 = sum_i M[0, 3+i] w_i / (rho l1)
        df0_dp12 = (-0.5 * l1 * l2 * m2 * v2 * v2 * c + rho * l1 * v2 * v2 * (-c * c1q - s * c2q)
                    - 2.0 * rho * l1 * v2 * (-s * c1qd + c * c2qd))
        df0_dq = rho * l1 * v2 * v2 * (-s * C1 + c * C2)
        df0_dv2 = (-l1 * l2 * m2 * v2 * s + 2.0 * rho * l1 * v2 * (-s * c1q + c * c2q)
                   - 2.0 * rho * l1 * (c * c1qd + s * c2qd))
        df0_dqd = -2.0 * rho * l1 * v2 * (c * C1 + s * C2)
        a = dA12_dp12 * w[1] + rho * l1 * dE1_dp12 - df0_dp12
        J[14, 0] = a - 0.5 * l1 * g * (self.m1 + 2.0 * m2) * sp1 - l1 * sp1 * lam[0] + l1 * cp1 * lam[1]
        J[14, 1] = -a
        J[14, 3:7] = dA12_dq * w[1] - df0_dq
        J[14, 8] = -df0_dv2
        J[14, 10:14] = -df0_dqd

        # row 1 (equation 15)
        df1_dp12 = 0.5 * l1 * l2 * m2 * v1 * v1 * c + rho * l1 * v1 * v1 * (c * c1q + s * c2q)
        df1_dp2 = 0.5 * l2 * g * m2 * sp2 + rho * g * (sp2 * c1q + cp2 * c2q)
        df1_dq = rho * l1 * v1 * v1 * (s * C1 - c * C2) - 2.0 * v2 * mqqd - rho * g * (cp2 * C1 - sp2 * C2)
        df1_dv1 = l1 * l2 * m2 * v1 * s + 2.0 * rho * l1 * v1 * (s * c1q - c * c2q)
        df1_dv2 = -2.0 * rho * c12qd - 2.0 * (qd @ mqq)
        df1_dqd = -2.0 * rho * v2 * C12 - 2.0 * v2 * mqq - rho * ((BQ + BQ.T) @ qd)
        b = dA12_dp12 * w[0] - df1_dp12
        J[15, 0] = b
        J[15, 1] = -b - df1_dp2 - lq * sp2 * lam[0] + lq * cp2 * lam[1]
        J[15, 3:7] = dA12_dq * w[0] + (2.0 * mqq + 2.0 * rho * C12) * w[1] + rho * (BQ @ wq) - df1_dq
        J[15, 6] += cp2 * lam[0] + sp2 * lam[1]
        J[15, 7] = -df1_dv1
        J[15, 8] = -df1_dv2
        J[15, 10:14] = -df1_dqd

        # row 2 (equation 16): m3 w3 + lambda2 -- constant, already in the blocks above
        # rows 3..6 (equations 17..20)
        dM0_dp12 = rho * l1 * (-c * C1 - s * C2)  # d M[0, 3+i] / d p12
        dfq_dp12 = rho * l1 * v1 * v1 * (-s * C1 + c * C2)
        dfq_dp2 = -rho * g * (cp2 * C1 - sp2 * C2)
        dfq_dq = v2 * v2 * MQ - KQ
        if self.nonlinear_stiffness:
            dfq_dq = dfq_dq - self._nl(q)[1]
        dfq_dv1 = 2.0 * rho * l1 * v1 * (c * C1 + s * C2)
        dfq_dv2 = 2.0 * v2 * mqq + 2.0 * rho * v2 * C12 + 2.0 * rho * (BQ @ qd)
        dfq_dqd = 2.0 * rho * v2 * BQ - DQ
        e = dM0_dp12 * w[0] - dfq_dp12
        J[17:21, 0] = e
        J[17:21, 1] = -e - dfq_dp2
        J[20, 1] += cp2 * lam[0] + sp2 * lam[1]
        J[17:21, 3:7] = rho * BQ.T * w[1] - dfq_dq
        J[17:21, 7] = -dfq_dv1
        J[17:21, 8] = -dfq_dv2
        J[17:21, 10:14] = -dfq_dqd

        # constraint rows 21..23: G (v, qd) - (0, 0, omega)
        J[21:24, 7:14] = G
        J[21, 0] = -l1 * sp1 * v1
        J[22, 0] = l1 * cp1 * v1
        J[21, 1] = -lq * sp2 * v2 + cp2 * qd[3]
        J[22, 1] = lq * cp2 * v2 + sp2 * qd[3]
        J[21, 6] = cp2 * v2
        J[22, 6] = sp2 * v2
        return J

    # -- an ODE form (acceleration level) ------------------------------------------------
    def accelerations(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(w, lambda) from the acceleration-level system (RESMBS ITYP = 3)::

            [M  G^T] [w     ]   [f                          ]
            [G  0  ] [lambda] = [-(dG/dt) (v, qd)           ]

        with (dG/dt)(v, qd) the velocity terms of RESMBS's ALC."""
        M, G, f = self.mass_matrix(y), self.constraint_matrix(y), self.forces(y)
        p1, p2, q4 = y[0], y[1], y[6]
        v1, v2, qd4 = y[7], y[8], y[13]
        gam = -np.array([
            -self.l1 * np.sin(p1) * v1 * v1 - (self.l2 + q4) * np.sin(p2) * v2 * v2 + 2.0 * v2 * np.cos(p2) * qd4,
            self.l1 * np.cos(p1) * v1 * v1 + (self.l2 + q4) * np.cos(p2) * v2 * v2 + 2.0 * v2 * np.sin(p2) * qd4,
            0.0,
        ])
        K = np.zeros((10, 10))
        K[:7, :7], K[:7, 7:], K[7:, :7] = M, G.T, G
        sol = np.linalg.solve(K, np.r_[f, gam])
        return sol[:7], sol[7:]

    def ode_form(self) -> ODEForm:
        """The ODE in z = (p, q, v, qd) (14,) with accelerations from
        :meth:`accelerations` (index reduced to 0 by differentiating the
        velocity constraints once; the constraints then drift)."""

        def fun(t: float, z: np.ndarray) -> np.ndarray:
            y = np.r_[z, np.zeros(10)]
            w, _ = self.accelerations(t, y)
            return np.r_[z[7:14], w]

        def to_y(t: float, z: np.ndarray) -> np.ndarray:
            y = np.r_[z, np.zeros(10)]
            w, lam = self.accelerations(t, y)
            return np.r_[z, w, lam]

        return ODEForm(fun, None, self.y0[:14].copy(), to_y, note="acceleration-level ODE (index 0)")
