"""The ladder built from elementary components reproduces the published values."""

import numpy as np
import pytest

from bondflow.solver import solve
from bondflow_testset.rc_ladder import RC_LADDER_REFERENCES
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model


def test_rc_ladder_ten_stages_matches_reference():
    dae = rc_ladder_model(10).compile()
    assert dae.index == 1 and (dae.kinds == 0).sum() == 10
    res = solve(dae, 10.0, rtol=1e-9, atol=1e-11)
    assert res.status == "success", res.message
    idx, ref = RC_LADDER_REFERENCES[10]
    got = [res[f"c{i + 1}.port.e"][-1] for i in idx]
    # tolerance: 1e-9 relative is requested; the global error of BDF is a few times that
    assert got == pytest.approx(ref, rel=2e-6)


def test_rc_ladder_parameters_change_without_rebuild():
    dae = rc_ladder_model(3).compile()
    dae.set_param("r2.R", "2 ohm")
    dae.set_param("c3.C", 0.5)
    assert dae.param("r2.R") == 2.0 and dae.param("c3.C") == 0.5
    res = solve(dae, 1.0, rtol=1e-8, atol=1e-10)
    # linear check: the capacitor's law holds with the changed value along the run
    q3, v3 = res["c3.q"], res["c3.port.e"]
    assert np.allclose(v3, q3 / 0.5, rtol=1e-6, atol=1e-9)
