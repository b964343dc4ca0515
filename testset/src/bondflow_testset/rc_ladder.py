"""RC ladder: the scaling benchmark's "floor", written by hand.

the RC-ladder scaling benchmark: a sine voltage source V_s(t) = A sin(2 pi f t)
(A = 1 V, f = 0.05 Hz) drives N stages, each a resistor R = 1 Ohm in series
followed by a capacitor C = 1 F to ground; capacitor voltages start at 0;
t in [0, 10] s. With v_0 = V_s and the stage currents
i_k = (v_{k-1} - v_k)/R (k = 1..N, i_{N+1} = 0)::

    C v_k' = i_k - i_{k+1},        F_k = C v_k' - i_k + i_{k+1}

N capacitor voltages [V], all DIFFERENTIAL, no algebraic variable: the
minimal model a bond-graph compiler should reduce the ladder to. dF/dv is
tridiagonal (constant), dF/dv' = C I.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from bondflow.dae import DIFFERENTIAL

from ._base import FLOAT_MATH, ODEForm, Reference, ReferenceProblem, _math_for

#: Published references at t = 10 (Radau and BDF at rtol 1e-12 agree to 1e-11):
#: {N: (indices, values)}.
RC_LADDER_REFERENCES: dict[int, tuple[list[int], list[float]]] = {
    10: ([0, 1, 9], [0.27766511389947884, 0.3581994195014521, 0.02321532696836242]),
    1000: ([0, 1], [0.27766133628739154, 0.35818814538894606]),
}


class RCLadder(ReferenceProblem):
    """RC ladder of N stages as N capacitor voltages v1..vN [V].

    Parameters: N (>= 1), R [Ohm], C [F], amplitude [V], frequency [Hz].
    ``reference`` is the published one for N = 10 or 1000 with the default
    parameters, else None.
    """

    title = "RC ladder (hand-written minimal ODE)"
    #: linear time-invariant (bondflow.dae item 10): F is affine in (v, v') with constant dF/dv, dF/dv'
    constant_jacobian = True

    def __init__(self, N: int = 10, *, R: float = 1.0, C: float = 1.0, amplitude: float = 1.0,
                 frequency: float = 0.05) -> None:
        if int(N) != N or N < 1:
            raise ValueError(f"N must be a positive integer (number of stages), got {N!r}")
        self.N = N = int(N)
        self.R, self.C, self.amplitude, self.frequency = float(R), float(C), float(amplitude), float(frequency)
        self.n = N
        self.names = [f"v{k}" for k in range(1, N + 1)]
        self.units = ["V"] * N
        self.kinds = np.full(N, DIFFERENTIAL, dtype=np.int8)
        self.eq_kinds = np.full(N, DIFFERENTIAL, dtype=np.int8)
        self.t0 = 0.0
        self.y0 = np.zeros(N)
        self.yp0 = np.zeros(N)  # V_s(0) = 0 and v = 0: every current is 0
        self.t_end = 10.0
        default = (R, C, amplitude, frequency) == (1.0, 1.0, 1.0, 0.05)
        if default and N in RC_LADDER_REFERENCES:
            idx, vals = RC_LADDER_REFERENCES[N]
            self.reference = Reference(10.0, np.array(vals), np.array(idx),
                                       source="Radau and BDF at rtol 1e-12 (computed for this benchmark)")
        else:
            self.reference = None  # type: ignore[assignment]
        g = 1.0 / self.R
        main = np.full(N, 2.0 * g)
        main[-1] = g  # the last node has no downstream resistor
        off = np.full(N - 1, -g)
        # dF/dv = -(dv'/dv) * C: conductance matrix, tridiagonal, constant
        self._jy = sp.diags([off, main, off], [-1, 0, 1], shape=(N, N), format="csc")
        self._jy.sort_indices()
        self._jyp = sp.identity(N, format="csc") * self.C
        self._jyp = self._jyp.tocsc()
        self._check()

    def source(self, t: float) -> float:
        """V_s(t) = A sin(2 pi f t) [V]."""
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * t)

    def currents(self, t: float, v: np.ndarray) -> np.ndarray:
        """Stage currents i_1..i_N [A], shape (N,)."""
        vprev = np.empty_like(v)
        vprev[0] = self.source(t)
        vprev[1:] = v[:-1]
        return (vprev - v) / self.R

    def rhs(self, t: float, v: np.ndarray) -> np.ndarray:
        """v' (N,) [V/s] of the ODE C v' = i_k - i_{k+1}."""
        i = self.currents(t, v)
        dv = i.copy()
        dv[:-1] -= i[1:]
        return dv / self.C

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
        """F = C v' - (i_k - i_{k+1}), shape (N,) [A]."""
        return self.C * (yp - self.rhs(t, y))

    def jacobians(self, t: float, y: np.ndarray, yp: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """(dF/dv, dF/dv') CSC (N, N): the constant conductance matrix and C I."""
        return self._jy.copy(), self._jyp.copy()

    def casadi_residual(self, t, y, yp):  # noqa: ANN001, ANN201 - generic (float or SX)
        """The residual, generic in the number type: numpy array (N,) for
        floats, a CasADi column for SX/MX symbols (vectorised, no loop)."""
        mth = _math_for(t, y, yp)
        if mth is np or mth is FLOAT_MATH:
            return self.residual(t, np.asarray(y, dtype=float), np.asarray(yp, dtype=float))
        vs = self.amplitude * mth.sin(2.0 * np.pi * self.frequency * t)
        N = self.N
        vprev = mth.vertcat(vs, y[0:N - 1]) if N > 1 else vs
        i = (vprev - y) / self.R
        inext = mth.vertcat(i[1:N], 0) if N > 1 else 0
        return self.C * yp - i + inext

    def ode_form(self) -> ODEForm:
        """The ODE v' = rhs(t, v) with the constant sparse Jacobian -G/C."""
        jac = (-self._jy / self.C).tocsc()
        return ODEForm(self.rhs, lambda t, z: jac, self.y0.copy(), lambda t, z: np.asarray(z).copy(),
                       note="the DAE is already an ODE")
