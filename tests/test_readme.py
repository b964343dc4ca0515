"""The README's Python snippet runs and gives the series RLC's charge at t = 5 s."""

import contextlib
import io
import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_snippet_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README shows a Python model"
    out = io.StringIO()
    ns: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], str(README), "exec"), ns)
    # series RLC step response: q = C E (1 - e^{-a t}(cos wd t + a/wd sin wd t)), a = R/2L = 2, wd = 4
    t, a, wd = 5.0, 2.0, 4.0
    q = 0.1 * (1 - np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t)))
    assert abs(float(out.getvalue().split()[0]) - q) < 1e-8
