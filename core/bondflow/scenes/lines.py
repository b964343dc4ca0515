"""Where each key and array element of a TOML file sits (line numbers for error messages).

The standard library's :mod:`tomllib` parses but keeps no positions, so this
module scans the (already valid) text and maps every key path to the line
it is written on: ``("components", "r", "R") -> 12``; array elements get their
index (``("connections", "bonds", 2) -> 17``). Headers ``[a.b]`` map ``("a", "b")``;
arrays of tables ``[[a]]`` map ``("a", k)`` for the k-th table.

Only an error needs a line, so the scan runs when :meth:`LineMap.line` is first
asked (a valid scene is never scanned: the scan of a 10,000-stage ladder took
longer than tomllib's parse of it).
"""

from __future__ import annotations

import bisect
import re
from typing import Any

Path = tuple[Any, ...]

_BARE = re.compile(r"[A-Za-z0-9_-]+")


class LineMap:
    """Key path -> 1-based line number; :meth:`line` falls back to the nearest enclosing key."""

    def __init__(self, text: str):
        self.text = text
        self._lines: dict[Path, int] | None = None

    @property
    def lines(self) -> dict[Path, int]:
        """Every key path -> its line (the text scanned when first asked for)."""
        if self._lines is None:
            self._lines = {}
            self._starts = [0] + [m.end() for m in re.finditer(r"\n", self.text)]
            self._aot: dict[Path, int] = {}
            self._i = 0
            try:
                self._scan()
            except (IndexError, ValueError):  # the text is valid TOML; a scanner gap only costs precision
                pass
        return self._lines

    def line(self, path: Path) -> int | None:
        """The line of ``path`` or of its longest recorded prefix (None if nothing matches)."""
        lines = self.lines
        path = tuple(path)
        while path:
            if path in lines:
                return lines[path]
            path = path[:-1]
        return None

    # ----- scanning -------------------------------------------------------------------------
    def _lineno(self, pos: int) -> int:
        return bisect.bisect_right(self._starts, pos)

    def _peek(self, k: int = 1) -> str:
        return self.text[self._i:self._i + k]

    def _skip(self, newlines: bool) -> None:
        t = self.text
        while self._i < len(t):
            c = t[self._i]
            if c in " \t\r" or (newlines and c == "\n"):
                self._i += 1
            elif c == "#":
                while self._i < len(t) and t[self._i] != "\n":
                    self._i += 1
            else:
                break

    def _string(self) -> str:
        t, i = self.text, self._i
        for q in ('"""', "'''"):
            if t.startswith(q, i):
                j = i + 3
                while True:
                    if q == '"""' and t[j] == "\\":
                        j += 2
                        continue
                    if t.startswith(q, j):
                        while t.startswith(q[0], j + 3):  # up to two quotes may end the content
                            j += 1
                        self._i = j + 3
                        return t[i + 3:j]
                    j += 1
        q = t[i]
        j = i + 1
        while t[j] != q:
            j += 2 if (q == '"' and t[j] == "\\") else 1
        self._i = j + 1
        return t[i + 1:j]

    def _key(self) -> list[str]:
        parts = []
        while True:
            self._skip(False)
            c = self._peek()
            if c in "\"'":
                parts.append(self._string())
            else:
                m = _BARE.match(self.text, self._i)
                if not m:
                    raise ValueError("no key")
                parts.append(m.group())
                self._i = m.end()
            self._skip(False)
            if self._peek() == ".":
                self._i += 1
                continue
            return parts

    def _value(self, path: Path) -> None:
        self._skip(False)
        self._lines.setdefault(path, self._lineno(self._i))
        c = self._peek()
        t = self.text
        if c == "{":
            self._i += 1
            while True:
                self._skip(True)
                if self._peek() == "}":
                    self._i += 1
                    return
                if self._peek() == ",":
                    self._i += 1
                    continue
                start = self._i
                key = self._key()
                self._lines.setdefault(path + tuple(key), self._lineno(start))
                self._i += 1  # '='
                self._value(path + tuple(key))
        elif c == "[":
            self._i += 1
            k = 0
            while True:
                self._skip(True)
                if self._peek() == "]":
                    self._i += 1
                    return
                if self._peek() == ",":
                    self._i += 1
                    continue
                self._value(path + (k,))
                k += 1
        elif c in "\"'":
            self._string()
        else:
            while self._i < len(t) and t[self._i] not in ",]}#\n":
                self._i += 1

    def _scan(self) -> None:
        t = self.text
        table: Path = ()
        while True:
            self._skip(True)
            if self._i >= len(t):
                return
            start = self._i
            if t.startswith("[[", self._i):
                self._i += 2
                key = tuple(self._key())
                k = self._aot.get(key, 0)
                self._aot[key] = k + 1
                table = key + (k,)
                self._lines.setdefault(key, self._lineno(start))
                self._lines[table] = self._lineno(start)
                self._i = t.index("]]", self._i) + 2
            elif t[self._i] == "[":
                self._i += 1
                table = tuple(self._key())
                self._lines.setdefault(table, self._lineno(start))
                self._i = t.index("]", self._i) + 1
            else:
                key = tuple(self._key())
                self._lines.setdefault(table + key, self._lineno(start))
                self._skip(False)
                self._i += 1  # '='
                self._value(table + key)
