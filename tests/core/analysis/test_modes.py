"""Modes of core models: the RC ladder's closed-form spectrum, dense and by shift-invert eigs."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from bondflow.analysis import linearize, modes
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model


def ladder_eigenvalues(n: int, k: int) -> np.ndarray:
    """The k slowest eigenvalues [1/s] of the RC ladder of n stages (R = 1 ohm, C = 1 F, an ideal source):
    C v' = T v / R with T tridiagonal (1, -2, 1) but -1 in the last row (an open end), whose eigenvalues
    are -4 sin^2((2j - 1) pi / (2 (2n + 1))), j = 1..n."""
    j = np.arange(1, k + 1)
    return -4.0 * np.sin((2 * j - 1) * np.pi / (2 * (2 * n + 1))) ** 2


@pytest.mark.parametrize("method", ["dense", "sparse"])
def test_ladder_modes_match_the_closed_form(method):
    n = 60
    m = modes(rc_ladder_model(n).compile(), count=8, method=method, zero_hz=0.0)
    exact = ladder_eigenvalues(n, 8)
    assert m.method == method and len(m) == 8
    assert np.allclose(m.eigenvalues.real, exact, rtol=1e-10, atol=0), m.eigenvalues
    assert np.all(m.eigenvalues.imag == 0) and np.allclose(m.damping, 1.0)
    assert np.all(np.diff(m.frequency_hz) > 0)  # ordered by natural frequency
    # the slowest mode is a quarter sine along the ladder: every charge of one sign, largest at the open end
    q = np.array([m.shape(0)[f"c{i}.q"] for i in range(1, n + 1)]).real
    assert np.all(q > 0) and np.argmax(q) == n - 1


def test_sparse_modes_of_a_large_ladder_without_a_dense_matrix():
    n = 4000  # 20,001 unknowns: a dense pencil would be 3.2 GB
    lin = linearize(rc_ladder_model(n).compile())
    m = modes(lin, count=5, method="sparse", zero_hz=0.0)
    assert lin.n == 5 * n + 1
    assert np.allclose(m.eigenvalues.real, ladder_eigenvalues(n, 5), rtol=1e-9, atol=0)
    assert m.shapes.shape == (5, lin.n)


def test_auto_chooses_dense_for_small_models_and_count_is_honoured():
    m = modes(rc_ladder_model(10).compile(), count=3)
    assert m.method == "dense" and len(m) == 3
    with pytest.raises(ValueError, match="count must be at least 1"):
        modes(rc_ladder_model(3).compile(), count=0)
    with pytest.raises(ValueError, match="method must be"):
        modes(rc_ladder_model(3).compile(), method="qz")


def test_mode_table_names_the_largest_components():
    m = modes(rc_ladder_model(5).compile(), count=2)
    lines = m.table().splitlines()
    assert lines[0].split()[:2] == ["mode", "eigenvalue"]
    assert lines[1].split()[0] == "1" and "c5.q 1" in lines[1]
    with pytest.raises(IndexError):
        m.shape(2)
    with pytest.raises(KeyError, match="no variable 'c9.q'"):
        m.shape(0, ["c9.q"])


def test_zero_multiplicity_counts_jordan_blocks_by_rank():
    from bondflow.analysis.modes import zero_multiplicity

    # a free body's angle and speed (theta' = w, w' = 0) beside a stiff oscillator and a slow real mode
    A = sla.block_diag([[0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0], [-4e8, -10.0]], [[-1e-4]])
    assert zero_multiplicity(A) == 2
    assert np.min(np.abs(np.linalg.eigvals(A))) < 1e-3  # (LAPACK's values of the block: not exactly 0)
    assert zero_multiplicity(np.diag([1.0, 2.0, 3.0])) == 0
    assert zero_multiplicity(np.zeros((3, 3))) == 3


def test_large_models_go_the_sparse_way_and_form_no_state_space(monkeypatch):
    import importlib

    from bondflow.analysis import LinearizationError

    # (the package's names linearize and modes are the functions; their modules by import_module)
    lz = importlib.import_module("bondflow.analysis.linearize")
    md = importlib.import_module("bondflow.analysis.modes")

    monkeypatch.setattr(md, "DENSE_MODES_MAX", 5)
    monkeypatch.setattr(lz, "STATE_SPACE_MAX", 5)
    lin = linearize(rc_ladder_model(12).compile())
    m = modes(lin, count=3, zero_hz=0.0)
    assert m.method == "sparse"
    assert np.allclose(m.eigenvalues.real, ladder_eigenvalues(12, 3), rtol=1e-10)
    with pytest.raises(LinearizationError, match="a state space of 12 states is not formed"):
        lin.state_space()
