"""Runs killed at random points (SIGKILL, SIGINT, SIGTERM; in the resume window too) end, once resumed, as an
uninterrupted run (:mod:`faults` in ``tests/adversarial``): two trials by default, twenty nightly."""
import random
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "adversarial"))
import faults  # noqa: E402


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    return faults.reference(tmp_path_factory.mktemp("faults"))


def test_two_random_kills_resume_to_the_uninterrupted_results(whole, tmp_path):
    rng = random.Random(7)
    for i in range(2):
        rec = faults.trial(*whole, tmp_path / f"t{i}", rng)
        assert not rec["problems"], rec


@pytest.mark.nightly
def test_twenty_random_kills_resume_to_the_uninterrupted_results(tmp_path):
    recs = faults.campaign(tmp_path, 20, seed=2026)
    assert sum(len(r["kills"]) for r in recs) >= 20
    assert not [r for r in recs if r["problems"]], [r for r in recs if r["problems"]]
