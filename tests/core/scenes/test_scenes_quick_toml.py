"""The fast reader of plain TOML: tomllib's result for text in its subset, None (tomllib then) for the rest;
and a large flat scene, read by it, still gets its errors at the right line."""

from __future__ import annotations

import math
import random
import tomllib
from pathlib import Path

import pytest

from bondflow import scenes
from bondflow.scenes import quick_toml

ROOT = Path(__file__).resolve().parents[3]


def _same(a, b) -> bool:
    """Equal values of equal types, in the same key order (and -0.0 is not 0.0)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return a == b and math.copysign(1, a) == math.copysign(1, b) or (math.isnan(a) and math.isnan(b))
    return a == b


def _check(text: str) -> str:
    fast = quick_toml.loads(text)
    try:
        ref = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        assert fast is None, text
        return "error"
    if fast is None:
        return "tomllib"
    assert _same(fast, ref), text
    return "fast"


def flat(n: int, extra: str = "") -> str:
    """A ladder of ``n`` cells written flat, as benchmarks/scaling.py writes it."""
    lines = ["[scene]", 'name = "ladder"', "", "[components]", 'src = { type = "MSE", domain = "electrical" }',
             'sine = { type = "Sine", amplitude = 1.0, frequency = 0.05 }', 'n0 = { type = "Zero" }']
    for k in range(1, n + 1):
        lines += [f's{k} = {{ type = "One" }}', f'r{k} = {{ type = "R", R = 1.0 }}', f'n{k} = {{ type = "Zero" }}',
                  f'c{k} = {{ type = "C", C = 1.0 }}']
    lines += [extra, "", "[connections]", 'signals = ["sine.y -> src.u"]', "bonds = [", '    "src.port -> n0",']
    lines += [f'    "n{k - 1} -> s{k}", "s{k} -> r{k}.port", "s{k} -> n{k}", "n{k} -> c{k}.port",'
              for k in range(1, n + 1)]
    lines += ["]", "", "[simulation]", 't_end = "10 s"', "rtol = 1e-06", "atol = 1e-08", 'times = ["10 s"]',
              "", "[outputs]", 'record = ["c1.port.e"]']
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text", [
    'a = 1\nb = -0\nc = +1.5\nd = 1e5\ne = 1E-03\nf = -0.0\ng = true\nh = false\n',
    'a = "x # not a comment" # a comment\nb = \'lit "q"\'\nc = ""\nd = \'\'\ne = "tab\there é"\n',
    '[t]\nr = { type = "R", R = "1 kohm", x = 2 }\ne = {}\nf = { }\n',
    'a = [\n  "x", # "a quoted comment"\n  1, true,\n\n  2.5,\n]\nb = []\nc = [ # "z"\n]\nd = ["a", # "q"\n]\n',
    '  [ t ]  # header\n\tk=1#c\n[u]\nk = 2',  # (no newline at the end)
    '# only a comment',
    '',
])
def test_the_subset_reads_as_tomllib_reads_it(text):
    assert _check(text) == "fast"


@pytest.mark.parametrize("text", [
    'a.b = 1\n', '"a" = 1\n', 'a = "x\\ty"\n', 'a = 1979-05-27\n', 'a = inf\n', 'a = 1_000\n', 'a = 0x1f\n',
    'a = { b = { c = 1 } }\n', 'a = [[1]]\n', 'a = { b = [1] }\n', '[a.b]\nc = 1\n', '[[a]]\nc = 1\n',
    'a = """x"""\n', 'a = 1\r\nb = 2\r\n',
])
def test_text_outside_the_subset_goes_to_tomllib(text):
    assert _check(text) == "tomllib"


@pytest.mark.parametrize("text", [
    'a = 1\na = 2\n', '[t]\n[t]\n', 'a = 1\n[a]\n', 'a = { b = 1, b = 2 }\n', 'a = 00\n', 'a = 1.\n',
    'a = [1 2]\n', 'a = [,]\n', 'a = { b = 1, }\n', 'a = "x\x01"\n', 'a = 1 # \x7f\n', 'a = 1 2\n', 'a = "x" y\n',
    'a = [\n1,\n', 'a = { b = 1\n}\n', 'a =\n', '= 1\n',
])
def test_malformed_text_is_left_to_tomllib_and_its_error(text):
    assert _check(text) == "error"


def test_random_texts_of_the_subset_and_near_it():
    pieces = ['1', '-0', '+1.5', '1e5', '0.0', '00', '1_0', 'true', 'false', '"x"', "'y'", '""', '"a # b"',
              '"=,}"', "'\"'", '"\\n"', ' ', '=', ',', '{', '}', '[', ']', '\n', '# c "q"\n', '#x', '.', '\r\n',
              'inf', '1979-05-27', '"""m"""', '[t]', '[[t]]', '"é"', '\x01']
    lines = ['k = V\n', 'k = { a = V, b = V }\n', 'k = [V, V,]\n', 'k = [\n  V, # "c"\n  V\n]\n', '[T]\n',
             'k = []\n', 'k = [ # "z"\n]\n']
    rng = random.Random(7)
    seen = set()
    for _ in range(3000):
        text = ""
        for _ in range(rng.randint(1, 5)):
            line = rng.choice(lines).replace("T", rng.choice(["t", "u", "k", "t.u"]))
            while "V" in line:
                line = line.replace("V", rng.choice(pieces[:13] if rng.random() < 0.8 else pieces), 1)
            text += line.replace("k", rng.choice(["k", "a", "k2", '"k"', "k.x"]), 1)
        if rng.random() < 0.3:
            j = rng.randrange(len(text) + 1)
            text = text[:j] + rng.choice(pieces) + text[j:]
        seen.add(_check(text))
    assert seen == {"fast", "tomllib", "error"}


def test_the_scene_files_of_the_repository():
    files = [p for d in ("examples", "docs", "testset", "tests") for p in (ROOT / d).rglob("*.toml")]
    assert files
    for p in files:
        _check(p.read_text(encoding="utf-8"))


def test_a_flat_scene_is_read_fast():
    assert _check(flat(20)) == "fast"


def _line_of(text: str, needle: str) -> int:
    return text.splitlines().index(needle) + 1


@pytest.mark.parametrize("old, new, message", [
    ('r700 = { type = "R", R = 1.0 }', 'r700 = { type = "R", R = "1 kg" }', "component 'r700' (R): parameter R"),
    ('c900 = { type = "C", C = 1.0 }', 'c900 = { type = "C", Cx = 1.0 }', "unknown parameter 'Cx'"),
    ('n5 = { type = "Zero" }', 'n5 = { type = "Zeroo" }', "unknown component type 'Zeroo'"),
])
def test_an_error_in_a_large_flat_scene_names_its_line(old, new, message):
    text = flat(1000).replace(old, new)
    assert quick_toml.loads(text) is not None
    with pytest.raises(scenes.SceneError) as exc:
        scenes.loads(text, file="big.toml").compile()
    assert exc.value.line == _line_of(text, new)
    assert message in exc.value.message


def test_a_bad_bond_in_a_large_flat_scene_names_its_line():
    text = flat(1000).replace('"s800 -> r800.port"', '"s800 -> r800.prt"')
    with pytest.raises(scenes.SceneError) as exc:
        scenes.loads(text, file="big.toml").build()
    assert exc.value.line == _line_of(text, '    "n799 -> s800", "s800 -> r800.prt", "s800 -> n800", "n800 -> c800.port",')
    assert "has no port 'prt'" in exc.value.message


def test_a_key_given_twice_in_a_large_flat_scene_is_tomllib_s_error_at_its_line():
    text = flat(1000, extra='r10 = { type = "R", R = 2.0 }')
    assert quick_toml.loads(text) is None
    with pytest.raises(scenes.SceneError) as exc:
        scenes.loads(text, file="big.toml")
    assert exc.value.line == _line_of(text, 'r10 = { type = "R", R = 2.0 }')
    assert "the key 'r10' is given twice in [components]" in exc.value.message


def test_a_port_bonded_twice_in_a_large_flat_scene_names_both_lines():
    text = flat(500).replace('    "src.port -> n0",', '    "src.port -> n0",\n    "n0 -> r10.port",')
    with pytest.raises(scenes.SceneError) as exc:
        scenes.loads(text, file="big.toml").build()
    first = _line_of(text, '    "n0 -> r10.port",')
    assert exc.value.line == _line_of(text, '    "n9 -> s10", "s10 -> r10.port", "s10 -> n10", "n10 -> c10.port",')
    assert f"port r10.port is bonded twice (first at line {first})" in exc.value.message
