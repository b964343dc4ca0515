"""Natural frequencies of a compiled model linearised about a rest state."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla


def natural_frequencies(dae: Any, y: np.ndarray | None = None, t: float = 0.0, count: int = 3,
                        min_hz: float = 1e-6) -> np.ndarray:
    """The lowest ``count`` undamped natural frequencies [Hz] of the DAE linearised at (t, y, y' = 0).

    The linearisation dF/dy dy + dF/dy' dy' = 0 has solutions dy = z exp(lambda t) with
    (dF/dy + lambda dF/dy') z = 0: the finite generalised eigenvalues of the pencil (-dF/dy, dF/dy')
    (constraints and algebraic variables give infinite ones). Oscillatory modes come as
    lambda = -d +- i omega; the frequency is |lambda| / (2 pi) for eigenvalues with a positive
    imaginary part; zero modes (rigid motions, duplicated position states) are dropped below ``min_hz``.
    """
    y = dae.y0 if y is None else y
    Jy, Jyp = dae.jacobians(t, y, np.zeros(dae.n))
    lam = sla.eig(-Jy.toarray(), Jyp.toarray(), right=False)
    lam = lam[np.isfinite(lam)]
    lam = lam[(lam.imag > 0) & (np.abs(lam) / (2 * np.pi) > min_hz)]
    return np.sort(np.abs(lam) / (2 * np.pi))[:count]
