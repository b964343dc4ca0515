"""BLAS threads for a run: one thread where the linear algebra is small.

OpenBLAS starts its thread pool for operations far smaller than it pays for: a solve with four
right-hand sides on an 8 x 8 LU takes ~20 us with the default threads against ~1.5 us on one, and
on a machine whose other cores are busy (a laptop, a CI runner, a Dask worker beside others) the
spinning threads wait for a core and a small run takes many times its time. A run whose iteration
matrix is factored densely (at most ``DENSE_MAX_N`` unknowns) therefore holds the BLAS libraries
that numpy and scipy load to one thread while it runs, through threadpoolctl (the library
scikit-learn uses for the same purpose), and gives them back their setting afterwards. Sparse runs
keep the threads: SuperLU and the banded LU of large systems do enough work per call to use them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

_CONTROLLER: list[Any] = []


def _controller() -> Any:
    """threadpoolctl's controller of the BLAS libraries loaded now (made once: it inspects every loaded
    library, ~0.5 ms; limiting through it costs ~15 us)."""
    if not _CONTROLLER:
        import scipy.linalg.lapack  # noqa: F401 - scipy's own OpenBLAS, loaded before the controller looks
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0]


@contextlib.contextmanager
def single_threaded_blas(active: bool = True) -> Iterator[None]:
    """Within the block, BLAS runs on one thread (``active``), as the module docstring says why."""
    if not active:
        yield
        return
    with _controller().limit(limits=1, user_api="blas"):
        yield
