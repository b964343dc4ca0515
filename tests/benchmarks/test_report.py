"""The benchmark report (benchmarks/report.py) built from the committed records."""

from __future__ import annotations

import json
import re

from benchmarks import report


def test_the_report_from_the_committed_records_stays_short_and_names_no_commit():
    text, runs = report.build(plots=False)
    assert len(text.encode()) < 32 * 1024, f"docs/benchmarks.md would be {len(text.encode()) / 1024:.1f} KiB"
    assert "## The targets at a glance" in text and "## How to read this" in text
    commits = set()
    for path in report.REPORTS.glob("*.json"):
        m = json.loads(path.read_text())
        m = m.get("machine", {}) if isinstance(m, dict) else {}
        if isinstance(m, dict) and m.get("commit"):
            commits.add(m["commit"].split()[0])
    for c in commits:
        assert c not in text
    assert not re.search(r"\bissue \d+", text)
    if (report.REPORTS / "workprecision.json").exists():
        assert runs is not None and "# Every run" in runs


def test_the_committed_report_is_the_one_the_records_give():
    text, _ = report.build(plots=False)
    assert (report.DOCS / "benchmarks.md").read_text() == text
