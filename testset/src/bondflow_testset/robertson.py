"""Robertson's chemical kinetics, DAE form (stiff, index 1).

Robertson (1966); the DAE form of the Test Set for IVP Solvers and of
SUNDIALS' ``idaRoberts_dns`` example. Equations (Robertson 1966; Hairer & Wanner II, IV.1)::

    y1' = -0.04 y1 + 1e4 y2 y3
    y2' =  0.04 y1 - 1e4 y2 y3 - 3e7 y2^2
    0   =  y1 + y2 + y3 - 1

written as F(t, y, y') = 0 with F1 = y1' + 0.04 y1 - 1e4 y2 y3,
F2 = y2' - 0.04 y1 + 1e4 y2 y3 + 3e7 y2^2, F3 = y1 + y2 + y3 - 1.
y(0) = (1, 0, 0), y'(0) = (-0.04, 0.04, 0) (consistent); t in [0, 4e10].
Concentrations are dimensionless, t in seconds.
"""

from __future__ import annotations

import numpy as np

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL

from ._base import ODEForm, Reference, ReferenceProblem

K1, K2, K3 = 0.04, 1.0e4, 3.0e7

#: Reference at t = 4e10 (reduced ODE, Radau at rtol 1e-13).
ROBERTSON_REFERENCE = Reference(
    t_end=4.0e10,
    y=np.array([5.2083451767987e-08, 2.0833381779253e-13, 0.99999994791634]),
    indices=np.arange(3),
    source="reduced ODE, Radau at rtol 1e-13",
)

#: Peer figures (SUNDIALS IDA, analytic Jacobian, atol = rtol*(1e-4, 1e-10, 1e-4)).
ATOL_WEIGHTS = np.array([1e-4, 1e-10, 1e-4])

#: The atol trap: atol(y2) = 1e-6, far above y2 itself
#: (y2 <= 3.7e-5); a solver with a finite-difference Jacobian then takes about
#: 51,600 steps and ends near y1 = 8.7e-6 instead of 5.2e-8. A sound solver
#: copes or warns. Use with any rtol, e.g. 1e-4.
ATOL_TRAP = np.array([1e-6, 1e-6, 1e-6])


class Robertson(ReferenceProblem):
    """Robertson DAE, n = 3: variables y1, y2 (differential), y3 (algebraic).

    Equations 1, 2 differential, 3 algebraic (conservation of mass).
    ``reference``: full state at t = 4e10. Suggested tolerances:
    atol = rtol * ATOL_WEIGHTS (the weights of the published peer figures);
    the atol trap is atol(y2) = 1e-6.
    """

    title = "Robertson (DAE form, index 1)"

    def __init__(self) -> None:
        self.n = 3
        self.names = ["y1", "y2", "y3"]
        self.units = ["", "", ""]
        self.kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
        self.eq_kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
        self.t0 = 0.0
        self.y0 = np.array([1.0, 0.0, 0.0])
        self.yp0 = np.array([-K1, K1, 0.0])
        self.reference = ROBERTSON_REFERENCE
        # dF/dy: every entry structural (rows 0, 1 depend on y1, y2, y3; row 2 on all three)
        self._set_patterns([0, 0, 0, 1, 1, 1, 2, 2, 2], [0, 1, 2, 0, 1, 2, 0, 1, 2], np.diag([1.0, 1.0, 0.0]))
        self._check()

    def _dfdy_floats(self, t: float, y: list[float]) -> list[float]:
        """dF/dy on its pattern (row by row, all 9 entries)."""
        _, y2, y3 = y
        return [K1, -K2 * y3, -K2 * y2, -K1, K2 * y3 + 2 * K3 * y2, K2 * y2, 1.0, 1.0, 1.0]

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual as a list of 3 expressions, generic in the number type."""
        return [yp[0] + K1 * y[0] - K2 * y[1] * y[2],
                yp[1] - K1 * y[0] + K2 * y[1] * y[2] + K3 * y[1] * y[1],
                y[0] + y[1] + y[2] - 1.0]

    residual_floats = casadi_residual  # (a fast path: bondflow.dae.FastPaths)

    def ode_form(self) -> ODEForm:
        """The reduced ODE in (y1, y2) with y3 = 1 - y1 - y2 eliminated."""

        def fun(t: float, z: np.ndarray) -> np.ndarray:
            y1, y2 = z
            y3 = 1.0 - y1 - y2
            return np.array([-K1 * y1 + K2 * y2 * y3, K1 * y1 - K2 * y2 * y3 - K3 * y2 * y2])

        def jac(t: float, z: np.ndarray) -> np.ndarray:
            y1, y2 = z
            y3 = 1.0 - y1 - y2
            # d(y2 y3)/dy1 = -y2; d(y2 y3)/dy2 = y3 - y2
            return np.array([[-K1 - K2 * y2, K2 * (y3 - y2)],
                             [K1 + K2 * y2, -K2 * (y3 - y2) - 2 * K3 * y2]])

        def to_y(t: float, z: np.ndarray) -> np.ndarray:
            return np.array([z[0], z[1], 1.0 - z[0] - z[1]])

        return ODEForm(fun, jac, np.array([1.0, 0.0]), to_y, note="reduced ODE, y3 = 1 - y1 - y2")
