"""Planar pendulum, index 2 (velocity-level constraint).

A point mass m on a massless rod of length L, gravity g along -y, released at
rest from the horizontal (x, y) = (L, 0); t in [0, 10] s (Hairer & Wanner II, VII.1).
States x, y [m], u = x', v = y' [m/s] and the multiplier lambda [1/s^2]::

    x' = u
    y' = v
    m u' = -lambda x
    m v' = -lambda y - m g
    0    = x u + y v                (velocity-level constraint, CONSTRAINT)

Sign and scaling of lambda: the rod force on the mass is -lambda (x, y), so
lambda * L is the rod tension [N] and lambda > 0 when the rod pulls. With
m = L = 1 this gives lambda = phi'^2 - g sin(phi) in the angle coordinate
(x, y) = L (cos phi, sin phi), about 3 g at the lowest point; the published
lambda(10) = 28.294567206066137 follows this convention (confirmed in
testset/tests/test_pendulum.py against the angle ODE). Differentiating the
constraint once gives lambda = m (u^2 + v^2 - g y) / (x^2 + y^2), which
fixes lambda: it is INDEX2. The position constraint x^2 + y^2 = L^2 is not
imposed; it drifts by the integration error (see :meth:`Pendulum.drift`).

Initial values y0 = (L, 0, 0, 0, 0), yp0 = (0, 0, 0, -g, 0) are consistent
(lambda(0) = 0 from the differentiated constraint).
"""

from __future__ import annotations

import numpy as np

from bondflow.dae import CONSTRAINT, DIFFERENTIAL, INDEX2

from ._base import ODEForm, Reference, ReferenceProblem

#: Published values at t = 10 for x (index 0) and lambda (index 4), m = L = 1, g = 9.81.
PENDULUM_REFERENCE = Reference(
    t_end=10.0,
    y=np.array([0.2750874625762502, 28.294567206066137]),
    indices=np.array([0, 4]),
    source="the angle ODE at tight tolerance",
)

#: Full state at t = 10 from the angle ODE phi'' = -g cos(phi) (scipy Radau,
#: rtol 1e-13, atol 1e-15, computed for this module; agrees with the published
#: x and lambda to 1e-13). Order x, y, u, v, lambda.
PENDULUM_FULL_STATE_T10 = np.array([
    0.2750874625761724, -0.9614192050991092, -4.175598100951635, -1.1947490545607093, 28.294567206066873,
])


class Pendulum(ReferenceProblem):
    """Index-2 pendulum, n = 5: x, y, u, v (differential), lambda (INDEX2).

    Parameters: m [kg], L [m], g [m/s^2]; the reference holds for the defaults
    m = L = 1, g = 9.81. Equations 1-4 differential, 5 CONSTRAINT.
    """

    title = "Pendulum (index 2, velocity-level constraint)"

    def __init__(self, m: float = 1.0, L: float = 1.0, g: float = 9.81) -> None:
        self.m, self.L, self.g = float(m), float(L), float(g)
        self.n = 5
        self.names = ["x", "y", "u", "v", "lambda"]
        self.units = ["m", "m", "m/s", "m/s", "1/s**2"]
        self.kinds = np.array([DIFFERENTIAL] * 4 + [INDEX2], dtype=np.int8)
        self.eq_kinds = np.array([DIFFERENTIAL] * 4 + [CONSTRAINT], dtype=np.int8)
        self.t0 = 0.0
        self.y0 = np.array([self.L, 0.0, 0.0, 0.0, 0.0])
        self.yp0 = np.array([0.0, 0.0, 0.0, -self.g, 0.0])
        self.reference = PENDULUM_REFERENCE
        self._set_patterns([0, 1, 2, 2, 3, 3, 4, 4, 4, 4], [2, 3, 0, 4, 1, 4, 0, 1, 2, 3],
                           np.diag([1.0, 1.0, self.m, self.m, 0.0]))
        self._check()

    def _dfdy_floats(self, t: float, y: list[float]) -> list[float]:
        """dF/dy on its pattern."""
        x, yy, u, v, lam = y
        return [-1.0, -1.0, lam, x, lam, yy, u, v, x, yy]

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual as a list of 5 expressions, generic in the number type."""
        m, g = self.m, self.g
        return [yp[0] - y[2], yp[1] - y[3], m * yp[2] + y[4] * y[0],
                m * yp[3] + y[4] * y[1] + m * g, y[0] * y[2] + y[1] * y[3]]

    residual_floats = casadi_residual  # (a fast path: bondflow.dae.FastPaths)

    def drift(self, y: np.ndarray) -> float:
        """|x^2 + y^2 - L^2| [m^2]: the position-level constraint's drift."""
        return float(abs(y[0] ** 2 + y[1] ** 2 - self.L ** 2))

    def lambda_from_state(self, y: np.ndarray) -> float:
        """lambda fixed by the differentiated constraint, from x, y, u, v."""
        x, yy, u, v = y[:4]
        return self.m * (u * u + v * v - self.g * yy) / (x * x + yy * yy)

    def ode_form(self) -> ODEForm:
        """The angle ODE phi'' = -(g/L) cos(phi), z = (phi, phi'), with
        (x, y) = L (cos phi, sin phi) and lambda = m (L phi'^2 - g sin phi) / L."""
        L, g, m = self.L, self.g, self.m

        def fun(t: float, z: np.ndarray) -> np.ndarray:
            return np.array([z[1], -g / L * np.cos(z[0])])

        def jac(t: float, z: np.ndarray) -> np.ndarray:
            return np.array([[0.0, 1.0], [g / L * np.sin(z[0]), 0.0]])

        def to_y(t: float, z: np.ndarray) -> np.ndarray:
            phi, w = z
            c, s = np.cos(phi), np.sin(phi)
            return np.array([L * c, L * s, -L * s * w, L * c * w, m * (L * w * w - g * s) / L])

        return ODEForm(fun, jac, np.array([0.0, 0.0]), to_y, note="angle ODE, phi from the +x axis")
