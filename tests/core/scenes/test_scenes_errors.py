"""Bad scenes: each error names the file and line, what was expected and what was given; never a traceback.

Each case runs ``bondflow check`` in-process and checks the exit code (2) and the message; one test runs
them all through a subprocess and checks that no traceback is printed.
"""

from __future__ import annotations

import subprocess

import pytest

from bondflow.cli import main

from .conftest import PY, RC, subprocess_env

# (case, how to break the RC scene (old, new) or a whole text, expected line, fragments of the message)
CASES = [
    ("malformed_toml", ('bonds = ["src.port -> loop",', 'bonds = [["src.port -> loop",'), 10,
     ["malformed TOML: Unclosed array", "a bracket or brace opened on this line or above is not closed"]),
    ("unquoted_units", ('R = "1 kohm"', 'R = 1 kohm'), 4,
     ["malformed TOML", 'a value with units is a string: write "1 kohm" in quotes']),
    ("unknown_component", ('type = "R"', 'type = "Resistr"'), 4,
     ["unknown component type 'Resistr'", "expected a registered component name", "known: ", " C, "]),
    ("did_you_mean_component", ('type = "C"', 'type = "c"'), 5,
     ["unknown component type 'c' (did you mean 'C'?)"]),
    ("unknown_parameter", ('R = "1 kohm"', 'Rr = "1 kohm"'), 4,
     ["component 'r' (R): unknown parameter 'Rr' (did you mean 'R'?)", "it takes ['R']"]),
    ("wrong_units", ('R = "1 kohm"', 'R = "1 kg"'), 4,
     ["component 'r' (R): parameter R", "expected units of V/A", "got '1 kg'"]),
    ("wrong_units_fixed_unit", ('t_end = "5 ms"', 't_end = "5 V"'), 11,
     ["t_end", "expected units of s", "got '5 V'"]),
    ("unreadable_quantity", ('C = "1 uF"', 'C = "1 microfarrad"'), 5,
     ["component 'c' (C)", "cannot read '1 microfarrad' as a quantity"]),
    ("unknown_port", ('"loop -> r.port"', '"loop -> r.prt"'), 8,
     ["loop -> r.prt: component 'r' (R) has no port 'prt' (did you mean 'port'?)", "its ports are port"]),
    ("bond_to_missing_component", ('"loop -> c.port"', '"loop -> cap.port"'), 8,
     ["loop -> cap.port: no component or port 'cap' in the scene", "it has src, loop, r, c"]),
    ("bond_to_a_component_not_a_port", ('"loop -> c.port"', '"loop -> c"'), 8,
     ["'c' is a component, not a port; name one of its ports: c.port"]),
    ("malformed_bond", ('"loop -> c.port"', '"loop c.port"'), 8,
     ["expected \"FROM -> TO\"", "got 'loop c.port'"]),
    ("port_bonded_twice", ('"loop -> c.port"]', '"loop -> c.port", "loop -> r.port"]'), 8,
     ["port r.port is bonded twice"]),
    ("dangling_port", (', "loop -> c.port"', ''), 5,
     ["c.port is not connected"]),
    ("unknown_effect_scene", ("[simulation]", '[effects]\non = ["gravty"]\n\n[simulation]'), 11,
     ["[effects]: effect 'gravty' is offered by no component", "offer no effects"]),
    ("unknown_effect_component", ('C = "1 uF"', 'C = "1 uF", effects = ["leak"]'), 5,
     ["component 'c' (C): unknown effect 'leak'", "C offers no effects"]),
    ("unknown_table", ("[simulation]", "[simulaton]"), 10,
     ["unknown key 'simulaton'", "(did you mean 'simulation'?)"]),
    ("unknown_simulation_key", ("rtol = 1e-7", "rtoll = 1e-7"), 12,
     ["unknown key 'rtoll' in [simulation] (did you mean 'rtol'", "expected one of t_end, rtol"]),
    ("missing_type", ('r = { type = "R", R = "1 kohm" }', 'r = { R = "1 kohm" }'), 4,
     ["component 'r' has no 'type'"]),
    ("unknown_record", ("points = 51", 'points = 51\n\n[outputs]\nrecord = ["c.qq"]'), 17,
     ["record: no variable 'c.qq'", "(did you mean 'c.q'?)"]),
    ("bad_expression", ("points = 51", '[outputs]\nexpressions = { p = "r.port.e * foo" }'), 15,
     ["expression 'p': unknown name 'foo'"]),
    ("expression_units", ("points = 51", '[outputs]\nexpressions = { p = "r.port.e + r.port.f" }'), 15,
     ["expression 'p'", "mixes units"]),
    ("signal_in_bonds", None, 7, ["sine.y is a signal port; list it under [connections] signals"]),
    # parameter bounds (issue 25: negative R and C ran silently): the value as given, in SI, and the range
    ("negative_resistance", ('R = "1 kohm"', 'R = "-1 kohm"'), 4,
     ["component 'r' (R): parameter R = '-1 kohm' (-1000 ohm) is out of range: expected R >= 0 (resistance, in ohm)"]),
    ("negative_capacitance", ('C = "1 uF"', 'C = "-1 uF"'), 5,
     ["component 'c' (C): parameter C = '-1 uF' (-1e-06 F) is out of range: expected C > 0"]),
    ("zero_capacitance", ('C = "1 uF"', 'C = 0.0'), 5, ["parameter C = 0 F is out of range", "expected C > 0"]),
    ("infinite_parameter", ('R = "1 kohm"', 'R = inf'), 4,
     ["component 'r' (R): parameter R = inf", "is not a finite number; expected R >= 0, a finite value"]),
    ("nan_parameter", ('C = "1 uF"', 'C = "nan uF"'), 5, ["parameter C = 'nan uF'", "is not a finite number"]),
    ("infinite_initial_value", ('C = "1 uF"', 'C = "1 uF", q = "inf C"'), 5,
     ["component 'c' (C): initial value of q = 'inf C' is not a finite number"]),
]

SIGNAL_IN_BONDS = """\
[components]
sine = { type = "Sine" }
src = { type = "MSE", domain = "electrical" }
r = { type = "R" }

[connections]
bonds = ["sine.y -> src.u", "src.port -> r.port"]
"""


def text_of(case) -> str:
    name, change, _, _ = case
    if change is None:
        return SIGNAL_IN_BONDS
    old, new = change
    assert old in RC, name
    return RC.replace(old, new, 1)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_scene_message(case, write, capsys):
    name, _, line, fragments = case
    path = write(text_of(case), f"{name}.toml")
    code = main(["check", str(path)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith(f"error: {path}:{line}: "), err
    for frag in fragments:
        assert frag in err, (frag, err)
    assert "Traceback" not in err


def test_missing_parameter(leaky_plugin, write, capsys):
    text = RC.replace('type = "C", C = "1 uF"', 'type = "LeakyC", C = "1 uF", effects = ["leakage"]')
    path = write(text, "missing.toml")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}:5: component 'c' (LeakyC): parameter R_leak has no default and was not "
                          f"given (expected a value in V/A)"), err


def test_missing_file_and_bad_usage(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml: no such scene file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["run"])
    assert info.value.code == 2


def test_no_traceback_in_a_subprocess(tmp_path):
    paths = []
    for case in CASES:
        p = tmp_path / f"{case[0]}.toml"
        p.write_text(text_of(case), encoding="utf-8")
        paths.append(p)
    # one interpreter for all cases (start-up is the slow part), each through the real entry point
    script = ("import sys\nfrom bondflow.cli import main\ncodes = [main(['check', p]) for p in sys.argv[1:]]\n"
              "print('codes', codes)\n")
    proc = subprocess.run([PY, "-c", script, *map(str, paths)], capture_output=True, text=True,
                          env=subprocess_env(), timeout=300)
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout, proc.stderr
    assert f"codes {[2] * len(CASES)}" in proc.stdout, (proc.stdout, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error: ")]
    assert len(lines) == len(CASES)
    for case, p, ln in zip(CASES, paths, lines):
        assert ln.startswith(f"error: {p}:{case[2]}: "), ln


MORE = [
    ("unknown_domain", 'src = { type = "SE", E = "5 V", domain = "electric" }\nr = { type = "R" }\n'
                       '[connections]\nbonds = ["src.port -> r.port"]\n', 2,
     ["component 'src' (SE): unknown domain 'electric' (did you mean 'electrical'?)"]),
    ("signal_backwards", 'sine = { type = "Sine" }\nsrc = { type = "MSE", domain = "electrical" }\nr = { type = "R" }\n'
                         '[connections]\nbonds = ["src.port -> r.port"]\nsignals = ["src.u -> sine.y"]\n', 7,
     ["signal src.u -> sine.y: src.u is a signal input"]),
    ("node_of_two_domains", 'src = { type = "SE", E = "5 V", domain = "electrical" }\n'
                            'm = { type = "I", domain = "translational" }\n[connections]\n'
                            'nodes = { n = ["src.port", "m.port"] }\n', 5,
     ["node 'n': node() of ports of different domains ['electrical', 'translational']"]),
    ("word_model_parameter", '[models.S]\nparameters = { R = "1 ohm" }\nports = { p = "r.port" }\n'
                             '[models.S.components]\nr = { type = "R", R = "$Rx" }\n[components]\n'
                             'src = { type = "SE", E = "5 V", domain = "electrical" }\ns = { type = "S" }\n'
                             '[connections]\nbonds = ["src.port -> s.p"]\n', 5,
     ["word model S: component 'r': R: '$Rx': the word model has no parameter 'Rx' (did you mean 'R'?)"]),
    ("structurally_singular", 'a = { type = "SE", E = "5 V", domain = "electrical" }\n'
                              'b = { type = "SE", E = "3 V", domain = "electrical" }\nj = { type = "Zero" }\n'
                              'r = { type = "R" }\n[connections]\nbonds = ["a.port -> j", "b.port -> j", "j -> r.port"]\n',
     None, ["structurally singular", "two effort sources on one 0-junction"]),
]


@pytest.mark.parametrize("case", MORE, ids=[c[0] for c in MORE])
def test_more_bad_scenes(case, write, capsys):
    name, body, line, fragments = case
    path = write("[components]\n" + body if not body.startswith("[") else body, f"{name}.toml")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    if line is not None:
        assert err.startswith(f"error: {path}:{line}: "), err
    else:
        assert err.startswith(f"error: {path}:"), err
    for frag in fragments:
        assert frag in err, (frag, err)


@pytest.mark.parametrize("old, new, fragment", [
    ('I = "1 kg"', 'I = "-2 kg"', "component 'mass' (I): parameter I = '-2 kg' (-2 kg) is out of range: expected I > 0"),
    ('I = "1 kg"', 'I = "0 kg"', "parameter I = '0 kg' (0 kg) is out of range: expected I > 0"),
    ('R = "2 N*s/m"', 'R = "-2 N*s/m"', "component 'damper' (R): parameter R = '-2 N*s/m'"),
])
def test_a_non_physical_parameter_is_rejected_by_check_and_run(old, new, fragment, tmp_path, capsys):
    """Issue 25: ``I = "-2 kg"`` ran to "success" with x ~ -7e21 m; now both commands refuse it (exit 2)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[3] / "examples" / "mass_spring_damper.toml").read_text()
    assert old in text
    path = tmp_path / "msd.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    line = next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if new in ln)
    for argv in (["check", str(path)], ["run", str(path), "-o", str(tmp_path / "out"), "-q"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {path}:{line}: ") and fragment in err, err
    assert not (tmp_path / "out").exists()   # rejected before anything was written


SELF_DRIVEN = """\
[components]
src = { type = "MSE", domain = "electrical" }
sensor = { type = "EffortSensor" }
node = { type = "Zero" }
r = { type = "R", R = "1 kohm" }

[connections]
bonds = ["src.port -> node", "node -> r.port", "node -> sensor.port"]
signals = ["sensor.y -> src.u"]

[simulation]
t_end = "5 ms"
"""


@pytest.mark.parametrize("name, text, line, fragment", [
    ("t_end_overflows", RC.replace('t_end = "5 ms"', "t_end = 1e400"), 11, "t_end must be a finite time, got inf"),
    ("t_end_inf", RC.replace('t_end = "5 ms"', 't_end = "inf s"'), 11, "t_end must be a finite time, got 'inf s'"),
    ("t_end_nan", RC.replace('t_end = "5 ms"', "t_end = nan"), 11, "t_end must be a finite time"),
    ("max_step_zero", RC.replace("points = 51", 'max_step = "0 s"'), 14, "max_step must be positive"),
    ("max_step_negative", RC.replace("points = 51", "max_step = -1.0"), 14, "max_step must be positive"),
    ("h0_zero", RC.replace("points = 51", 'h0 = "0 s"'), 14, "h0 must be positive"),
    ("rtol_one", RC.replace("rtol = 1e-7", "rtol = 1.0"), 12, "rtol must be below 1"),
    ("rtol_tiny", RC.replace("rtol = 1e-7", "rtol = 1e-20"), 12, "rtol must be at least"),
    ("atol_inf", RC.replace("atol = 1e-12", "atol = inf"), 13, "atol must be positive and finite"),
    ("too_many_points", RC.replace("points = 51", "points = 100000000"), 14, "asks for 1e+08 output times; at most"),
    ("interval_tiny", RC.replace("points = 51", 'interval = "1e-15 s"'), 14, "asks for 5e+12 output times"),
    ("max_order_six", RC.replace("points = 51", "max_order = 6"), 14, "max_order must be 1 to 5"),
    ("self_driven_source", SELF_DRIVEN, 3, "the model is singular at the start"),
])
def test_check_refuses_what_run_refuses_before_integrating(name, text, line, fragment, write, tmp_path, capsys):
    """Issue 25: check passed t_end = 1e400, "inf s", max_step = "0 s" and a source driven by its own sensor,
    which run then refused (or hung on, or failed on without naming a component)."""
    path = write(text, f"{name}.toml")
    messages = []
    for argv in (["check", str(path)], ["run", str(path), "-o", str(tmp_path / "out"), "-q"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith(f"error: {path}:{line}: ") and fragment in err, err
        messages.append(err)
    assert messages[0] == messages[1]                    # the same words from both
    assert not (tmp_path / "out").exists()


def test_the_self_driven_source_names_both_components(write, capsys):
    assert main(["check", str(write(SELF_DRIVEN, "loop.toml"))]) == 2
    err = capsys.readouterr().err
    assert "the components involved: src, sensor" in err or "the components involved: sensor, src" in err
    assert "src (MSE: port.e - u = 0)" in err and "sensor (EffortSensor: -port.e + y = 0)" in err


@pytest.mark.parametrize("value, fragment", [("inf", "--t-end must be a finite time"),
                                             ("nan", "--t-end must be a finite time"),
                                             ("0", "--t-end must be positive"),
                                             ("2 kg", "--t-end: expected units of s")])
def test_a_bad_t_end_option_is_refused_by_check_and_run(value, fragment, write, tmp_path, capsys):
    path = write(RC, "rc.toml")
    for argv in (["check", str(path), "--t-end", value], ["run", str(path), "--t-end", value, "-o", str(tmp_path)]):
        assert main(argv) == 2
        assert fragment in capsys.readouterr().err


def test_the_key_given_twice_is_named(write, capsys):
    path = write(RC.replace("rtol = 1e-7", "rtol = 1e-7\nrtol = 1e-3"), "dup.toml")
    assert main(["check", str(path)]) == 2
    assert capsys.readouterr().err == (f"error: {path}:13: malformed TOML: the key 'rtol' is given twice in "
                                       f"[simulation] (first at line 12); keep one\n")
    path = write(RC + "\n[components]\nx = { type = \"R\" }\n", "dup2.toml")
    assert main(["check", str(path)]) == 2
    assert "the table [components] is declared twice (first at line 1)" in capsys.readouterr().err


def test_an_expression_that_divides_by_zero_is_refused_not_a_crash(write, capsys):
    """Issue 25: an output expression dividing by a parameter that is zero crashed check and run with
    "internal error ... KeyError: 'ComplexInfinity'" (sympy's printer)."""
    text = RC.replace('c = { type = "C", C = "1 uF" }', 'c = { type = "C", C = "1 uF" }\ntf = { type = "TF", m = 0.0 }\n'
                      'r2 = { type = "R", domain = "electrical" }')
    text = text.replace('"loop -> c.port"]', '"loop -> c.port", "loop -> tf.p1", "tf.p2 -> r2.port"]')
    text += '\n[outputs]\nexpressions = { x = "c.q / tf.m", y = "c.q" }\n'
    path = write(text, "zoo.toml")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}:19: expression 'x': 'c.q / tf.m' is not finite with the parameters of the "
                          f"run (tf.m = 0): it divides by zero"), err


def test_zero_mass_is_refused_without_a_warning(tmp_path, capsys):
    """Issue 25: zero mass leaked "RuntimeWarning: divide by zero" and a message naming no component."""
    import warnings
    from pathlib import Path

    text = (Path(__file__).resolve().parents[3] / "examples" / "mass_spring_damper.toml").read_text()
    path = tmp_path / "m0.toml"
    path.write_text(text.replace('I = "1 kg"', 'I = "0 kg"').replace("expressions = ", "# "), encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")     # a warning would end as an internal error (exit 3)
        assert main(["run", str(path), "-o", str(tmp_path / "o"), "-q"]) == 2
    assert "component 'mass' (I): parameter I = '0 kg' (0 kg) is out of range" in capsys.readouterr().err


def test_a_value_out_of_range_from_the_command_line_says_so(write, capsys):
    path = write(RC, "rc.toml")
    assert main(["check", str(path), "--set", "r.R=-1"]) == 2
    assert capsys.readouterr().err == (f"error: {path}: --set r.R: component 'r' (R): parameter R = -1 ohm is out of "
                                       f"range: expected R >= 0 (resistance, in ohm)\n")
