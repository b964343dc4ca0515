"""Positions of points from a result, and the drift of the position-level joint constraints.

In the velocity formulation positions are integrals of velocities, so the
closure of a kinematic loop (two pinned points at one place) holds only to the
integration error: :func:`joint_drift` reports how far apart they are.
"""

from __future__ import annotations

from typing import Any
from collections.abc import Callable

import numpy as np

from bondflow import Model, ModelError
from bondflow.ports import PortRef

from .assembly import pins


def _leaf(ref: PortRef) -> PortRef:
    while isinstance(ref.owner, Model):
        ref = ref.owner.exposed[ref.name]
    return ref


def getter(dae: Any, res: Any, path: str) -> Callable[[str], np.ndarray]:
    """``get(name)``: a parameter (float) or variable (array over res.t) of the component at ``path``."""
    def get(name: str):
        full = f"{path}.{name}" if path else name
        try:
            return dae.param(full)
        except KeyError:
            pass
        i, sign = dae.lookup(full)
        return sign * res.y[:, i]
    return get


def port_position(dae: Any, res: Any, port: PortRef) -> tuple[np.ndarray, np.ndarray]:
    """Global (x, y) [m] of the point behind ``port`` at every output time, shapes (m,)."""
    ref = _leaf(port)
    comp = ref.owner
    fn = getattr(comp, "point_position", None)
    if fn is None:
        raise ModelError(f"{ref.path}: {type(comp).__name__} has no position (join positions of bodies, "
                         f"beam nodes or grounds)")
    x, y = fn(getter(dae, res, comp.path), ref.name)
    m = len(res.t)
    return np.broadcast_to(np.asarray(x, float), (m,)), np.broadcast_to(np.asarray(y, float), (m,))


def joint_drift(model: Model, dae: Any, res: Any) -> dict[str, np.ndarray]:
    """For each joint made by :func:`~bondflow_joint.pin`/``weld``: |r_p - r_q| [m] over time, (m,)."""
    out = {}
    for name, _kind, p, q in pins(model):
        xp, yp = port_position(dae, res, p)
        xq, yq = port_position(dae, res, q)
        out[name] = np.hypot(xp - xq, yp - yq)
    return out
