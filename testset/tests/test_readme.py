"""The test set's README: its Python snippet runs (Robertson to t = 4e10, scored by scd), and its table names
every problem the package exports."""

import contextlib
import io
import re
from pathlib import Path

import bondflow_testset

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_snippet_runs_and_scores_robertson():
    block = re.search(r"```python\n(.*?)```", README.read_text(), flags=re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, str(README), "exec"), {})
    assert float(out.getvalue().split()[0]) > 3  # (rtol 1e-6: about 3.3 correct digits)


def test_readme_table_lists_every_problem():
    rows = set(re.findall(r"^\| `(\w+)", README.read_text(), flags=re.M))
    problems = {n for n in bondflow_testset.__all__ if isinstance(getattr(bondflow_testset, n), type)
                and issubclass(getattr(bondflow_testset, n), bondflow_testset.ReferenceProblem)
                and n != "ReferenceProblem"}
    assert rows == problems
