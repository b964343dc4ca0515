"""M members of one compiled model as one batched DAE (:class:`bondflow.solver.batch.BatchDAE`).

A :class:`~bondflow.compile.system.CompiledDAE` evaluates each component type's kernel over all its
instances at once, through index arrays. M members of the same model differ only in parameter values
(their structure is the model's), so M members are M times the instances: each type's kernel is
called once over its N instances of every member (M N columns, member-major), with the members'
parameters side by side. The residual of all members is then one kernel call per type plus one
sparse product for the junction rows, and the iteration matrices are the kernels' Jacobian values
scattered into M dense (n, n) blocks by the model's own fixed pattern.
"""

from __future__ import annotations

import contextlib
from typing import Any
from collections.abc import Iterator

import numpy as np

from .system import CompiledDAE

__all__ = ["StackedMembers"]


class StackedMembers:
    """The members of ``dae`` with their parameter arrays ``P`` (one list per member of each group's P,
    (n_params, N), SI, as :meth:`CompiledDAE.set_param` leaves them), as a batched DAE: ``residual(t, Y,
    Yp)`` (M, n) -> (M, n), ``iteration_matrices(t, Y, Yp, c)`` -> (M, n, n), ``subset(idx)``.

    ``member(m)`` is a context in which ``dae`` itself holds member m's parameters (for what is done
    member by member: consistent initial values), restored after.
    """

    def __init__(self, dae: CompiledDAE, P: list[list[np.ndarray]]):
        if hasattr(dae, "full") or not hasattr(dae, "groups"):
            raise TypeError("StackedMembers takes a CompiledDAE (compiled without eliminate=True)")
        self.dae = dae
        self.P = P
        self.M = len(P)
        self.n = int(dae.n)
        self.names, self.units = list(dae.names), list(dae.units)
        self.kinds, self.eq_kinds, self.t0 = dae.kinds, dae.eq_kinds, float(dae.t0)
        self.max_order = dae.max_order
        self.error_test = dae.error_test
        self.constant_jacobian = dae.constant_jacobian
        self.lookup = dae.lookup
        self.derive = getattr(dae, "derive", None)
        M = self.M
        # per group: the members' prepared parameters side by side (n_px, M N), modes tiled
        self._px = []
        for gi, g in enumerate(dae.groups):
            px = [g.kernel.prepare(P[m][gi]) for m in range(M)]
            self._px.append((np.concatenate(px, axis=1) if px else np.zeros((0, 0)), np.tile(g.M, (1, M))))
        n = self.n
        (ry, cy), (rp, cp) = dae.coo_patterns()
        #: each Jacobian value's place in a member's dense (n, n) block (row-major), dF/dy then dF/dy'
        self._flat = np.concatenate([ry * n + cy, rp * n + cp]).astype(np.int64)
        self._nnz = len(self._flat)
        self._offsets = (np.arange(M, dtype=np.int64) * n * n)[:, None]

    def subset(self, idx: np.ndarray) -> StackedMembers:
        """The same batch with only the members ``idx`` (in that order)."""
        return StackedMembers(self.dae, [self.P[int(m)] for m in idx])

    @contextlib.contextmanager
    def member(self, m: int) -> Iterator[CompiledDAE]:
        """``dae`` with member m's parameters, put back as it was after the block."""
        saved = [g.P.copy() for g in self.dae.groups]
        try:
            for g, p in zip(self.dae.groups, self.P[m]):
                g.P[...] = p
                g.refresh()
            yield self.dae
        finally:
            for g, p in zip(self.dae.groups, saved):
                g.P[...] = p
                g.refresh()

    # ----- the batched protocol -----------------------------------------------------------------
    def _locals(self, g: Any, Y: np.ndarray, Yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The group's local unknowns V (m, M N) and states' derivatives D (k, M N), member-major columns."""
        M = Y.shape[0]
        V = (Y[:, g.L] * g.S).transpose(1, 0, 2).reshape(g.L.shape[0], M * g.N)
        D = (Yp[:, g.Ld] * g.Sd).transpose(1, 0, 2).reshape(g.Ld.shape[0], M * g.N)
        return V, D

    def residual(self, t: float, Y: np.ndarray, Yp: np.ndarray) -> np.ndarray:
        """F of every member, (M, n)."""
        M = Y.shape[0]
        F = np.empty((M, self.n))
        dae = self.dae
        for g, (px, modes) in zip(dae.groups, self._px):
            V, D = self._locals(g, Y, Yp)
            k = g.kernel
            out = np.asarray(k.residual(t, V, D, px, modes, M * g.N), dtype=float).reshape(k.n_eq, M, g.N)
            F[:, g.row0:g.row0 + k.n_eq * g.N] = out.transpose(1, 0, 2).reshape(M, k.n_eq * g.N)
        if dae.A.shape[0]:
            F[:, dae.jrow0:] = (dae.A @ Y.T).T
        return F

    def jacobian_values(self, t: float, Y: np.ndarray, Yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The values of dF/dy and dF/dy' of every member on the model's patterns (``coo_patterns``
        order), (M, nnz_y) and (M, nnz_yp)."""
        M = Y.shape[0]
        vy, vp = [], []
        dae = self.dae
        for g, (px, modes) in zip(dae.groups, self._px):
            V, D = self._locals(g, Y, Yp)
            k = g.kernel
            J = np.asarray(k.jacobian(t, V, D, px, modes, M * g.N), dtype=float).reshape(-1, M, g.N)
            ny = len(k.jac_y)
            vy.append((J[:ny] * g.sign_y[:, None, :]).transpose(1, 0, 2).reshape(M, -1))
            vp.append((J[ny:] * g.sign_yp[:, None, :]).transpose(1, 0, 2).reshape(M, -1))
        vy.append(np.broadcast_to(dae._A_data, (M, len(dae._A_data))))
        return np.concatenate(vy, axis=1), (np.concatenate(vp, axis=1) if vp else np.zeros((M, 0)))

    def jacobian_matrices(self, t: float, Y: np.ndarray, Yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dF/dy, dF/dy') of every member as dense blocks, each (M, n, n)."""
        M, n = Y.shape[0], self.n
        vy, vp = self.jacobian_values(t, Y, Yp)
        ny = vy.shape[1]
        out = []
        for flat, vals in ((self._flat[:ny], vy), (self._flat[ny:], vp)):
            idx = flat[None, :] + self._offsets[:M]
            out.append(np.bincount(idx.ravel(), weights=vals.ravel(), minlength=M * n * n).reshape(M, n, n))
        return out[0], out[1]

    def iteration_matrices(self, t: float, Y: np.ndarray, Yp: np.ndarray, c: float) -> np.ndarray:
        """dF/dy + c dF/dy' of every member as dense blocks (M, n, n) (duplicates summed)."""
        M, n = Y.shape[0], self.n
        vy, vp = self.jacobian_values(t, Y, Yp)
        vals = np.concatenate([vy, c * vp], axis=1)
        idx = self._flat[None, :] + self._offsets[:M]
        return np.bincount(idx.ravel(), weights=vals.ravel(), minlength=M * n * n).reshape(M, n, n)
