"""A fast reader for the plain subset of TOML that a large generated scene is written in.

:func:`loads` reads text made only of ``[table]`` headers of one bare key, and ``key = value`` lines whose
value is a scalar, an inline table of scalars, or an array of scalars (which may span lines, with
comments); the scalars are strings without escapes (basic or literal), decimal integers and floats, and
booleans. It returns the same dict as :func:`tomllib.loads`, or None for any text outside that subset (a
dotted or quoted key, an escape, a date, a nested table, a key or table given twice, a carriage return,
anything malformed), which the caller then gives to :mod:`tomllib` (whose errors it reports).

Why: tomllib reads a character at a time in Python; a 10,000-cell flat scene (2 MB, 40,000 inline
tables) took it 0.30 s, more than building, compiling and solving the model together. Here each line
is one regular-expression match and each inline table or array one ``findall``, both in C (0.1 s).
"""

from __future__ import annotations

import re
from typing import Any

#: the control characters TOML allows in no string or comment (tab is allowed)
_CTRL = r"\x00-\x08\x0a-\x1f\x7f"
_WS = r"[ \t]*"
_KEY = r"[A-Za-z0-9_-]+"
_NUM = r"[-+]?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?"
_SCALAR = rf"(?:\"[^\"\\{_CTRL}]*\"|'[^'{_CTRL}]*'|{_NUM}|true|false)"
_PAIR = rf"{_KEY}{_WS}={_WS}{_SCALAR}{_WS}"
_INLINE = rf"\{{{_WS}(?:{_PAIR}(?:,{_WS}{_PAIR})*)?\}}"
#: whitespace, newlines and comments between the items of an array
_GAP = rf"[ \t\n]*(?:#[^{_CTRL}]*\n[ \t\n]*)*"
_ARRAY = rf"\[(?:{_GAP}{_SCALAR}{_GAP},)*{_GAP}(?:{_SCALAR}{_GAP})?\]"
#: one line (an array value: several): a header (group 1), or a key (2) and its value, an inline table's
#: text (3, checked by _INLINE once per distinct text) or any other (4), or neither; then a comment and the
#: end of the line
_LINE = re.compile(rf"{_WS}(?:\[{_WS}({_KEY}){_WS}\]|({_KEY}){_WS}={_WS}(?:(\{{[^\n]*?\}})|({_SCALAR}|{_ARRAY})))?"
                   rf"{_WS}(?:#[^{_CTRL}]*)?(?:\n|\Z)")
_INLINE_TABLE = re.compile(_INLINE)
#: a scalar as groups: a basic string's text, a literal string's text, or a number or boolean
_SCALAR_GROUPS = rf"(?:\"([^\"\\{_CTRL}]*)\"|'([^'{_CTRL}]*)'|({_NUM}|true|false))"
_PAIRS = re.compile(rf"({_KEY}){_WS}={_WS}{_SCALAR_GROUPS}")
#: an array's item with the gaps and comma after it: in an array of items these matches tile its text (so
#: a quote in a comment is never read as an item); an array of none is told apart first (_NO_ITEMS)
_ITEMS = re.compile(rf"{_GAP}{_SCALAR_GROUPS}{_GAP}(?:,{_GAP})?")
_NO_ITEMS = re.compile(rf"\[{_GAP}\]")


def _word(s: str) -> Any:
    """A number or boolean as tomllib reads it (the text already matched ``_NUM|true|false``)."""
    if s == "true":
        return True
    if s == "false":
        return False
    return float(s) if "." in s or "e" in s or "E" in s else int(s)


def loads(text: str) -> dict[str, Any] | None:
    """``tomllib.loads(text)`` for text in the subset above, else None."""
    root: dict[str, Any] = {}
    table = root
    # the texts of numbers and booleans, and of inline tables, read so far -> their values (a large scene
    # repeats a few: 40,000 inline tables of 4 texts)
    words: dict[str, Any] = {}
    tables: dict[str, dict[str, Any]] = {}

    def word(s: str) -> Any:
        v = words.get(s)
        if v is None:
            v = words[s] = _word(s)
        return v

    match, pairs_of, items_of, no_items = _LINE.match, _PAIRS.findall, _ITEMS.findall, _NO_ITEMS.fullmatch
    pos, end = 0, len(text)
    while pos < end:
        m = match(text, pos)
        if m is None:
            return None
        pos = m.end()
        header, key, inline, value = m.groups()
        if key is not None:
            if key in table:
                return None
            if inline is not None:
                v = tables.get(inline)
                if v is None:
                    if not _INLINE_TABLE.fullmatch(inline):
                        return None
                    pairs = pairs_of(inline)
                    v = tables[inline] = {k: word(w) if w else b or lit for k, b, lit, w in pairs}
                    if len(v) != len(pairs):
                        return None
                table[key] = v.copy()
                continue
            c = value[0]
            if c == "[":
                v = [] if no_items(value) else \
                    [word(w) if w else b or lit for b, lit, w in items_of(value, 1, len(value) - 1)]
            elif c == '"' or c == "'":
                v = value[1:-1]
            else:
                v = word(value)
            table[key] = v
        elif header is not None:
            if header in root:
                return None
            table = root[header] = {}
    return root
