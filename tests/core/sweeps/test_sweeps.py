"""Sweeps: the grammar, every value checked before anything runs, compile once, members equal separate runs,
failures recorded, outputs that resume, pandas / xarray, the plot."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import bondflow.compile as compile_pkg
import bondflow.scenes as scenes
from bondflow.cli import main
from bondflow.scenes import SceneError
from bondflow.sweeps import SweepError, Where, parse_vary
from bondflow.sweeps.members import sample_unit_cube

ROOT = Path(__file__).resolve().parents[3]
MOTOR = ROOT / "examples" / "dc_motor.toml"

RC = """
[scene]
name = "rc"
[components]
source = { type = "SE", E = "5 V", domain = "electrical" }
loop = { type = "One" }
r = { type = "R", R = "1 kohm" }
c = { type = "C", C = "1 uF" }
[connections]
bonds = ["source.port -> loop", "loop -> r.port", "loop -> c.port"]
[simulation]
t_end = "5 ms"
rtol = 1e-8
atol = 1e-14
points = 51
[outputs]
record = ["c.q", "r.port.f"]
expressions = { v_c = "c.q / c.C" }
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# ----- the grammar --------------------------------------------------------------------------------
def test_ranges_lists_and_distributions_are_read_with_their_units():
    w = Where("test")
    v = parse_vary("spring.k", "1 kN/m .. 100 kN/m, 21, log", w)
    assert v.kind == "range" and len(v.values) == 21
    mags = [q.to("N/m").magnitude for q in v.values]
    assert mags[0] == pytest.approx(1e3) and mags[-1] == pytest.approx(1e5) and mags[10] == pytest.approx(1e4)
    lin = parse_vary("r.R", "1 .. 3 kohm, 3", w)  # a bare end takes the other's unit
    assert [q.to("ohm").magnitude for q in lin.values] == pytest.approx([1e3, 2e3, 3e3])
    assert parse_vary("r.R", "1 kohm, 2 kohm, 3000", w).values == ["1 kohm", "2 kohm", 3000.0]
    assert parse_vary("r.R", ["1 kohm", 2.0], w).values == ["1 kohm", 2.0]
    n = parse_vary("r.R", "normal 5 %", w).random
    assert (n.dist, n.spread, n.relative, n.center) == ("normal", pytest.approx(0.05), True, None)
    u = parse_vary("r.R", "uniform 8 kohm .. 10 kohm", w).random
    assert u.dist == "uniform" and u.low.to("ohm").magnitude == 8e3 and u.high.to("ohm").magnitude == 1e4
    c = parse_vary("r.R", "normal 10 kohm +- 50 ohm", w).random
    assert not c.relative and c.center.to("ohm").magnitude == 1e4 and c.spread.to("ohm").magnitude == 50
    for bad, said in (("1 .. 2, x", "count"), ("1 .. 2, 1", ">= 2"), ("-1 .. 2, 3, log", "one sign"),
                      ("lognormal 50 ohm", "relative"), ("gaussian 5 %", "unknown distribution")):
        with pytest.raises(SweepError, match=said):
            parse_vary("r.R", bad, w)


@pytest.mark.parametrize("sampling", ["random", "lhs", "sobol"])
def test_unit_cube_samples_are_reproducible_and_inside(sampling):
    a = sample_unit_cube(64, 3, sampling, 7)
    b = sample_unit_cube(64, 3, sampling, 7)
    assert a.shape == (64, 3) and np.array_equal(a, b) and (a > 0).all() and (a < 1).all()
    if sampling == "lhs":  # one point in each of the 64 strata of every coordinate
        assert all(sorted(np.floor(a[:, k] * 64).astype(int).tolist()) == list(range(64)) for k in range(3))
    assert not np.array_equal(a, sample_unit_cube(64, 3, sampling, 8))


# ----- checked before anything runs -----------------------------------------------------------------
def test_a_value_out_of_bounds_in_the_scene_is_an_error_at_its_line(tmp_path, monkeypatch):
    ran = []
    monkeypatch.setattr("bondflow.sweeps.run.Executor.run", lambda *a: ran.append(a), raising=False)
    text = RC + '\n[sweep.vary]\n"r.R" = ["1 kohm", "-2 kohm"]\n'
    scene = scenes.load(write(tmp_path, text))
    line = text.splitlines().index('"r.R" = ["1 kohm", "-2 kohm"]') + 1
    with pytest.raises(SceneError) as exc:
        scene.sweep(executor="serial")
    assert exc.value.line == line
    assert "value 2 of 2 ('-2 kohm')" in str(exc.value) and "expected R >= 0" in str(exc.value)
    assert not ran


def test_a_value_of_the_wrong_unit_and_an_unknown_path_are_errors_naming_where(tmp_path):
    scene = scenes.loads(RC, file="rc.toml")
    with pytest.raises(SceneError, match=r"Scene.sweep: 'r.R'.*value 2 of 2 \('1 uF'\).*expected units of V/A"):
        scene.sweep({"r.R": ["1 kohm", "1 uF"]}, executor="serial")
    with pytest.raises(SceneError, match=r"no component 'rr'.*did you mean 'r'"):
        scene.sweep({"rr.R": [1.0]}, executor="serial")
    with pytest.raises(SceneError, match=r"has no parameter or state 'RR'"):
        scene.sweep({"r.RR": [1.0]}, executor="serial")
    with pytest.raises(SceneError, match="need a number of samples"):
        scene.sweep({"r.R": "normal 5 %"}, executor="serial")
    with pytest.raises(SceneError, match="as many values each"):
        scene.sweep({"r.R": [1e3, 2e3], "c.C": [1e-6]}, mode="zip", executor="serial")
    with pytest.raises(SceneError, match="neither a recorded output nor a variable"):
        scene.sweep({"r.R": [1e3]}, summary=["max(nothing.here)"], executor="serial")


def test_a_random_draw_outside_the_bounds_is_a_failed_member_that_is_not_run():
    scene = scenes.loads(RC, file="rc.toml")
    res = scene.sweep({"c.C": "normal 1 uF +- 1 uF"}, samples=40, seed=1, executor="serial")
    bad = [i for i in range(40) if res["c.C"][i] <= 0]
    assert bad and all(res.status[i] == "failed" for i in bad) and res.steps[bad].sum() == 0
    assert "not run: Scene.sweep: 'c.C': sample" in res.message[bad[0]] and "expected C > 0" in res.message[bad[0]]
    assert all(res.status[i] == "success" for i in range(40) if i not in bad)


def test_the_command_line_names_the_option(tmp_path, capsys):
    p = write(tmp_path, RC)
    assert main(["sweep", str(p), "--vary", "r.R=1 kohm, -1 kohm", "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {p}: --vary r.R=1 kohm, -1 kohm: value 2 of 2") and "R >= 0" in err
    assert main(["sweep", str(p), "--vary", "r.R=normal 5 %", "--samples", "0", "-q"]) == 2
    assert main(["sweep", str(p), "-q"]) == 2
    assert "nothing to sweep" in capsys.readouterr().err


# ----- compile once, members equal separate runs ---------------------------------------------------------
def test_fifty_members_compile_once_and_each_equals_its_own_run(tmp_path, monkeypatch, capsys):
    calls = []
    real = compile_pkg.compile_model

    def counting(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(compile_pkg, "compile_model", counting)
    scene = scenes.load(MOTOR)
    res = scene.sweep({"Ra.R": "0.5 ohm .. 3 ohm, 10", "La.I": "5 mH .. 25 mH, 5"}, executor="serial", batch="off",
                      summary={"w": "final(J.port.f)", "i_peak": "peak(La.port.f)", "t_peak": "tmax(La.port.f)"})
    assert len(res) == 50 and res.counts == {"success": 50} and len(calls) == 1 and res.compiles == 1
    # three members against `bondflow run --set` (a process of its own would compile again: here in this one)
    for i in (0, 23, 49):
        R, L = (float(x) for x in res.values[i])
        out = tmp_path / f"run{i}"
        assert main(["run", str(MOTOR), "--set", f"Ra.R={R!r}", "--set", f"La.I={L!r}", "-o", str(out), "-q",
                     "--no-plot"]) == 0
        data = np.load(out / "dc_motor.npz")
        assert res["w"][i] == pytest.approx(data["J.port.f"][-1], rel=1e-6)
        assert res["i_peak"][i] == pytest.approx(np.max(np.abs(data["La.port.f"])), rel=1e-6)
        assert res["t_peak"][i] == pytest.approx(data["t"][np.argmax(data["La.port.f"])], abs=1e-9)
    capsys.readouterr()


def test_batched_members_equal_unbatched_ones_to_tolerance():
    scene = scenes.load(MOTOR)
    kw = dict(vary={"Ra.R": "0.5 ohm .. 3 ohm, 12"}, executor="serial", summary=["final(J.port.f)",
                                                                                  "peak(La.port.f)"])
    one = scene.sweep(kw["vary"], executor="serial", summary=kw["summary"], batch="off")
    batched = scene.sweep(kw["vary"], executor="serial", summary=kw["summary"], batch="on")
    assert set(batched.stepper) == {"batch"} and set(one.stepper) == {"specialised"}
    np.testing.assert_allclose(batched.summary, one.summary, rtol=2e-5)


def test_a_sweep_over_an_effect_compiles_once_per_variant(leaky_1k, tmp_path, monkeypatch):
    calls = []
    real = compile_pkg.compile_model
    monkeypatch.setattr(compile_pkg, "compile_model", lambda *a, **k: (calls.append(1), real(*a, **k))[1])
    text = """
[components]
source = { type = "SE", E = "1 V", domain = "electrical" }
loop = { type = "One" }
r = { type = "R", R = "1 kohm" }
cap = { type = "LeakyC1k", C = "1 uF" }
[connections]
bonds = ["source.port -> loop", "loop -> r.port", "loop -> cap.port"]
[simulation]
t_end = "20 ms"
points = 21
[outputs]
record = ["cap.port.e"]
[sweep]
summary = ["final(cap.port.e)"]
[sweep.vary]
"r.R" = ["1 kohm", "2 kohm", "3 kohm"]
[sweep.variants]
tight = { off = ["leakage"] }
leaky = { on = ["leakage"] }
"""
    res = scenes.load(write(tmp_path, text)).sweep(executor="serial")
    assert len(res) == 6 and len(calls) == 3  # the scene, then each variant
    v = res["final(cap.port.e)"]
    tight = [i for i in range(6) if res.variant[i] == "tight"]
    leaky = [i for i in range(6) if res.variant[i] == "leaky"]
    R = np.array([1e3, 2e3, 3e3])
    np.testing.assert_allclose(v[tight], 1 - np.exp(-20e-3 / (R * 1e-6)), atol=1e-5)  # charging to the source's 1 V
    tau = R * 1e3 / (R + 1e3) * 1e-6  # the leaky one to the divider's voltage, through R || R_leak
    np.testing.assert_allclose(v[leaky], 1e3 / (R + 1e3) * (1 - np.exp(-20e-3 / tau)), atol=1e-5)
    with pytest.raises(SceneError, match=r"\[sweep.variants\] bad.*offered by no component"):
        scenes.loads(text + 'bad = { on = ["nothing"] }\n', file="v.toml").sweep(executor="serial")


SPLIT = """
# a source charging C through r1 and a node r2 || r3: r2 = 0 is an ideal short across the node
[components]
source = { type = "SE", E = "5 V", domain = "electrical" }
loop = { type = "One" }
r1 = { type = "R", R = "1 kohm" }
c = { type = "C", C = "1 uF" }
node = { type = "Zero" }
r2 = { type = "R", R = "1 kohm" }
r3 = { type = "R", R = "1 kohm" }
[connections]
bonds = ["source.port -> loop", "loop -> r1.port", "loop -> c.port", "loop -> node", "node -> r2.port",
         "node -> r3.port"]
[simulation]
t_end = "10 ms"
rtol = 1e-8
atol = 1e-14
points = 21
[outputs]
record = ["c.q", "r3.port.f"]
"""


def test_a_member_whose_values_take_away_a_pivot_recompiles_its_variant(monkeypatch):
    """With elimination the compiler solves r2's law for r2's current (coefficient R2): at R2 = 0 that pivot is
    gone, so that member's model is compiled again at its values; the others keep the one compile."""
    calls = []
    real = compile_pkg.compile_model
    monkeypatch.setattr(compile_pkg, "compile_model", lambda *a, **k: (calls.append(k), real(*a, **k))[1])
    scene = scenes.loads(SPLIT, file="split.toml")
    res = scene.sweep({"r2.R": ["2 kohm", "0 ohm", "1 kohm", "500 ohm"]}, eliminate=True, executor="serial",
                      summary=["final(c.q)", "final(r3.port.f)"])
    assert res.counts == {"success": 4}
    assert len(calls) == 2 and all(k.get("eliminate") for k in calls)  # the scene, and the member at R2 = 0
    assert scenes.loads(SPLIT).compile(eliminate=True).n < scenes.loads(SPLIT).compile().n  # (it does eliminate)
    for i, R2 in enumerate((2e3, 0.0, 1e3, 500.0)):
        full = scenes.loads(SPLIT, file="split.toml")
        full.spec.parameters["r2.R"] = (R2, ("--set",))
        r = full.run()
        assert res["final(c.q)"][i] == pytest.approx(r["c.q"][-1], rel=1e-6)
        assert res["final(r3.port.f)"][i] == pytest.approx(r["r3.port.f"][-1], rel=1e-5, abs=1e-12)
    assert res["final(r3.port.f)"][1] == pytest.approx(0.0, abs=1e-12)  # the short takes all the current


# ----- failures are recorded and the others go on ---------------------------------------------------------
def test_a_failing_member_is_recorded_with_its_message_and_parameters(tmp_path):
    scene = scenes.loads(RC.replace("points = 51", "points = 51\nmax_steps = 400"), file="rc.toml")
    # a time constant of 1 us takes ~640 steps over 5 ms at rtol 1e-8: over the limit; 1 ms takes ~190
    res = scene.sweep({"r.R": ["1 kohm", "1 ohm", "2 kohm"]}, executor="serial", out=tmp_path / "o", batch="off")
    assert res.status == ["success", "failed", "success"]
    assert "too many steps" in res.message[1] and math.isnan(res.summary[1, 0])
    rows = (tmp_path / "o" / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("member,variant,r.R [ohm],status,steps,wall_s [s],final(c.q) [C]")
    assert rows[2].startswith("1,,1.0,failed,") and "too many steps" in rows[2]
    assert json.loads((tmp_path / "o" / "manifest.json").read_text())["status"] == "failed"
    assert main(["sweep", str(write(tmp_path, RC.replace("points = 51", "points = 51\nmax_steps = 400"))),
                 "--vary", "r.R=1 kohm, 1 ohm", "--executor", "serial", "-o", str(tmp_path / "cli"), "-q"]) == 1


def test_a_member_over_its_timeout_fails_and_the_others_finish():
    scene = scenes.loads(RC, file="rc.toml")
    res = scene.sweep({"r.R": ["1 kohm", "2 kohm"]}, executor="serial", timeout="1 ns", batch="off")
    assert res.status == ["failed", "failed"] and all(m.startswith("timeout:") for m in res.message)
    ok = scene.sweep({"r.R": ["1 kohm", "2 kohm"]}, executor="serial", timeout="60 s", batch="off")
    assert ok.status == ["success", "success"]


# ----- outputs, resume ---------------------------------------------------------------------------------------
def test_outputs_and_a_rerun_that_resumes(tmp_path):
    out = tmp_path / "sw"
    scene = scenes.loads(RC, file="rc.toml")
    vary = {"r.R": ["1 kohm", "2 kohm", "4 kohm"], "c.C": ["1 uF", "2 uF"]}
    first = scene.sweep(vary, executor="serial", out=out, series=True, batch="off")
    assert first.counts == {"success": 6} and first.resumed == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "success" and manifest["complete"]
    assert {f["name"] for f in manifest["files"]} >= {"sweep.csv", "sweep.npz", "sweep.png"}
    assert len(list((out / "members").iterdir())) == 6
    member = json.loads((out / "members" / "000004" / "manifest.json").read_text())
    assert member["complete"] and member["values"] == {"r.R": 4000.0, "c.C": 1e-6}
    z = np.load(out / "sweep.npz")
    np.testing.assert_allclose(z["final(c.q)"], first["final(c.q)"], rtol=0)
    t, data = first.series(5)
    assert data.shape == (51, 3) and t[-1] == pytest.approx(5e-3)
    again = scenes.loads(RC, file="rc.toml").sweep(vary, executor="serial", out=out, series=True, batch="off")
    assert again.resumed == 6 and again.counts == {"success": 6}
    np.testing.assert_allclose(again.summary, first.summary, rtol=0)
    np.testing.assert_allclose(again.series(5)[1], data, rtol=0)  # read back from the member's files
    # another value: the members that did not change are skipped, the new ones run
    vary2 = {"r.R": ["1 kohm", "2 kohm", "8 kohm"], "c.C": ["1 uF", "2 uF"]}
    third = scenes.loads(RC, file="rc.toml").sweep(vary2, executor="serial", out=out, series=True, batch="off")
    assert third.resumed == 4
    assert (out / "previous").is_dir()  # the earlier summary moved aside


def test_pandas_and_xarray(tmp_path):
    pytest.importorskip("pandas")
    pytest.importorskip("xarray")
    scene = scenes.loads(RC, file="rc.toml")
    grid = scene.sweep({"r.R": ["1 kohm", "2 kohm", "4 kohm"], "c.C": ["1 uF", "2 uF"]}, executor="serial",
                       series=True)
    df = grid.to_pandas()
    assert list(df.columns[:3]) == ["variant", "r.R", "c.C"] and len(df) == 6
    assert df.attrs["units"]["r.R"] == "ohm"
    ds = grid.to_xarray()
    assert ds["final(c.q)"].dims == ("r.R", "c.C") and ds["c.q"].dims == ("r.R", "c.C", "time")
    np.testing.assert_allclose(ds["r.R"].values, [1e3, 2e3, 4e3])
    # the capacitor's final charge C * 5 V (1 - exp(-5 ms / RC))
    R, C = np.meshgrid([1e3, 2e3, 4e3], [1e-6, 2e-6], indexing="ij")
    np.testing.assert_allclose(ds["final(c.q)"].values, C * 5 * (1 - np.exp(-5e-3 / (R * C))), rtol=1e-6)
    mc = scene.sweep({"r.R": "normal 5 %", "c.C": "uniform 10 %"}, samples=16, sampling="lhs", seed=2,
                     executor="serial")
    ds2 = mc.to_xarray()
    assert ds2["final(c.q)"].dims == ("member",) and ds2["r.R"].dims == ("member",)
    assert abs(np.mean(mc["r.R"]) - 1e3) < 30 and 0.9e-6 <= mc["c.C"].min() < mc["c.C"].max() <= 1.1e-6


def test_the_plot_is_written_with_a_quantile_band_for_samples(tmp_path):
    pytest.importorskip("matplotlib")
    scene = scenes.loads(RC, file="rc.toml")
    res = scene.sweep({"r.R": ["1 kohm", "2 kohm", "4 kohm"], "c.C": "normal 10 %"}, samples=20, seed=1,
                      executor="serial", out=tmp_path / "mc")
    png = tmp_path / "mc" / "sweep.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert len(res) == 60


def test_check_checks_the_sweep_too(tmp_path, capsys):
    good = write(tmp_path, RC + '\n[sweep.vary]\n"r.R" = "1 kohm .. 2 kohm, 5"\n"c.C" = ["1 uF", "2 uF"]\n', "g.toml")
    assert main(["check", str(good)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("3 outputs, a sweep of 10 members")
    text = RC + '\n[sweep.vary]\n"r.R" = "1 kohm .. 2 kohm, 5"\n"c.C" = ["1 uF", "2 H"]\n'
    assert main(["check", str(write(tmp_path, text, "b.toml"))]) == 2
    err = capsys.readouterr().err
    line = text.splitlines().index('"c.C" = ["1 uF", "2 H"]') + 1
    assert err.startswith(f"error: {tmp_path / 'b.toml'}:{line}: [sweep.vary] 'c.C': value 2 of 2 ('2 H')")
    bad_key = RC + '\n[sweep]\nsample = 3\n'
    assert main(["check", str(write(tmp_path, bad_key, "k.toml"))]) == 2
    err = capsys.readouterr().err
    assert "k.toml:21: [sweep]: unknown key 'sample' (did you mean" in err and "samples" in err


def test_the_progress_line_counts_members_and_estimates_the_time_left():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    seen = []
    stream = Tty()
    from bondflow.sweeps import SweepProgress

    bar = SweepProgress(stream, delay=0.0, callback=lambda *a: seen.append(a))
    scene = scenes.loads(RC, file="rc.toml")
    scene.sweep({"r.R": ["1 kohm", "2 kohm", "3 kohm"]}, executor="serial", batch="off", progress=bar)
    bar.finish()
    assert [s[:3] for s in seen][-1] == (3, 0, 3) and seen[0][0] == 1 and math.isfinite(seen[0][3])
    assert "members 3/3 done, 0 failed" in stream.getvalue()


@pytest.mark.parametrize("batch", ["off", "on"])
def test_an_output_expression_reads_each_members_own_parameter(batch):
    scene = scenes.loads(RC, file="rc.toml")  # (v_c = c.q / c.C)
    res = scene.sweep({"c.C": ["1 uF", "2 uF", "4 uF"]}, summary=["final(v_c)"], executor="serial", batch=batch)
    C = np.array([1e-6, 2e-6, 4e-6])
    np.testing.assert_allclose(res["final(v_c)"], 5 * (1 - np.exp(-5e-3 / (1e3 * C))), rtol=1e-6)


@pytest.mark.slow
def test_a_registered_word_models_parameter_compiles_once_per_value(monkeypatch):
    """The beam's E goes to its ten elements when the beam is built: each value is a structural variant."""
    calls = []
    real = compile_pkg.compile_model
    monkeypatch.setattr(compile_pkg, "compile_model", lambda *a, **k: (calls.append(1), real(*a, **k))[1])
    scene = scenes.load(ROOT / "examples" / "rotating_beam" / "rotating_beam.toml")
    res = scene.sweep({"beam.E": ["69 GPa", "35 GPa"], "tip.m": ["85 g", "100 g"]}, executor="serial", t_end=0.3,
                      summary={"peak": "peak(tip_deflection)"})
    assert res.counts == {"success": 4} and len(calls) == 3 and res.compiles == 3
    assert res.units[res.paths.index("beam.E")] == "Pa" and res["beam.E"].tolist() == [69e9, 69e9, 35e9, 35e9]
    assert res["peak"][2] > 1.1 * res["peak"][0]  # a beam half as stiff deflects more
    with pytest.raises(SceneError, match=r"'beam.E': beam.e1: parameter 'E' = '-1 GPa'.*expected E > 0"):
        scene.sweep({"beam.E": ["69 GPa", "-1 GPa"]}, executor="serial", t_end=0.01)
