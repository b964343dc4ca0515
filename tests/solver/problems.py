"""Hand-written DAEs for the solver tests (analytic sparse Jacobians)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from bondflow.dae import ALGEBRAIC, DIFFERENTIAL, DAEBase, EventAction

G = 9.81


class Oscillator(DAEBase):
    """x' = v, v' = -w^2 x, plus the algebraic energy e = (v^2 + w^2 x^2)/2.

    Exact: x = cos(w t), v = -w sin(w t), e = w^2/2.
    """

    def __init__(self, w: float = 1.0, with_energy: bool = True) -> None:
        self.w = w
        self.with_energy = with_energy
        n = self.n = 3 if with_energy else 2
        self.names = ["osc.x", "osc.v", "osc.e"][:n]
        self.units = ["m", "m/s", "m^2/s^2"][:n]
        self.kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC][:n], dtype=np.int8)
        self.eq_kinds = self.kinds.copy()
        self.t0 = 0.0
        self.y0 = np.array([1.0, 0.0, 0.5 * w * w][:n])
        self.yp0 = np.array([0.0, -w * w, 0.0][:n])
        self._jyp = sp.csc_matrix(np.diag([1.0, 1.0, 0.0][:n]))

    def exact(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        cols = [np.cos(self.w * t), -self.w * np.sin(self.w * t), np.full_like(t, 0.5 * self.w ** 2)]
        return np.stack(cols[: self.n], axis=-1)

    def residual(self, t, y, yp):
        w2 = self.w ** 2
        f = [yp[0] - y[1], yp[1] + w2 * y[0]]
        if self.with_energy:
            f.append(y[2] - 0.5 * (y[1] ** 2 + w2 * y[0] ** 2))
        return np.array(f)

    def jacobians(self, t, y, yp):
        w2 = self.w ** 2
        rows, cols, vals = [0, 1], [1, 0], [-1.0, w2]
        if self.with_energy:
            rows += [2, 2, 2]
            cols += [0, 1, 2]
            vals += [-w2 * y[0], -y[1], 1.0]
        jy = sp.csc_matrix((vals, (rows, cols)), shape=(self.n, self.n))
        return jy, self._jyp.copy()


class Ball(DAEBase):
    """A ball bouncing on the ground with restitution ``e``.

    h' = v, v' = -g, and the algebraic kinetic energy k = v^2/2; event
    h = 0 falling; on impact v <- -e v (h set to 0). Impact times:
    t1 = sqrt(2 h0 / g), t_{i+1} = t_i + 2 e^i v1 / g with v1 = g t1.
    """

    def __init__(self, h0: float = 1.0, e: float = 0.8) -> None:
        self.h0, self.e = h0, e
        self.n = 3
        self.names = ["ball.h", "ball.v", "ball.k"]
        self.units = ["m", "m/s", "m^2/s^2"]
        self.kinds = np.array([DIFFERENTIAL, DIFFERENTIAL, ALGEBRAIC], dtype=np.int8)
        self.eq_kinds = self.kinds.copy()
        self.t0 = 0.0
        self.y0 = np.array([h0, 0.0, 0.0])
        self.yp0 = np.array([0.0, -G, 0.0])
        self.n_events = 1
        self.event_directions = np.array([-1], dtype=np.int8)
        self.event_names = ["ground contact"]
        self._jyp = sp.csc_matrix(np.diag([1.0, 1.0, 0.0]))

    def impact_times(self, count: int) -> np.ndarray:
        t1 = np.sqrt(2 * self.h0 / G)
        v1 = G * t1
        ts = [t1]
        for i in range(1, count):
            ts.append(ts[-1] + 2 * self.e ** i * v1 / G)
        return np.array(ts)

    def residual(self, t, y, yp):
        return np.array([yp[0] - y[1], yp[1] + G, y[2] - 0.5 * y[1] ** 2])

    def jacobians(self, t, y, yp):
        jy = sp.csc_matrix(([-1.0, -y[1], 1.0], ([0, 2, 2], [1, 1, 2])), shape=(3, 3))
        return jy, self._jyp.copy()

    def events(self, t, y, yp):
        return np.array([y[0]])

    def on_event(self, t, y, yp, fired):
        y = y.copy()
        y[0] = 0.0
        y[1] = -self.e * y[1]
        return EventAction(y=y, message=f"bounce, v = {y[1]:.4g} m/s")


class Blowup(DAEBase):
    """A harmless decay d' = -d next to b' = b^2, b(0) = 1: b = 1/(1 - t)
    blows up at t = 1."""

    def __init__(self) -> None:
        self.n = 2
        self.names = ["quiet.d", "blowup.b"]
        self.units = ["", ""]
        self.kinds = np.zeros(2, dtype=np.int8)
        self.eq_kinds = np.zeros(2, dtype=np.int8)
        self.t0 = 0.0
        self.y0 = np.array([1.0, 1.0])
        self.yp0 = np.array([-1.0, 1.0])

    def residual(self, t, y, yp):
        return np.array([yp[0] + y[0], yp[1] - y[1] ** 2])

    def jacobians(self, t, y, yp):
        jy = sp.csc_matrix(np.diag([1.0, -2.0 * y[1]]))
        return jy, sp.identity(2, format="csc")


class Interrupting(DAEBase):
    """Wraps a DAE and raises KeyboardInterrupt at residual call ``after``."""

    def __init__(self, inner, after: int) -> None:
        self.inner = inner
        self.after = after
        self.calls = 0
        for a in ("n", "names", "units", "kinds", "eq_kinds", "t0", "y0", "yp0"):
            setattr(self, a, getattr(inner, a))

    def residual(self, t, y, yp):
        self.calls += 1
        if self.calls >= self.after:
            raise KeyboardInterrupt
        return self.inner.residual(t, y, yp)

    def jacobians(self, t, y, yp):
        return self.inner.jacobians(t, y, yp)
