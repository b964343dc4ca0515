"""A start the solver cannot take, found before it tries: values that are not finite, and an iteration matrix
that is numerically singular although the structure is sound; each named by component."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from bondflow import Model
from bondflow.compile import diagnose
from bondflow.compile.diagnose import StartError, check_start
from bondflow.elements import MSE, SE, C, NonlinearR, R
from bondflow.junctions import One, Zero
from bondflow.signals import EffortSensor


def self_driven(eliminate: bool = False):
    """A source driven by a sensor of its own port: e = u, u = e (structurally regular, numerically singular)."""
    m = Model("loop")
    node = m.add("node", Zero())
    m.add("src", MSE(domain="electrical"))
    m.add("sensor", EffortSensor())
    m.add("r", R(R="1 kohm"))
    m.connect(m.src.port, node)
    m.connect(node, m.r.port)
    m.connect(node, m.sensor.port)
    m.connect(m.sensor.y, m.src.u)
    return m.compile(eliminate=eliminate)


@pytest.mark.parametrize("eliminate", [False, True])
def test_a_source_driven_by_its_own_sensor_is_singular_and_named(eliminate):
    dae = self_driven(eliminate)
    with pytest.raises(StartError) as info:
        check_start(dae)
    exc = info.value
    assert exc.kind == "singular" and set(exc.components) == {"src", "sensor"}
    msg = str(exc)
    assert "the model is singular at the start" in msg and "the components involved: " in msg
    assert "src (MSE: port.e - u = 0)" in msg and "sensor (EffortSensor: -port.e + y = 0)" in msg
    assert "sensor.y [V]" in msg
    # the rows and columns named (of the full model: a reduced one is diagnosed through it) span the null
    # space: G restricted to them is rank deficient
    full = getattr(dae, "full", dae)
    y0 = dae.expand(dae.y0) if full is not dae else dae.y0
    G = full.jacobian(full.t0, y0, np.zeros(full.n), 1.0).toarray()
    assert np.linalg.matrix_rank(G) == full.n - 1
    assert np.linalg.matrix_rank(G[np.ix_(exc.rows, exc.cols)]) < min(len(exc.rows), len(exc.cols))


def test_the_python_api_raises_it_before_integrating():
    with pytest.raises(ValueError, match="singular at the start"):
        self_driven().simulate(1e-3)


def rc(r: R) -> Model:
    m = Model("rc")
    j = m.add("j", One())
    m.add("src", SE(E="1 V", domain="electrical"))
    m.add("r", r)
    m.add("c", C(C="1 uF"))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    return m


def test_a_law_that_is_infinite_at_the_start_is_named_with_its_values():
    dae = rc(NonlinearR(law="a/f", a=2.0)).compile()
    with pytest.raises(StartError) as info:
        check_start(dae)
    msg = str(info.value)
    assert info.value.kind == "not finite" and info.value.components == ["r"]
    assert "r (NonlinearR: -a/port.f + port.e = 0) is -inf at port.e = 0, port.f = 0, a = 2" in msg


def test_an_infinite_slope_at_the_start_is_named():
    dae = rc(NonlinearR(law="k*sqrt(f)", k=2.0)).compile()   # finite at f = 0, but d/df is infinite
    with pytest.raises(StartError, match=r"iteration matrix is not finite at the start.*d\(r \(NonlinearR"):
        check_start(dae)


def test_a_slope_that_vanishes_only_at_the_start_is_not_refused_but_explained():
    """e = a f^3 has zero slope at f = 0 (its start) but not next to it: not refused (an initialisation may step
    off such a point); here the solver cannot, and its failure is explained by component."""
    m = Model("cube")
    m.add("src", SE(E="1 V", domain="electrical"))
    m.add("r", NonlinearR(law="a*f**3", a=8.0))
    m.connect(m.src.port, m.r.port)
    dae = m.compile()
    G = dae.jacobian(dae.t0, dae.y0, dae.yp0, 1e3).toarray()
    assert np.linalg.matrix_rank(G) < dae.n                  # singular at the start values...
    check_start(dae)                                         # ...but not refused
    text = diagnose.explain_singular_start(dae)
    assert "at the initial values (t = 0 s)" in text and "r (NonlinearR: -a*port.f**3 + port.e = 0)" in text
    assert diagnose.explain_singular_start(rc(R(R="1 kohm")).compile()) is None


def test_an_ideal_short_across_an_effort_source_is_singular():
    m = Model("short")
    m.add("src", SE(E="1 V", domain="electrical"))
    m.add("r", R(R=0.0))                                    # allowed: R >= 0 (an ideal short)
    m.connect(m.src.port, m.r.port)
    with pytest.raises(StartError) as info:
        check_start(m.compile())
    assert set(info.value.components) == {"src", "r"}


def test_every_block_is_checked_in_a_large_model(monkeypatch):
    """Past DENSE_MAX unknowns a block is checked by a sparse LU: the same verdict (here with a tiny DENSE_MAX
    so that the loop's block is 'large')."""
    monkeypatch.setattr(diagnose, "DENSE_MAX", 1)
    with pytest.raises(StartError) as info:
        check_start(self_driven())
    assert set(info.value.components) == {"src", "sensor"}


def test_a_regular_model_costs_one_lu(monkeypatch):
    calls = []
    real = diagnose._blocks
    monkeypatch.setattr(diagnose, "_blocks", lambda p: calls.append(1) or real(p))
    from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

    check_start(rc_ladder_model(200).compile())
    assert not calls                                          # no block decomposition: the LU was enough


def test_null_vectors_of_a_dense_block():
    M = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]])
    right, left = diagnose._null_dense(M)
    np.testing.assert_allclose(M @ right, 0.0, atol=1e-14)
    np.testing.assert_allclose(left.T @ M, 0.0, atol=1e-14)
    assert diagnose._null_dense(np.eye(3)) is None
    found, _ = diagnose._singular_blocks(sp.csc_matrix(M), None)
    assert found == ([0, 1], [0, 1])
