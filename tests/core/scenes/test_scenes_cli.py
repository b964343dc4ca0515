"""``bondflow check`` and ``bondflow describe``: what they print about a valid scene."""

from __future__ import annotations

from bondflow.cli import main

from .conftest import RC

LEAKY = RC.replace('c = { type = "C", C = "1 uF" }',
                   'c = { type = "LeakyC", C = "1 uF", R_leak = "1 Mohm", effects = ["leakage"] }\n'
                   'c2 = { type = "LeakyC", C = "2 uF" }').replace('"loop -> c.port"]', '"loop -> c.port", '
                                                                   '"loop -> c2.port"]')


def test_check_prints_a_summary(write, capsys):
    assert main(["check", str(write(RC, "rc.toml"))]) == 0
    out = capsys.readouterr().out
    assert "ok: " in out and "4 components, 5 unknowns (1 differential, 4 algebraic, 0 index-2)" in out
    assert "structural index 1" in out


def test_describe_lists_components_effects_plugins_variables_and_equations(leaky_plugin, write, capsys):
    assert main(["describe", str(write(LEAKY, "leaky.toml"))]) == 0
    out = capsys.readouterr().out
    assert "plugins providing its components: bondflow " in out and "bondflow-scenetest 1.0" in out
    lines = out.splitlines()
    row_c = next(ln for ln in lines if ln.strip().startswith("c ") and "LeakyC" in ln)
    row_c2 = next(ln for ln in lines if ln.strip().startswith("c2 "))
    assert "effects on: leakage; off: -" in row_c
    assert "effects on: -; off: leakage" in row_c2
    assert "differential (2): c.q [C], c2.q [C]" in out
    assert "c.i_leak [A]" in out and "c2.i_leak" not in out
    assert "8 unknowns, 8 equations, structural index 1" in out
    # the equations of c, in its own names, and which are differential
    block = out[out.index("  c (LeakyC):"):out.index("  c2 (LeakyC):")].splitlines()[1:]
    assert len(block) == 3
    assert any("q'" in ln and "i_leak" in ln and "port.f" in ln and ln.endswith("(differential)") for ln in block)
    assert any("i_leak - port.e/R_leak = 0  (algebraic)" in ln for ln in block)
    block2 = out[out.index("  c2 (LeakyC):"):out.index("  loop (One):")].splitlines()[1:]
    assert len(block2) == 2 and not any("i_leak" in ln for ln in block2)
    assert "  loop (One):" in out and "One-junction balance" in out


def test_describe_limit(write, capsys):
    assert main(["describe", str(write(RC, "rc.toml")), "--limit", "2"]) == 0
    out = capsys.readouterr().out
    assert "... 3 more equations" in out and "(2 more)" in out
