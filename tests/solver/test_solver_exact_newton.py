"""A linear time-invariant model (``constant_jacobian``): where the iteration matrix was made at the
current cj, one Newton iteration solves the corrector, and the run takes fewer iterations for the same
answer (the RC ladder against its reference values at t = 10, by Radau and BDF at rtol 1e-12)."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset.rc_ladder import RCLadder
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

NAMES = ("c1.port.e", "c2.port.e", "c10.port.e")  # the reference's v1, v2, v10


def _run(dae, rtol):
    res = solve(dae, 10.0, rtol=rtol, atol=rtol * 1e-2, t_eval=[10.0])
    assert res.success, res.message
    return res, np.array([res[name][-1] for name in NAMES])


@pytest.mark.parametrize("eliminate", [False, True])
@pytest.mark.parametrize("rtol", [1e-5, 1e-8])
def test_fewer_newton_iterations_for_the_same_answer(eliminate, rtol):
    ref = RCLadder(10).reference.y
    dae = rc_ladder_model(10).compile(eliminate=eliminate)
    assert dae.constant_jacobian
    res, got = _run(dae, rtol)
    dae.constant_jacobian = False  # the same model, its Newton iterations tested as for any other
    plain, got_plain = _run(dae, rtol)
    assert res.stats["newton_iters"] < plain.stats["newton_iters"]
    # the error against the published values stays within a bound proportional to the tolerance,
    # and the two runs agree to well inside it
    assert np.max(np.abs(got - ref) / np.abs(ref)) < 100 * rtol
    assert np.max(np.abs(got - got_plain) / np.abs(ref)) < 10 * rtol
