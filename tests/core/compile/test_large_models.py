"""Large models (slow): the RC ladder of 100,000 cells through the default compile, and a 10,000-cell flat
scene against the same model built in Python."""

from __future__ import annotations

import pytest

from bondflow.compile.eliminate import ReducedDAE
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

#: the reference problems' RC ladder at N = 1,000, t = 10 s: v1 (the first capacitor's voltage; it changes by
#: under 1e-8 beyond N = 1,000, the far stages moving too little to matter)
V1 = 0.27766133628739154


@pytest.mark.slow
def test_a_ladder_of_100000_cells_is_reduced_and_solved():
    dae = rc_ladder_model(100_000).compile()
    assert isinstance(dae, ReducedDAE) and dae.n == 100_001
    assert dae.stats["elimination"]["eliminated"] == 400_000
    res = dae.simulate(10.0, rtol=1e-8, atol=1e-10, t_eval=[10.0])
    assert res.status == "success"
    assert res["c1.port.e"][-1] == pytest.approx(V1, abs=1e-6)
    assert res["c1.port.e"][-1] == pytest.approx(res["c1.q"][-1], abs=1e-12)  # (C = 1 F)


@pytest.mark.slow
def test_a_flat_scene_of_10000_cells_compiles_and_runs_as_the_python_model():
    import bondflow.scenes as scenes
    from benchmarks.scaling import flat_scene

    scene = scenes.loads(flat_scene(10_000))
    result = scene.run()
    python = rc_ladder_model(10_000).compile().simulate(10.0, rtol=1e-6, atol=1e-8, t_eval=[10.0])
    assert result.status == "success" and scene.dae.n == 10_001
    assert result["c1.port.e"][-1] == pytest.approx(float(python["c1.port.e"][-1]), abs=1e-12)
    assert result["c1.port.e"][-1] == pytest.approx(V1, abs=1e-4)
