"""The shape check's fast paths (bondflow.scenes.schema): the common entries checked without making their
messages give what the full checks give, and everything else still takes the full checks."""

from __future__ import annotations

import pytest

from bondflow.scenes.lines import LineMap
from bondflow.scenes.schema import SceneError, Source, _Reader, parse_scene


def reader() -> _Reader:
    return _Reader(Source("x.toml", LineMap("")))


@pytest.mark.parametrize("entry", [
    {"type": "R", "R": 1.0},
    {"type": "SE", "E": "5 V", "domain": "electrical"},
    {"type": "One"},
    {"type": "C", "C": "1 uF", "q": "2 uC", "domain": {"port": "electrical"}},
    {"type": "LeakyCapacitor", "effects": ["leakage"], "R_leak": 1.0},
    {"type": "X", "effects": {"on": ["a"], "off": []}},
])
def test_a_component_entry_gives_the_same_spec_by_either_path(entry):
    r = reader()
    fast, full = r.component("c1", dict(entry), ("components", "c1")), r._component("c1", dict(entry), ("components", "c1"))
    assert (fast.name, fast.type, fast.values, fast.effects, fast.domain, fast.path) == \
        (full.name, full.type, full.values, full.effects, full.domain, full.path)


@pytest.mark.parametrize("text, a, b", [
    ("src.port -> j", "src.port", "j"),
    ("  a.b.c->d  ", "a.b.c", "d"),
    ("x\t->\ty.p1", "x", "y.p1"),
    ("s_1.outlet -> s_2.inlet", "s_1.outlet", "s_2.inlet"),
    ("é.port -> j", "é.port", "j"),  # (a name of other letters: the full checks, which take it)
])
def test_connections_match_what_the_full_check_reads(text, a, b):
    out: list = []
    reader().connections([text], ("connections", "bonds"), "bonds", out)
    assert (out[0].a, out[0].b, out[0].path) == (a, b, ("connections", "bonds", 0))


@pytest.mark.parametrize("bond, words", [
    ("a -> b -> c", "expected \"FROM -> TO\""),
    ("a.1b -> c", "is not a dotted path of names"),
    ("a -> ", "expected \"FROM -> TO\""),
])
def test_a_bad_connection_still_names_its_line(bond, words):
    text = f'[components]\nr = {{ type = "R" }}\n\n[connections]\nbonds = [\n  "r.port -> j",\n  "{bond}",\n]\n'
    with pytest.raises(SceneError) as info:
        parse_scene(text, "bad.toml")
    assert info.value.line == 7 and words in info.value.message
