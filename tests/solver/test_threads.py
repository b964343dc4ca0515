"""A dense run holds BLAS to one thread while it runs and gives the libraries back their setting;
a sparse run keeps the threads (solver/threads.py)."""

from __future__ import annotations

import numpy as np
from threadpoolctl import threadpool_info

from bondflow.solver import single_threaded_blas, solve
from bondflow_testset import RCLadder

from .problems import Oscillator


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


class _Watching:
    """A DAE that records the BLAS libraries' thread counts at every residual (in ``seen``)."""

    seen: list[list[int]]

    def residual(self, t, y, yp):
        self.seen.append(_blas_threads())
        return super().residual(t, y, yp)


class Watched(_Watching, Oscillator):
    pass


class WatchedLadder(_Watching, RCLadder):
    pass


def test_a_dense_run_holds_blas_to_one_thread_and_gives_it_back():
    before = _blas_threads()
    dae = Watched()
    dae.seen = []
    r = solve(dae, 1.0)
    assert r.success and r.stats["linear_solver"] == "dense"
    assert dae.seen and all(threads == [1] * len(before) for threads in dae.seen)
    assert _blas_threads() == before


def test_the_context_restores_the_setting_after_an_exception():
    before = _blas_threads()
    try:
        with single_threaded_blas():
            assert _blas_threads() == [1] * len(before)
            raise KeyError("x")
    except KeyError:
        pass
    assert _blas_threads() == before


def test_a_sparse_run_keeps_the_threads():
    before = _blas_threads()
    dae = WatchedLadder(200)
    dae.seen = []
    r = solve(dae, 1.0, rtol=1e-4, atol=1e-6, t_eval=[1.0])
    assert r.success and r.stats["linear_solver"] == "sparse"
    assert all(threads == before for threads in dae.seen)
    np.testing.assert_allclose(_blas_threads(), before)
