"""A small model's residual, event functions and dense iteration matrix as generated float code
(bondflow.compile.flat) give the vectorised calls' values to roundoff."""

import pickle

import numpy as np
import pytest

from bondflow import Model, One, Zero
from bondflow.compile.flat import residual_source
from bondflow.elements import C, GY, I, MSE, MSF, R, SF, TF
from bondflow.signals import Ramp, Step


def drive_train() -> Model:
    """A stepped voltage through a transformer and a gyrator into an inertia, two resistors and two
    capacitors on 0- and 1-junctions, and a ramped flow (several instances of a type; a mode and an
    event each in the step and the ramp)."""
    m = Model("m")
    m.add("drive", Step(height=2.0, t0=0.3))
    m.add("src", MSE(domain="electrical"))
    m.connect(m.drive.y, m.src.u)
    m.add("tf", TF(m=3.0))
    m.add("gy", GY(r=0.7, domain="electrical"))
    j1 = m.add("j1", One(domain="electrical"))
    j0 = m.add("j0", Zero())
    m.add("r1", R(R=1.5))
    m.add("r2", R(R=0.25))
    m.add("c1", C(C=0.5))
    m.add("c2", C(C=2.0))
    m.add("l", I(I=0.1))
    m.add("ramp", Ramp(slope=1.5, t0=0.2))
    m.add("sf", MSF())
    m.connect(m.ramp.y, m.sf.u)
    m.connect(m.src.port, m.tf.p1)
    m.connect(m.tf.p2, j1)
    for name in ("r1", "c1", "l"):
        m.connect(j1, m[name].port)
    m.connect(j1, m.gy.p1)
    m.connect(m.gy.p2, j0)
    for name in ("r2", "c2"):
        m.connect(j0, m[name].port)
    m.connect(m.sf.port, j0)
    return m


#: generated code against each group's own call: the same arithmetic in the same order, with math's
#: functions where the other has numpy's (bondflow.compile.floatmath), a unit or two in the last
#: place; values here are of size ~10 (spacing 1.8e-15): 1e-13 allows a few such roundoffs with room
ROUNDOFF = {"rtol": 1e-13, "atol": 1e-13}


def vectorised(dae, call, *args):
    """dae's call with the generated code switched off (each group's own call)."""
    fns, dae._flat_fns = dae.__dict__.get("_flat_fns", {}), {"residual": None, "events": None, "matrix": None}
    try:
        return (dae._residual_grouped if call == "residual" else getattr(dae, call))(*args)
    finally:
        dae._flat_fns = fns


def check_alike(dae, rng):
    y, yp = rng.normal(size=dae.n), rng.normal(size=dae.n)
    for call, args in (("residual", (0.4, y, yp)), ("events", (0.4, y, yp)),
                       ("iteration_matrix_dense", (0.4, y, yp, 7.25))):
        flat, vec = getattr(dae, call)(*args), vectorised(dae, call, *args)
        assert flat.shape == vec.shape
        np.testing.assert_allclose(flat, vec, **ROUNDOFF, err_msg=call)
    # (residual on arrays calls the same generated function on their lists: identical)
    assert dae.residual_floats(0.4, y.tolist(), yp.tolist()) == dae.residual(0.4, y, yp).tolist()
    M = dae.iteration_matrix_dense(0.4, y, yp, 7.25)
    assert M.flags.f_contiguous
    np.testing.assert_allclose(M, dae.jacobian(0.4, y, yp, 7.25).toarray(), **ROUNDOFF)
    # and its entries column by column from lists of floats (DAE protocol item 12; the same generated
    # function as iteration_matrix_dense's: identical)
    assert dae.iteration_matrix_floats(0.4, y.tolist(), yp.tolist(), 7.25) == M.ravel(order="F").tolist()


def test_the_generated_calls_equal_the_vectorised_ones(rng):
    dae = drive_train().compile()
    assert dae._on_floats() and dae.n_events == 2
    for what in ("residual", "events", "matrix"):
        assert dae._flat(what) is not None
    check_alike(dae, rng)


def test_they_read_changed_parameters_and_modes(rng):
    """A parameter set after the code was made, and modes switched by events, are what it reads."""
    dae = drive_train().compile()
    check_alike(dae, rng)
    dae.set_param("r2.R", 4.0)
    dae.set_param("drive.height", -1.0)
    for g in dae.groups:
        g.M[...] = 1.0 - g.M
    assert any(g.M.size and g.M.any() for g in dae.groups)
    check_alike(dae, rng)
    y = rng.normal(size=dae.n)
    F_low = dae.residual(0.4, y, np.zeros(dae.n))
    dae.set_param("r2.R", 8.0)
    assert not np.array_equal(dae.residual(0.4, y, np.zeros(dae.n)), F_low)


def test_a_run_is_alike_with_and_without_the_generated_code():
    """The two codes agree to roundoff, so the runs agree well within their error tolerance: rtol
    1e-8 bounds each step's local error, the global error stays below ~100 times that (and the runs
    take the same steps unless a roundoff difference tips a step-size decision)."""
    t_eval = np.linspace(0.0, 1.0, 11)
    dae = drive_train().compile()
    first = dae.simulate(1.0, rtol=1e-8, atol=1e-10, t_eval=t_eval)
    off = drive_train().compile()
    off._flat_fns = {"residual": None, "events": None, "matrix": None}
    second = off.simulate(1.0, rtol=1e-8, atol=1e-10, t_eval=t_eval)
    assert first.status == second.status == "success" and len(first.events) == len(second.events) == 2
    # (event times: located to about 100 unit roundoffs of |t| + |h| on the dense output)
    np.testing.assert_allclose([e.t for e in first.events], [e.t for e in second.events], rtol=0, atol=1e-10)
    np.testing.assert_allclose(first.y, second.y, rtol=1e-6, atol=1e-8)


def test_the_junction_rows_sum_as_scipys_product():
    """Each balance is written as 0.0 + ... in the stored order (0.0 + -0.0 is 0.0, as scipy's sum
    from zero gives)."""
    dae = drive_train().compile()
    src = residual_source(dae)
    assert src.count("0.0 + y[") + src.count("0.0 - y[") == dae.A.shape[0]
    y = np.zeros(dae.n)
    F = dae.residual(0.0, -y, np.zeros(dae.n))
    assert not np.signbit(F[dae.jrow0:]).any()


def test_a_pickled_model_makes_its_code_again(rng):
    dae = drive_train().compile()
    y, yp = rng.normal(size=dae.n), rng.normal(size=dae.n)
    F = dae.residual(0.1, y, yp)
    back = pickle.loads(pickle.dumps(dae))
    np.testing.assert_array_equal(back.residual(0.1, y, yp), F)  # (the same code made again: identical)
    assert back._flat("residual") is not None


@pytest.mark.parametrize("flow", [-1.0, 0.0])
def test_where_math_raises_the_vectorised_call_answers(flow):
    """sqrt of a negative flow raises on floats; numpy gives nan (the solver retries the step)."""
    from bondflow.elements import NonlinearR

    m = Model("m")
    m.add("src", SF(F=flow, domain="electrical"))
    m.add("root", NonlinearR(law="sqrt(f)"))
    m.connect(m.src.port, m.root.port)
    dae = m.compile()
    assert dae._flat("residual") is not None
    y = np.zeros(dae.n)
    idx, sign = dae.lookup("root.port.f")
    y[idx] = sign * flow
    with np.errstate(all="ignore"):
        F = dae.residual(0.0, y, np.zeros(dae.n))
        lst = dae.residual_floats(0.0, y.tolist(), [0.0] * dae.n)
    # (both fall back to the same grouped call where the generated code raises: identical)
    assert np.array_equal(F, np.array(lst), equal_nan=True)
    assert np.isnan(F).any() == (flow < 0)


@pytest.mark.parametrize("odd", ["if N != 1:\n    raise ValueError", "_x = V[0] * 1.0"])
def test_every_instance_is_written_out_and_an_unusual_kernel_is_called(rng, odd):
    """The kernel printer's form is copied instance by instance (no calls); a float function of
    another form (with an if; reading an array inside an expression) is called instead, with the
    same values to roundoff."""
    import ast

    dae = drive_train().compile()
    assert "res" not in "".join(ln.split("=")[-1] for ln in residual_source(dae).splitlines()[1:])
    g = dae.groups[[g.kernel.type_name for g in dae.groups].index("R")]
    y, yp = rng.normal(size=dae.n), rng.normal(size=dae.n)
    F = dae.residual(0.4, y, yp)
    tree = g.kernel.float_defs["residual"]
    changed = ast.parse(ast.unparse(tree))
    changed.body[0].body.insert(0, ast.parse(odd).body[0])
    kept = g.kernel.float_defs
    g.kernel.float_defs = {**kept, "residual": changed.body[0]}
    try:  # (the kernel is the process's one for resistors: put it back)
        src = residual_source(dae)
        assert src.count("res") == g.N + 1  # (the def line's name, and one call per resistor)
        dae._flat_fns = {}
        np.testing.assert_allclose(dae.residual(0.4, y, yp), F, **ROUNDOFF)
    finally:
        g.kernel.float_defs = kept


def test_the_dense_jacobians_are_the_sparse_ones(rng):
    dae = drive_train().compile()
    assert dae._flat("jacobians") is not None
    y, yp = rng.normal(size=dae.n), rng.normal(size=dae.n)
    for dense, sparse in zip(dae.jacobians_dense(0.4, y, yp), dae.jacobians(0.4, y, yp)):
        assert dense.flags.c_contiguous
        np.testing.assert_allclose(dense, sparse.toarray(), **ROUNDOFF)
    dae._flat_fns = {"jacobians": None}
    for dense, sparse in zip(dae.jacobians_dense(0.4, y, yp), dae.jacobians(0.4, y, yp)):
        np.testing.assert_array_equal(dense, sparse.toarray())  # (the sparse ones made dense: identical)
