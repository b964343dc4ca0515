"""Energy bookkeeping from a result: kinetic, potential (strain, gravity), dissipated, supplied work."""

from __future__ import annotations

from typing import Any

import numpy as np

from .drift import getter

KINDS = ("kinetic", "potential", "dissipated", "work")


def energy_terms(dae: Any, res: Any) -> dict[str, np.ndarray]:
    """Sum over all components with ``energy_terms``: arrays (m,) [J] of each kind in :data:`KINDS`."""
    m = len(res.t)
    total = {k: np.zeros(m) for k in KINDS}
    for comp, path in zip(dae.leaves, dae.paths):
        fn = getattr(comp, "energy_terms", None)
        if fn is None:
            continue
        for kind, val in fn(getter(dae, res, path)).items():
            total[kind] = total[kind] + val
    return total


def energy_balance(dae: Any, res: Any) -> np.ndarray:
    """work - (kinetic + potential + dissipated - their sum at the first output time) [J], (m,).

    Zero for an exact solution; work and dissipation are integrated from t0, so the first output time
    should be t0."""
    e = energy_terms(dae, res)
    stored = e["kinetic"] + e["potential"] + e["dissipated"]
    return e["work"] - (stored - stored[0])
