"""Car axis (Test Set for IVP Solvers), in an index-2 form.

Test Set for IVP Solvers (Mazzia & Magherini, release 2.4), problem "Car
Axis" (file Ex_car.f of the deTestSet package, revision caraxis.F 1.2;
originally Schiehlen; Hairer & Wanner, Solving ODEs II). A car axle of
length L joins the left wheel (xl, yl) and the right wheel (xr, yr), each
carried by a spring of rest length L0; the right spring's foot (xb, yb)
moves over a bump, yb = r sin(w t), xb = sqrt(L^2 - yb^2). With
x = (xl, yl, xr, yr) [m], u = x' [m/s], k = M eps^2 / 2 [kg] and the
multipliers lambda = (lambda1, lambda2) the test set's index-3 system is::

    x' = u
    k u' = f_e(t, x) - k g (0, 1, 0, 1) + G(t, x)^T lambda
    0 = g(t, x) = (xb xl + yb yl,  (xl - xr)^2 + (yl - yr)^2 - L^2)

with the spring forces f_e = ((L0 - Ll) xl/Ll, (L0 - Ll) yl/Ll,
(L0 - Lr)(xr - xb)/Lr, (L0 - Lr)(yr - yb)/Lr), Ll = |(xl, yl)|,
Lr = |(xr - xb, yr - yb)|, and G = dg/dx. Constants: eps = 1e-2, M = 10,
L = 1, L0 = 0.5, r = 0.1, w = 10, g = 1; t in [0, 3].

Our solver takes index <= 2, so this module offers two index-2 forms:

- ``formulation="ggl"`` (default; 12 variables): the stabilised index-2 form of
  Gear, Gupta & Leimkuhler (1985) with extra multipliers mu (2)::

      x' = u + G^T mu,  k u' = f_e - k g e_y + G^T lambda,
      0 = g(t, x),      0 = G u + dg/dt

  Both position and velocity constraints hold (no drift); mu = 0 on the exact
  solution. Variables x, u DIFFERENTIAL; lambda, mu INDEX2. Equations 0-7
  DIFFERENTIAL; g (8, 9) and G u + g_t (10, 11) CONSTRAINT.
- ``formulation="velocity"`` (10 variables, as the test set numbers them): the
  position constraints replaced by the velocity constraints G u + g_t = 0.
  The positions then drift from g = 0 by the integration error.

In both, the first 10 variables are the test set's (x, u, lambda), so the
test set's reference at t = 3 applies to them directly.

Initial values (test set): x = (0, L0, L, L0), u = (-L0/L, 0, -L0/L, 0),
lambda = 0 (and mu = 0). They are consistent: g = 0 and G u + g_t = 0 at
t = 0, and :meth:`CarAxis.accelerations` gives lambda(0) = 0 and
u'(0) = (0, -g, 0, -g) (the springs are at rest length), which ``yp0`` holds.
"""

from __future__ import annotations

import numpy as np

from bondflow.dae import CONSTRAINT, DIFFERENTIAL, INDEX2

from ._base import ODEForm, Reference, ReferenceProblem, _math_for

#: Reference at t = 3 (the Test Set for IVP Solvers, release 2.4), order xl, yl, xr, yr, u (4), lambda (2).
CAR_REFERENCE_VALUES = np.array([
    0.0493455784275402809, 0.496989460230171154, 1.04174252488542152, 0.373911027265361257,
    -0.0770583684040972358, 0.00744686658723778553, 0.0175568157537232222, 0.770341043779251976,
    -0.00473688659084893325, -0.00110468033125734369,
])

# the 4 x 4 pattern of d(G^T z)/dx for the lambda2/mu2 term: 2 z2 * _D2
_D2 = np.array([[1.0, 0, -1, 0], [0, 1, 0, -1], [-1, 0, 1, 0], [0, -1, 0, 1]])


class CarAxis(ReferenceProblem):
    """Car axis in an index-2 form (module doc): n = 12 (``"ggl"``) or 10 (``"velocity"``).

    Parameters (keywords): eps, M [kg], L, L0, r [m], w [rad/s], g [m/s^2]
    (the test set's scaled units); defaults of the test set.
    """

    title = "Car axis (index 2: GGL or velocity-level form)"

    def __init__(self, formulation: str = "ggl", *, eps: float = 1e-2, M: float = 10.0, L: float = 1.0,
                 L0: float = 0.5, r: float = 0.1, w: float = 10.0, g: float = 1.0) -> None:
        if formulation not in ("ggl", "velocity"):
            raise ValueError(f"formulation must be 'ggl' or 'velocity', got {formulation!r}")
        self.formulation = formulation
        self.ggl = formulation == "ggl"
        self.eps, self.M, self.L, self.L0, self.r, self.w, self.g = eps, M, L, L0, r, w, g
        self.k = M * eps * eps / 2.0
        n = 12 if self.ggl else 10
        self.n = n
        self.names = ["xl", "yl", "xr", "yr", "ul", "vl", "ur", "vr", "lambda1", "lambda2"]
        self.units = ["m"] * 4 + ["m/s"] * 4 + ["N/m", "N/m**2"]
        if self.ggl:
            self.names += ["mu1", "mu2"]
            self.units += ["1/s", "1/(m*s)"]
        self.kinds = np.array([DIFFERENTIAL] * 8 + [INDEX2] * (n - 8), dtype=np.int8)
        self.eq_kinds = np.array([DIFFERENTIAL] * 8 + [CONSTRAINT] * (n - 8), dtype=np.int8)
        self.t0 = 0.0
        x0 = np.array([0.0, L0, L, L0])
        u0 = np.array([-L0 / L, 0.0, -L0 / L, 0.0])
        y = np.zeros(n)
        y[:4], y[4:8] = x0, u0
        up, lam = self.accelerations(0.0, y)
        y[8:10] = lam
        self.y0 = y
        self.yp0 = np.zeros(n)
        self.yp0[:4], self.yp0[4:8] = u0, up
        self.reference = Reference(
            t_end=3.0, y=CAR_REFERENCE_VALUES.copy(), indices=np.arange(10),
            source="Test Set for IVP Solvers 2.4, caraxis")

        rows: list[int] = []
        cols: list[int] = []

        def block(r0: int, c0: int, nr: int, nc: int) -> None:
            for i in range(nr):
                for j in range(nc):
                    rows.append(r0 + i)
                    cols.append(c0 + j)

        for i in range(4):  # x' - u (- G^T mu)
            rows.append(i)
            cols.append(4 + i)
        if self.ggl:
            block(0, 0, 4, 4)      # d(G^T mu)/dx
            block(0, 10, 4, 2)     # G^T
        block(4, 0, 4, 4)          # spring forces and d(G^T lambda)/dx
        block(4, 8, 4, 2)          # G^T
        if self.ggl:
            block(8, 0, 2, 4)      # G
            block(10, 0, 2, 8)     # d(G u + g_t)/d(x, u)
        else:
            block(8, 0, 2, 8)
        self._set_patterns(rows, cols, np.diag(np.r_[np.ones(4), np.full(4, self.k), np.zeros(n - 8)]))
        self._check()

    # -- the model ------------------------------------------------------------
    def bump(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(xb, yb, xb', yb', xb'', yb'') of the right spring's foot at t."""
        r, w, L = self.r, self.w, self.L
        yb, ybd, ybdd = r * np.sin(w * t), r * w * np.cos(w * t), -r * w * w * np.sin(w * t)
        xb = np.sqrt(L * L - yb * yb)
        xbd = -yb * ybd / xb
        xbdd = -(ybd * ybd + yb * ybdd) / xb - (yb * ybd) ** 2 / xb ** 3
        return xb, yb, xbd, ybd, xbdd, ybdd

    def constraints(self, t: float, x: np.ndarray) -> np.ndarray:
        """g(t, x) (2,): position constraints [m^2]."""
        xb, yb = self.bump(t)[:2]
        return np.array([xb * x[0] + yb * x[1], (x[0] - x[2]) ** 2 + (x[1] - x[3]) ** 2 - self.L ** 2])

    def constraint_matrix(self, t: float, x: np.ndarray) -> np.ndarray:
        """G = dg/dx, dense (2, 4)."""
        xb, yb = self.bump(t)[:2]
        dx, dy = x[0] - x[2], x[1] - x[3]
        return np.array([[xb, yb, 0.0, 0.0], [2 * dx, 2 * dy, -2 * dx, -2 * dy]])

    def _springs(self, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Spring forces f_e (4,) and df_e/dx (4, 4)."""
        xb, yb = self.bump(t)[:2]
        L0 = self.L0
        f = np.zeros(4)
        J = np.zeros((4, 4))
        for sl, d in ((slice(0, 2), np.array([x[0], x[1]])), (slice(2, 4), np.array([x[2] - xb, x[3] - yb]))):
            ln = np.sqrt(d @ d)
            f[sl] = (L0 / ln - 1.0) * d
            J[sl, sl] = (L0 / ln - 1.0) * np.eye(2) - L0 * np.outer(d, d) / ln ** 3
        return f, J

    def _vel_constraint(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h = G u + g_t (2,), dh/dx (2, 4), dh/dt (2,)."""
        xb, yb, xbd, ybd, xbdd, ybdd = self.bump(t)
        G = self.constraint_matrix(t, x)
        h = G @ u + np.array([xbd * x[0] + ybd * x[1], 0.0])
        du = u[:2] - u[2:]
        hx = np.array([[xbd, ybd, 0.0, 0.0], [2 * du[0], 2 * du[1], -2 * du[0], -2 * du[1]]])
        ht = np.array([xbd * u[0] + ybd * u[1] + xbdd * x[0] + ybdd * x[1], 0.0])
        return h, hx, ht

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual as a list of n expressions, generic in the number type."""
        mth = _math_for(t, y, yp)
        r, w, L, L0, k, g = self.r, self.w, self.L, self.L0, self.k, self.g
        yb = r * mth.sin(w * t)
        xb = mth.sqrt(L * L - yb * yb)
        ybd = r * w * mth.cos(w * t)
        xbd = -yb * ybd / xb
        xl, yl, xr, yr, ul, vl, ur, vr, l1, l2 = (y[i] for i in range(10))
        Ll = mth.sqrt(xl * xl + yl * yl)
        Lr = mth.sqrt((xr - xb) ** 2 + (yr - yb) ** 2)
        dx, dy = xl - xr, yl - yr
        gt = [[xb, yb, 0.0, 0.0], [2 * dx, 2 * dy, -2 * dx, -2 * dy]]  # G, rows
        out = []
        u = [ul, vl, ur, vr]
        for i in range(4):
            e = yp[i] - u[i]
            if self.ggl:
                e = e - (gt[0][i] * y[10] + gt[1][i] * y[11])
            out.append(e)
        fe = [(L0 - Ll) * xl / Ll, (L0 - Ll) * yl / Ll, (L0 - Lr) * (xr - xb) / Lr, (L0 - Lr) * (yr - yb) / Lr]
        for i in range(4):
            grav = k * g if i in (1, 3) else 0.0
            out.append(k * yp[4 + i] - fe[i] - (gt[0][i] * l1 + gt[1][i] * l2) + grav)
        h = [xb * ul + yb * vl + xbd * xl + ybd * yl, 2 * dx * (ul - ur) + 2 * dy * (vl - vr)]
        if self.ggl:
            out += [xb * xl + yb * yl, dx * dx + dy * dy - L * L]
        out += h
        return out

    # (a fast path, bondflow.dae.FastPaths; the residual is this on floats: the same terms as numpy operations
    # on arrays of 2 and 4 cost several times as much)
    residual_floats = casadi_residual

    def _dfdy(self, t: float, y: np.ndarray) -> np.ndarray:
        x, u, lam = y[:4], y[4:8], y[8:10]
        n = self.n
        J = np.zeros((n, n))
        G = self.constraint_matrix(t, x)
        _, fJ = self._springs(t, x)
        _, hx, _ = self._vel_constraint(t, x, u)
        J[np.arange(4), np.arange(4, 8)] = -1.0
        J[4:8, 0:4] = -fJ - 2.0 * lam[1] * _D2
        J[4:8, 8:10] = -G.T
        if self.ggl:
            mu = y[10:12]
            J[0:4, 0:4] = -2.0 * mu[1] * _D2
            J[0:4, 10:12] = -G.T
            J[8:10, 0:4] = G
            J[10:12, 0:4] = hx
            J[10:12, 4:8] = G
        else:
            J[8:10, 0:4] = hx
            J[8:10, 4:8] = G
        return J

    def position_drift(self, t: float, y: np.ndarray) -> float:
        """max |g(t, x)| [m^2]: zero for the GGL form up to the Newton tolerance."""
        return float(np.max(np.abs(self.constraints(t, y[:4]))))

    # -- acceleration level and an ODE form --------------------------------------
    def accelerations(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u', lambda) from k u' = f_e - k g e_y + G^T lambda and the twice
        differentiated constraints G u' = -(dh/dx u + dh/dt)."""
        x, u = y[:4], y[4:8]
        G = self.constraint_matrix(t, x)
        fe, _ = self._springs(t, x)
        _, hx, ht = self._vel_constraint(t, x, u)
        K = np.zeros((6, 6))
        K[:4, :4] = self.k * np.eye(4)
        K[:4, 4:] = -G.T
        K[4:, :4] = G
        rhs = np.r_[fe - self.k * self.g * np.array([0.0, 1.0, 0.0, 1.0]), -(hx @ u + ht)]
        sol = np.linalg.solve(K, rhs)
        return sol[:4], sol[4:]

    def ode_form(self) -> ODEForm:
        """The index-0 ODE in (x, u) (8,) with u' from :meth:`accelerations`
        (the constraints drift by the integration error)."""

        def fun(t: float, z: np.ndarray) -> np.ndarray:
            return np.r_[z[4:8], self.accelerations(t, z)[0]]

        def to_y(t: float, z: np.ndarray) -> np.ndarray:
            y = np.zeros(self.n)
            y[:8] = z
            y[8:10] = self.accelerations(t, z)[1]
            return y

        return ODEForm(fun, None, self.y0[:8].copy(), to_y, note="acceleration-level ODE (index 0)")
