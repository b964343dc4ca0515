"""The README's Python blocks run in order in one namespace (each asserts its closed form), and its scene
runs."""

from __future__ import annotations

import re
from pathlib import Path

import bondflow.scenes

README = Path(__file__).resolve().parents[1] / "README.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def test_readme_examples_run_and_hold():
    text = README.read_text(encoding="utf-8")
    blocks = [(m.group(1), m.group(2), text[:m.start()].count("\n") + 1) for m in FENCE.finditer(text)]
    namespace: dict = {"__name__": "joint_readme"}
    ran = {"python": 0, "toml": 0}
    for lang, body, line in blocks:
        if lang == "python":
            exec(compile(body, f"plugins/joint/README.md:{line}", "exec"), namespace)  # noqa: S102
        elif lang == "toml":
            result = bondflow.scenes.loads(body, file=f"plugins/joint/README.md:{line}").run()
            assert result.status == "success", result.message
            assert abs(result["motor.T"][-1] - 4.0 * 0.4) < 1e-5  # J_O theta'' of the scene's link
            assert abs(result["lag"]).max() < 1e-6
        ran[lang] = ran.get(lang, 0) + 1
    assert ran["python"] >= 6 and ran["toml"] == 1, ran
