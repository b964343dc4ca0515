"""Components hand the corners of their inputs to the solver: Component.stop_times -> CompiledDAE.stop_times."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from bondflow import Component, Model, ModelError, Param, Power
from bondflow.elements import C, R
from bondflow.junctions import One
from bondflow.solver import solve


class KinkSource(Component):
    """An effort that rises with slope k until tk, then stays: a corner at tk.

    Ports: port (generic power port).
    Parameters: k [{port.e}/s] = 1 (slope); tk [s] = 0.3 (the corner).
    States: none.
    Effects: none.
    Equations: port.e = k min(t, tk).
    """

    ports = (Power("port"),)
    parameters = (Param("k", "{port.e}/s", 1.0, "slope"), Param("tk", "s", 0.3, "corner"))

    def equations(self, s):
        return [s.port.e - s.k * sympy.Min(s.t, s.tk)]

    def stop_times(self, p, t0, t_end):
        return [p["tk"], p["tk"] + 10.0]  # the second lies beyond every run here: left out


def _rc() -> Model:
    m = Model("kink")
    j = m.add("j", One())
    m.add("src", KinkSource(domain="electrical"))
    m.add("r", R(R=1.0))
    m.add("c", C(C=0.1))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    return m


def test_the_compiled_dae_gathers_its_components_stop_times_with_current_parameters():
    dae = _rc().compile()
    assert dae.stop_times(0.0, 1.0) == [0.3]
    assert dae.stop_times(0.3, 1.0) == []  # (t0, t_end]: the start itself is no stop
    dae.set_param("src.tk", 0.55)
    assert dae.stop_times(0.0, 1.0) == [0.55]
    reduced = _rc().compile(eliminate=True)
    assert reduced.stop_times(0.0, 1.0) == [0.3]


def test_the_solver_lands_on_the_corner_and_the_solution_matches_the_closed_form():
    """RC driven by e = k min(t, tk): q(t) = C k (t - tau (1 - exp(-t/tau))) up to tk, tau = RC; then
    an exponential approach to C k tk. A step that lands on the corner keeps the error at rtol."""
    dae = _rc().compile()
    res = solve(dae, 1.0, rtol=1e-8, atol=1e-12)
    assert res.status == "success", res.message
    assert res.stats["stops"] == 1
    assert np.any(res.t == 0.3)  # a step ends exactly there
    tau, k, tk, Cv = 0.1, 1.0, 0.3, 0.1
    t = res.t
    q1 = Cv * k * (t - tau * (1 - np.exp(-t / tau)))
    qk = Cv * k * (tk - tau * (1 - np.exp(-tk / tau)))
    q2 = Cv * k * tk + (qk - Cv * k * tk) * np.exp(-(t - tk) / tau)
    q = np.where(t <= tk, q1, q2)
    assert np.abs(res["c.q"] - q).max() < 1e-9


def test_a_stop_time_that_is_not_finite_is_named():
    class Bad(KinkSource):
        def stop_times(self, p, t0, t_end):
            return [float("nan")]

    m = Model("bad")
    m.add("src", Bad(domain="electrical"))
    m.add("r", R(R=1.0))
    m.connect(m.src.port, m.r.port)
    with pytest.raises(ModelError, match=r"src: stop_times gave nan"):
        m.compile().stop_times(0.0, 1.0)


def test_scene_tstops_reach_the_solver(tmp_path):
    import bondflow.scenes

    scene = bondflow.scenes.loads("""
[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
j = { type = "One" }
r = { type = "R", R = "1 ohm" }
c = { type = "C", C = "0.1 F" }

[connections]
bonds = ["src.port -> j", "j -> r.port", "j -> c.port"]

[simulation]
t_end = "1 s"
tstops = ["250 ms", 0.5]
""")
    result = scene.run()
    assert result.status == "success"
    assert result.results.stats["stops"] == 2
    assert np.any(result.results.t == 0.25) and np.any(result.results.t == 0.5)
    bad = bondflow.scenes.loads("""
[components]
src = { type = "SE", E = "1 V", domain = "electrical" }
r = { type = "R", R = "1 ohm" }
[connections]
bonds = ["src.port -> r.port"]
[simulation]
t_end = "1 s"
tstops = ["2 s"]
""")
    with pytest.raises(bondflow.scenes.SceneError, match=r"<scene>:9: tstops must lie within \[t0, t_end\] = \[0, 1\] s, got 2 s"):
        bad.run()
