"""The user guide's large-model snippet (section 8) runs and prints the published ladder values."""

import contextlib
import io
import re
from pathlib import Path

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "user-guide.md"


def test_the_elimination_snippet_runs_and_reads_eliminated_and_kept_variables():
    section = GUIDE.read_text().split("## 8. Large models", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, flags=re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(GUIDE), "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "1001 unknowns, 4000 eliminated"
    # the RC ladder's reference at N = 1,000, t = 10 (Radau and BDF at rtol 1e-12): v1 = 0.27766133628739154, v2 = 0.35818814538894606
    # (C = 1 F: the charge is the voltage); rtol 1e-8 gives them to about 1e-7
    assert abs(float(lines[1].split()[0]) - 0.27766133628739154) < 1e-6
    assert abs(float(lines[2].split()[0]) - 0.35818814538894606) < 1e-6
