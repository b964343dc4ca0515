"""Every snippet of docs/user-guide.md and docs/scene-format.md is run.

User guide: a ```toml block whose first line is ``# NAME.toml`` is written to NAME.toml; ```python blocks run
in order in one namespace; in a ```console block each ``$ bondflow ...`` line is run through
``bondflow.cli.main`` in-process, and the lines after it must appear in its output, in order (``...`` in an
expected line matches anything). The exit status must be 0, or 2 when an ``error:`` line is expected (1 for
``error: simulation failed``, 130 for ``error: interrupted``). Everything runs in a fresh directory.

A section that uses a plugin's components says so in a comment, ``<!-- needs: bondflow-electrical -->``: its
blocks (to the next ``## `` or ``### `` heading) run where that distribution is installed (the ``core`` session of the
test matrix has none) and are skipped elsewhere.

Scene format: every ```toml block is a complete scene that loads, builds and compiles (and runs, when it
has a [simulation] table); its ```python block runs.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

import bondflow.scenes as scenes
from bondflow import plugins
from bondflow.cli import main

DOCS = Path(__file__).resolve().parents[3] / "docs"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def blocks(path: Path) -> list[tuple[str, str, int]]:
    text = path.read_text(encoding="utf-8")
    return [(m.group(1), m.group(2), text[:m.start()].count("\n") + 1) for m in FENCE.finditer(text)]


NEEDS = re.compile(r"^<!-- needs: ([\w.-]+) -->\s*$")


def needs(path: Path) -> dict[int, str]:
    """The distribution each block's section needs (block line -> name), from the comments above."""
    out, need = {}, None
    for i, ln in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if ln.startswith(("## ", "### ")):
            need = None
        m = NEEDS.match(ln)
        if m:
            need = m.group(1)
        if ln.startswith("```") and len(ln) > 3 and need:
            out[i] = need
    return out


def installed(dist: str) -> bool:
    from importlib import metadata

    try:
        metadata.distribution(dist)
    except metadata.PackageNotFoundError:
        return False
    return True


def expected_status(lines: list[str]) -> int:
    errors = [ln for ln in lines if ln.startswith("error: ")]
    if not errors:
        return 0
    if any(ln.startswith("error: simulation failed") for ln in errors):
        return 1
    if any(ln.startswith("error: interrupted") for ln in errors):
        return 130
    return 2


def matches(pattern: str, line: str) -> bool:
    rx = ".*".join(re.escape(part) for part in pattern.split("..."))
    return re.fullmatch(rx, line.rstrip()) is not None


def run_console(block: str, where: str) -> None:
    commands: list[tuple[str, list[str]]] = []
    for ln in block.splitlines():
        if ln.startswith("$ "):
            commands.append((ln[2:], []))
        elif commands:
            commands[-1][1].append(ln)
    assert commands, f"{where}: a console block without a command"
    for cmd, expected in commands:
        argv = shlex.split(cmd)
        assert argv[0] == "bondflow", f"{where}: only bondflow commands are run, got {cmd!r}"
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv[1:])
        actual = (out.getvalue() + err.getvalue()).splitlines()
        want = [ln for ln in expected if ln.strip()]
        assert code == expected_status(want), f"{where}: {cmd!r} exited {code}\n" + "\n".join(actual)
        k = 0
        for ln in actual:
            if k < len(want) and matches(want[k], ln):
                k += 1
        assert k == len(want), (f"{where}: {cmd!r}: expected line not found in order:\n  {want[k]}\n"
                                f"output:\n" + "\n".join(actual))


def test_user_guide(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = {p.name for p in plugins.list_plugins() if p.in_process}
    namespace: dict = {"__name__": "user_guide"}
    ran = {"toml": 0, "python": 0, "console": 0}
    need = needs(DOCS / "user-guide.md")
    try:
        for lang, text, line in blocks(DOCS / "user-guide.md"):
            where = f"docs/user-guide.md:{line}"
            if line in need and not installed(need[line]):
                continue
            if lang == "toml":
                first = text.splitlines()[0]
                m = re.fullmatch(r"# ([\w.-]+\.toml)\b.*", first)
                assert m, f"{where}: a TOML block must start with '# NAME.toml'"
                Path(m.group(1)).write_text(text, encoding="utf-8")
            elif lang == "python":
                exec(compile(text, where, "exec"), namespace)  # noqa: S102 - the guide's own code
            elif lang == "console":
                run_console(text, where)
            else:
                pytest.fail(f"{where}: unknown block language {lang!r}")
            ran[lang] += 1
    finally:
        for p in plugins.list_plugins():
            if p.in_process and p.name not in before:
                plugins.unregister_plugin(p.name)
    assert ran["toml"] >= 10 and ran["python"] >= 5 and ran["console"] >= 10, ran


SCENE_FORMAT = [b for b in blocks(DOCS / "scene-format.md") if b[0] == "toml"]
SCENE_FORMAT_PY = [b for b in blocks(DOCS / "scene-format.md") if b[0] == "python"]


def test_scene_format_python(capsys):
    assert SCENE_FORMAT_PY
    for _, text, line in SCENE_FORMAT_PY:
        exec(compile(text, f"docs/scene-format.md:{line}", "exec"), {"__name__": "scene_format"})  # noqa: S102
    assert "success" in capsys.readouterr().out


@pytest.mark.parametrize("text,line", [(t, ln) for _, t, ln in SCENE_FORMAT],
                         ids=[f"line{ln}" for _, _, ln in SCENE_FORMAT])
def test_scene_format_examples(text, line):
    scene = scenes.loads(text, file=f"docs/scene-format.md:{line}")
    if scene.spec.simulation is None:
        scene.compile()
        scene.outputs()
    else:
        result = scene.run()
        assert result.status == "success", result.message
        assert len(result.t) > 1
