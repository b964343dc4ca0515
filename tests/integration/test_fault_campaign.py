"""The fault and bad-input campaign (issue 25): shipped example scenes mutated as a new user would get them
wrong (see :mod:`.campaign` for the mutations), each through ``bondflow check``, ``check --t-end`` and ``run
--t-end`` on a short horizon. Every outcome is exit 0, 1 with a message or 2 with a message naming the file
and a line or a component; never 3, a traceback, "internal error" or a leaked RuntimeWarning; and check
refuses exactly what run refuses. 200 scenes in the default run, 2,000 in the slow session.

``BONDFLOW_CAMPAIGN_REPORT=path.json`` writes the figures (scenes tried, outcomes by class, by reason of
rejection, by mutation and by seed) that docs/reliability.md reports.
"""

from __future__ import annotations

import json
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bondflow import plugins

from . import campaign

TYPES = sorted(plugins.registry())


def _campaign(n: int, tmp_path, label: str) -> campaign.Tally:
    tally = campaign.Tally()

    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    @given(st.data())
    def one(data):
        # (one hypothesis-made Random per scene: its choices are uniform, where hypothesis's own draws favour
        # the first of each list; the scene is still replayed and reported by hypothesis)
        rnd = data.draw(st.randoms(use_true_random=False))

        def draw(options):
            return rnd.choice(options if isinstance(options, range) else list(options))

        tried = campaign.try_scene(campaign.mutate(draw, TYPES), tmp_path, tally.tried)
        tally.add(tried)
        campaign.check_outcome(tried)

    one()
    report = os.environ.get("BONDFLOW_CAMPAIGN_REPORT")
    if report:
        figures = {label: tally.as_dict()}
        if os.path.exists(report):
            figures = {**json.loads(open(report).read()), **figures}
        with open(report, "w") as f:
            json.dump(figures, f, indent=1)
    return tally


def _assert_figures(tally: campaign.Tally, n: int) -> None:
    assert tally.tried >= n
    assert tally.internal_errors == 0
    assert set(tally.by_class) <= {"rejected (exit 2)", "ran to the horizon (exit 0)", "simulation failed (exit 1)"}
    # the mutations reach every shipped scene and every operator, and the scenes get past the checks as well
    assert set(tally.by_seed) == {str(p.relative_to(campaign.ROOT)) for p in campaign.SEEDS}
    assert set(tally.by_op) == {*campaign.STRUCTURED, *campaign.TEXTUAL}
    assert tally.by_class.get("ran to the horizon (exit 0)", 0) >= n // 20


def test_campaign_200_scenes(tmp_path):
    _assert_figures(_campaign(200, tmp_path, "default"), 200)


@pytest.mark.slow
def test_campaign_2000_scenes(tmp_path):
    _assert_figures(_campaign(2000, tmp_path, "slow"), 2000)
