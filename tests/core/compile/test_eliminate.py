"""Explicit algebraic elimination (compile(eliminate=True)) against the full compiled DAE.

Every check compares the reduced DAE with the unreduced one of the same
model: Jacobians against finite differences, the solution of every variable
(kept or eliminated) at the same output times, classification and index.
"""

import numpy as np
import pytest

from bondflow import Model, ModelError, Zero
from bondflow.compile import eliminate as elim_mod
from bondflow.compile.eliminate import ReducedDAE
from bondflow.dae import ALGEBRAIC, CONSTRAINT, DIFFERENTIAL, INDEX2
from bondflow.elements import C, MSE, R, SF
from bondflow.signals import Step
from bondflow.solver import solve
from bondflow.testing import jacobian_error
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

from ..helpers import dc_motor, series_rlc
from .test_models import gear_train

TOL = dict(rtol=1e-9, atol=1e-11)


def solve_both(build, t_end, names, **kw):
    full, red = build().compile(), build().compile(eliminate=True)
    t_eval = np.linspace(0.0, t_end, 21)
    r1 = solve(full, t_end, t_eval=t_eval, **TOL, **kw)
    r2 = solve(red, t_end, t_eval=t_eval, **TOL, **kw)
    assert r1.status == "success" and r2.status == "success", (r1.message, r2.message)
    for nm in names:
        scale = max(1.0, np.abs(r1[nm]).max())
        assert np.abs(r1[nm] - r2[nm]).max() <= 1e-6 * scale, nm
    return full, red, r2


def test_rc_ladder_reduces_to_one_unknown_per_stage_plus_the_source(rng):
    N = 6
    full, red = rc_ladder_model(N).compile(), rc_ladder_model(N).compile(eliminate=True)
    assert isinstance(red, ReducedDAE)
    assert full.n == 5 * N + 1 and red.n == N + 1
    assert sorted(red.names) == sorted(["sine.y", *(f"c{k}.q" for k in range(1, N + 1))])
    assert red.index == 1
    assert (red.kinds == DIFFERENTIAL).sum() == N and (red.kinds == ALGEBRAIC).sum() == 1
    z, zp = rng.normal(size=red.n), rng.normal(size=red.n)
    assert jacobian_error(red, 0.3, z, zp) < 1e-7
    M = red.jacobian(0.3, z, zp, 7.0).toarray()
    # (dense and sparse assemble the same terms, possibly summed in another order: a few roundoffs)
    np.testing.assert_allclose(red.iteration_matrix_dense(0.3, z, zp, 7.0), M, rtol=1e-14, atol=1e-14)
    jy, jyp = red.jacobians(0.3, z, zp)
    assert np.allclose(M, (jy + 7.0 * jyp).toarray(), rtol=1e-14, atol=1e-14)
    # the substitution satisfies every eliminated (pivot) equation exactly, and the kept ones are the
    # full model's rows at the expanded point
    y = red.expand(z)
    yp = np.zeros(full.n)
    yp[red.plan.kept] = zp
    F = full.residual(0.3, y, yp)
    assert np.abs(F[red.plan.piv_r]).max() <= 1e-12 * max(1.0, np.abs(y).max())
    assert np.allclose(F[red.rows], red.residual(0.3, z, zp), rtol=0, atol=1e-14)


def test_rc_ladder_solution_and_eliminated_variables_match_the_full_model():
    names = ["c1.q", "c4.q", "c4.port.e", "r2.port.f", "r2.port.e", "src.port.f", "c2.port.f"]
    full, red, res = solve_both(lambda: rc_ladder_model(4), 10.0, names)
    # an eliminated variable read from the reduced unknowns by name, with its alias sign
    z = res.y[-1]
    assert red.value("r2.port.f", z) == pytest.approx(res["r2.port.f"][-1])
    assert red.value("r2.port.e", z) == pytest.approx(red.param("r2.R") * red.value("r2.port.f", z))


def test_series_rlc_and_dc_motor_match_the_full_model(rng):
    for build, names, t_end in ((series_rlc, ["c.q", "l.p", "r.port.f", "c.port.e", "src.port.f"], 3.0),
                                (dc_motor, ["La.p", "J.p", "gy.p2.e", "b.port.f", "Ra.port.e"], 0.5)):
        full, red, _ = solve_both(build, t_end, names)
        assert red.n < full.n and red.index == full.index
        assert jacobian_error(red, 0.0, rng.normal(size=red.n), rng.normal(size=red.n)) < 1e-7


def test_index_two_models_keep_their_structure():
    # rigid gear train: index 2 (the inertias' efforts are INDEX2); dependent capacitors
    full, red, _ = solve_both(lambda: gear_train(False), 2.0, ["J1.port.f", "J2.port.f", "tf.p2.e", "load.port.e"])
    assert red.index == 2 == full.index
    assert (red.kinds == INDEX2).sum() == (full.kinds == INDEX2).sum()
    assert (red.eq_kinds == CONSTRAINT).sum() == (full.eq_kinds == CONSTRAINT).sum()

    def cc():
        m = Model("cc")
        z = m.add("z", Zero(domain="electrical"))
        m.add("src", SF(F=1.0))
        m.add("c1", C(C=1.0))
        m.add("c2", C(C=2.0))
        m.add("r", R(R=2.0))
        m.connect(m.src.port, z)
        for x in ("c1", "c2", "r"):
            m.connect(z, m[x].port)
        return m

    solve_both(cc, 3.0, ["c1.q", "c2.q", "c1.port.e", "r.port.f"])


def test_lookup_names_owners_and_description():
    red = rc_ladder_model(3).compile(eliminate=True)
    i, s = red.lookup("c2.q")
    assert red.names[i] == "c2.q" and s == 1
    with pytest.raises(KeyError, match="eliminated"):
        red.lookup("r2.port.f")
    with pytest.raises(KeyError, match="no variable"):
        solve(red, 1.0)["r2.prot.f"]
    owners = [red.equation_owner(r) for r in range(red.n)]
    assert sum(o.startswith("c") and "der_q" in o for o in owners) == 3 and any(o.startswith("sine") for o in owners)
    assert "eliminated by substitution" in red.describe()


def test_set_param_updates_the_substitution():
    def build():
        return rc_ladder_model(3)

    full, red = build().compile(), build().compile(eliminate=True)
    for d in (full, red):
        d.set_param("r2.R", "4 ohm")
    t_eval = np.linspace(0, 5, 11)
    r1, r2 = (solve(d, 5.0, t_eval=t_eval, **TOL) for d in (full, red))
    for nm in ("c2.q", "c3.q", "r2.port.e", "r3.port.f"):
        assert np.abs(r1[nm] - r2[nm]).max() < 1e-7, nm
    assert red.param("r2.R") == 4.0


def test_a_parameter_that_removes_a_pivot_is_a_clear_error():
    red = rc_ladder_model(3).compile(eliminate=True)
    with pytest.raises(ModelError, match="lost their pivot"):
        red.set_param("r2.R", 0.0)  # the resistor's law was solved for its current: f = e / R


def test_variables_of_components_with_events_are_kept():
    def build():
        m = Model("stepped")
        m.add("step", Step(height=2.0, t0=0.5))
        m.add("src", MSE(domain="electrical"))
        m.add("r", R(R=1.0))
        m.add("c", C(C=1.0))
        z = m.add("z", Zero())
        m.connect(m.step.y, m.src.u)
        m.connect(m.src.port, z)
        m.connect(z, m.r.port)
        m.connect(z, m.c.port)
        return m

    full, red, res = solve_both(build, 2.0, ["c.q", "r.port.f", "src.port.e"])
    red.lookup("step.y")  # the step's output (its event switches it) stays an unknown
    assert res.stats["events"] == 1


def test_a_fill_cap_keeps_variables_instead(monkeypatch, rng):
    monkeypatch.setattr(elim_mod, "MAX_FILL", 1)
    red = rc_ladder_model(5).compile(eliminate=True)
    assert 6 < red.n < 26
    assert jacobian_error(red, 0.0, rng.normal(size=red.n), rng.normal(size=red.n)) < 1e-7
    monkeypatch.undo()
    full = rc_ladder_model(5).compile()
    t_eval = np.linspace(0, 10, 11)
    r1, r2 = solve(full, 10.0, t_eval=t_eval, **TOL), solve(red, 10.0, t_eval=t_eval, **TOL)
    for nm in ("c5.q", "r1.port.f", "c3.port.e"):
        assert np.abs(r1[nm] - r2[nm]).max() < 1e-7, nm


def test_a_reduced_dae_pickles_and_solves_the_same():
    import pickle

    red = rc_ladder_model(4).compile(eliminate=True)
    again = pickle.loads(pickle.dumps(red))
    t_eval = np.linspace(0, 5, 6)
    r1, r2 = solve(red, 5.0, t_eval=t_eval), solve(again, 5.0, t_eval=t_eval)
    # (the same code on the same values in one process: identical)
    assert np.array_equal(r1.y, r2.y)
    assert np.array_equal(r1["r3.port.f"], r2["r3.port.f"])


# ----- the compiler's choice (eliminate="auto", the default) ----------------------------------------------
def test_a_small_model_keeps_every_unknown_and_says_why():
    dae = rc_ladder_model(29).compile()  # 146 unknowns: at most AUTO_MIN_N
    assert not isinstance(dae, ReducedDAE) and dae.n == 146
    choice = dae.stats["elimination"]
    assert choice["mode"] == "auto" and not choice["chosen"] and choice["unknowns"] == 146
    assert "at most 150" in choice["reason"]
    assert "elimination: none: 146 unknowns" in dae.describe()
    assert set(dae.stats["passes"]) == {"flatten", "aliases", "kernels", "assembly", "structure", "elimination"}
    assert all(t >= 0.0 for t in dae.stats["passes"].values())


def test_above_the_dense_size_the_ladder_is_reduced_and_reads_every_name():
    dae = rc_ladder_model(30).compile()  # 151 unknowns
    assert isinstance(dae, ReducedDAE) and dae.n == 31
    choice = dae.stats["elimination"]
    assert choice["chosen"] and (choice["unknowns_full"], choice["unknowns"], choice["eliminated"]) == (151, 31, 120)
    assert choice["entries"] <= choice["entries_full"]
    assert choice["reason"].startswith("eliminated 120 of 151 unknowns")
    res = dae.simulate(10.0, rtol=1e-8, atol=1e-10, t_eval=[0.0, 10.0])
    assert res.stats["elimination"] is choice
    full = rc_ladder_model(30).compile(eliminate=False)
    ref = solve(full, 10.0, rtol=1e-8, atol=1e-10, t_eval=[0.0, 10.0])
    for name in ("c1.port.e", "r7.port.f", "s3.b1.e", "c30.q"):  # eliminated, eliminated, an alias, kept
        assert res[name][-1] == pytest.approx(ref[name][-1], abs=1e-7), name


def test_a_capacitor_voltage_that_would_lose_its_error_control_is_kept():
    """1 uF: q / C amplifies the charge's error 1e6-fold, beyond GAIN_MAX: the voltages stay unknowns under
    the default rule (eliminate=True takes them too)."""
    auto = rc_ladder_model(40, R_ohm=1e3, C_farad=1e-6).compile()
    wholesale = rc_ladder_model(40, R_ohm=1e3, C_farad=1e-6).compile(eliminate=True)
    assert isinstance(auto, ReducedDAE) and auto.n == 2 * 40 + 1 and wholesale.n == 40 + 1
    assert "c7.port.e" in auto.names and "c7.port.e" not in wholesale.names
    # every row of the reduced model's substitution within the cap
    E = abs(auto.E).sum(axis=1).A.ravel()
    assert E.max() <= elim_mod.GAIN_MAX


def test_a_reduction_that_would_not_pay_is_not_taken(monkeypatch):
    monkeypatch.setattr(elim_mod, "AUTO_KEEP_FRACTION", 0.1)  # the ladder keeps 20 % of its unknowns
    dae = rc_ladder_model(40).compile()
    assert not isinstance(dae, ReducedDAE) and dae.n == 201
    assert "would not pay" in dae.stats["elimination"]["reason"]


def test_the_explicit_choices_and_a_bad_one():
    off = rc_ladder_model(40).compile(eliminate=False)
    assert off.n == 201 and off.stats["elimination"]["reason"] == "off (eliminate=False)"
    on = rc_ladder_model(5).compile(eliminate=True)
    assert on.n == 6 and on.stats["elimination"]["reason"].startswith("on (eliminate=True)")
    with pytest.raises(ValueError, match="eliminate must be True, False or 'auto'"):
        rc_ladder_model(5).compile(eliminate="yes")


def ladder_scene(n: int = 40):
    """A flat scene of an RC ladder of ``n`` cells on a 1 V source (above 150 unknowns from n = 30)."""
    import bondflow.scenes as scenes

    lines = ['[components]', 'src = { type = "SE", E = "1 V", domain = "electrical" }', 'n0 = { type = "Zero" }']
    bonds = ['"src.port -> n0"']
    for k in range(1, n + 1):
        lines += [f's{k} = {{ type = "One" }}', f'r{k} = {{ type = "R", R = 1.0 }}', f'n{k} = {{ type = "Zero" }}',
                  f'c{k} = {{ type = "C", C = 1.0 }}']
        bonds += [f'"n{k - 1} -> s{k}"', f'"s{k} -> r{k}.port"', f'"s{k} -> n{k}"', f'"n{k} -> c{k}.port"']
    lines += ["[connections]", f"bonds = [{', '.join(bonds)}]", "[simulation]", 't_end = "2 s"', "rtol = 1e-8",
              "atol = 1e-10", "points = 5", "[outputs]", 'record = ["c1.port.e", "r2.port.f", "c3.q"]',
              'expressions = { P1 = "r1.port.e * r1.port.f" }']
    return scenes.loads("\n".join(lines) + "\n")


def test_a_reduced_scene_records_and_computes_eliminated_variables():
    scene = ladder_scene()
    result = scene.run()
    assert isinstance(scene.dae, ReducedDAE) and result.status == "success"
    assert [c.unit for c in scene.outputs().columns] == ["V", "A", "C", "W"]
    ref = solve(scene.build().compile(eliminate=False), 2.0, rtol=1e-8, atol=1e-10, t_eval=result.t)
    for name in ("c1.port.e", "r2.port.f", "c3.q"):
        assert np.abs(result[name] - ref[name]).max() < 1e-7, name
    assert np.abs(result["P1"] - ref["r1.port.e"] * ref["r1.port.f"]).max() < 1e-7


def test_linearising_a_reduced_scene_takes_its_outputs_in_the_full_model():
    from bondflow.analysis import linearize

    scene = ladder_scene()
    scene.compile()
    assert isinstance(scene.dae, ReducedDAE)
    lin = linearize(scene, inputs=["src"], outputs=["c1.port.e", "P1"], at="steady")
    assert lin.C.shape == (2, scene.dae.full.n)
    # at rest every capacitor holds the source's voltage: a gain of 1 from E to c1's voltage at low frequency
    fr = lin.state_space().frequency_response([1e-6])
    assert abs(fr.response("c1.port.e")[0]) == pytest.approx(1.0, rel=1e-6)
