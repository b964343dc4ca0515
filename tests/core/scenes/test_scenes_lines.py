"""The TOML line scanner: every key and array element maps to the line it is written on."""

from __future__ import annotations

import tomllib

from bondflow.scenes.lines import LineMap

TEXT = '''\
# a comment with [brackets] and key = value
[scene]
name = "x # not a comment"
description = """
spans [lines]
  and = "quotes" """

[components]
r = { type = "R", R = "1 ohm" }
"quoted key" = { type = 'C' }
c.type = "C"   # a dotted key

[components.big]
type = "I"
I = 2.0

[connections]
bonds = [
    "a -> b",  # first
    'c -> d',

    "e -> f",
]

[[runs]]
x = 1
[[runs]]
x = 2
'''


def test_lines_of_keys_tables_and_array_elements():
    tomllib.loads(TEXT)  # the scanner is only ever run on valid TOML
    m = LineMap(TEXT)
    assert m.line(("scene", "name")) == 3
    assert m.line(("scene", "description")) == 4
    assert m.line(("components",)) == 8
    assert m.line(("components", "r")) == 9
    assert m.line(("components", "r", "R")) == 9
    assert m.line(("components", "quoted key", "type")) == 10
    assert m.line(("components", "c", "type")) == 11
    assert m.line(("components", "big")) == 13
    assert m.line(("components", "big", "I")) == 15
    assert m.line(("connections", "bonds")) == 18
    assert [m.line(("connections", "bonds", i)) for i in range(3)] == [19, 20, 22]
    assert m.line(("runs", 0, "x")) == 26
    assert m.line(("runs", 1, "x")) == 28


def test_unknown_paths_fall_back_to_the_nearest_enclosing_key():
    m = LineMap(TEXT)
    assert m.line(("components", "r", "nothing", 3)) == 9
    assert m.line(("nowhere",)) is None


def test_the_text_is_scanned_only_when_a_line_is_asked_for():
    """A valid scene is never scanned (the scan of a 10,000-cell ladder took longer than tomllib's parse)."""
    m = LineMap(TEXT)
    assert m._lines is None
    assert m.line(("components", "big", "I")) == 15
    assert m._lines is not None and m.line(("scene", "name")) == 3
