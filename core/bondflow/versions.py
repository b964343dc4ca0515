"""Version ranges: the subset of PEP 440 specifier sets that bondflow needs, without a dependency.

The plugin manager compares the core's version with a plugin's requirement on it (``Requires-Dist``) and
the plugin API version (:data:`bondflow.API_VERSION`) with the range a plugin declares
(``register.api(">=1.0,<2")``). Release numbers are compared (https://peps.python.org/pep-0440/, "Version
specifiers"); pre-, post- and dev-releases count as their release.
"""

from __future__ import annotations

import re

__all__ = ["version_satisfies", "check_spec"]

_CLAUSE = re.compile(r"^\s*(===|~=|==|!=|<=|>=|<|>)\s*([0-9][0-9A-Za-z.*+!-]*)\s*$")


def _release(version: str) -> tuple[int, ...] | None:
    """The release numbers of a PEP 440 version (``"1.2.3rc1"`` -> (1, 2, 3)); None if it has none."""
    m = re.match(r"^\s*v?(?:\d+!)?(\d+(?:\.\d+)*)", version)
    return tuple(int(x) for x in m.group(1).split(".")) if m else None


def _cmp(a: tuple[int, ...], b: tuple[int, ...]) -> int:
    n = max(len(a), len(b))
    a, b = a + (0,) * (n - len(a)), b + (0,) * (n - len(b))
    return (a > b) - (a < b)


def version_satisfies(version: str, spec: str) -> bool | None:
    """Whether ``version`` lies in the PEP 440 specifier set ``spec`` (``">=1.0,<2"``), comparing release
    numbers (pre-, post- and dev-releases count as their release). ``""`` admits everything; None when
    either cannot be read (the caller then does not judge)."""
    v = _release(version)
    if v is None:
        return None
    for clause in filter(None, (c.strip() for c in spec.split(","))):
        m = _CLAUSE.match(clause)
        if m is None:
            return None
        op, text = m.groups()
        if op in ("==", "!=") and text.endswith(".*"):
            w = _release(text[:-2])
            if w is None:
                return None
            hit = v[:len(w)] == w
            if hit != (op == "=="):
                return False
            continue
        w = _release(text)
        if w is None:
            return None
        c = _cmp(v, w)
        if op == "~=":  # compatible release: >= w and the same up to w's last number but one
            ok = c >= 0 and len(w) > 1 and v[:len(w) - 1] == w[:-1]
        else:
            ok = {"==": c == 0, "===": c == 0, "!=": c != 0, "<=": c <= 0, ">=": c >= 0, "<": c < 0,
                  ">": c > 0}[op]
        if not ok:
            return False
    return True


def check_spec(spec: str, what: str) -> str:
    if not isinstance(spec, str) or version_satisfies("1", spec) is None:
        raise ValueError(f"{what}: {spec!r} is not a version range such as \">=1.0,<2\"")
    return spec.strip()
