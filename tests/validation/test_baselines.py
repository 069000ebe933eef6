"""The committed baselines (``reports/baselines/<suite>``) were made by their suite at today's settings.

A baseline made before a default moved gates every later run of its suite as changed: the nightly baseline was
once made at ``dp.supersample = 4`` after the default had become 16, and ``bootstrap.sh nightly`` then failed on
main (397 regressed, 338 improved of 4,032; the same run at 4 gated as unchanged). A deliberate change of a
default re-accepts the baselines it moves (``decorval baseline accept``); this test fails until it has.
"""
import gzip
import json
from pathlib import Path

import pytest

from realtime_model.settings import flatten
from validation.config import load_suite

ROOT = Path(__file__).resolve().parents[2]
BASELINES = sorted(p.parent for p in (ROOT / "reports" / "baselines").glob("*/results.json.gz"))


def test_there_are_baselines_to_check():
    assert {p.name for p in BASELINES} >= {"quick", "nightly"}


@pytest.mark.parametrize("baseline", BASELINES, ids=lambda p: p.name)
def test_a_baseline_was_made_at_its_suites_settings_of_today(baseline):
    """Every real-time setting the baseline recorded has today's value for its suite (settings added since
    are allowed: the baseline's runs had their defaults, which the gate notes), and so do its GT settings."""
    data = json.loads(gzip.decompress((baseline / "results.json.gz").read_bytes()))
    suite = load_suite(ROOT / "scenes" / "suites" / f"{data['suite']['name']}.toml")
    now, then = suite.settings.flat(), flatten(data["settings"])
    moved = {k: (v, now[k]) for k, v in then.items() if k in now and now[k] != v}
    assert not moved, f"{baseline.name}: made at other settings than its suite's now (then, now): {moved}"
    assert {k for k in then if k not in now} == set(), f"{baseline.name}: settings its suite no longer has"
    from validation.gt.scene import gt_settings
    assert data["gt_settings"] == json.loads(json.dumps(gt_settings(suite.gt_pixels))), baseline.name
