"""A large flat scene (a line per component and bond, as benchmarks/scaling.py writes one) gets its errors at
the right line: a value, a parameter, a type, a bond, a key or a port given twice."""

from __future__ import annotations

import pytest

from bondflow import scenes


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


def _line_of(text: str, needle: str) -> int:
    return text.splitlines().index(needle) + 1


@pytest.mark.parametrize("old, new, message", [
    ('r700 = { type = "R", R = 1.0 }', 'r700 = { type = "R", R = "1 kg" }', "component 'r700' (R): parameter R"),
    ('c900 = { type = "C", C = 1.0 }', 'c900 = { type = "C", Cx = 1.0 }', "unknown parameter 'Cx'"),
    ('n5 = { type = "Zero" }', 'n5 = { type = "Zeroo" }', "unknown component type 'Zeroo'"),
])
def test_an_error_in_a_large_flat_scene_names_its_line(old, new, message):
    text = flat(1000).replace(old, new)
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
