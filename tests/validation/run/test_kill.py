"""Runs killed at random points (SIGKILL, SIGINT, SIGTERM; in the resume window too) end, once resumed, as an
uninterrupted run (:mod:`faults` in ``tests/adversarial``): one trial (of one or two kills) by default, twenty
nightly."""
import random
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "adversarial"))
import faults  # noqa: E402


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    return faults.reference(tmp_path_factory.mktemp("faults"))


def test_two_kills_resume_to_the_uninterrupted_results(whole, tmp_path):
    rec = faults.trial(*whole, tmp_path / "t0", random.Random(11))  # SIGINT among the image cases, then a kill
    # in the resume window
    assert len(rec["kills"]) == 2 and not rec["problems"], rec


@pytest.mark.nightly
def test_twenty_random_kills_resume_to_the_uninterrupted_results(tmp_path):
    recs = faults.campaign(tmp_path, 20, seed=2026)
    assert sum(len(r["kills"]) for r in recs) >= 20
    assert not [r for r in recs if r["problems"]], [r for r in recs if r["problems"]]
