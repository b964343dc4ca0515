"""Shared helpers of the electrical tests."""

from __future__ import annotations

import numpy as np


def value(dae, res, name: str) -> np.ndarray:
    """The column of any alias ``name`` (e.g. a pin potential) in the results."""
    idx, sign = dae.lookup(name)
    return sign * res.y[:, idx]
