"""The adversarial campaign (:mod:`campaign`) as tests: a sample of its probes by default, all of them nightly.

Every probe must end as bad input told in one line (exit 2), a legal run whose check holds, or a signal's
one-line exit; none may give a traceback, an internal error, a crash, a hang, a lost case or a write
outside ``--out``.
"""
import pytest

import campaign

#: Every how-manyth probe the default run takes (of those that end in two minutes at most; no fault probes).
SAMPLE_EVERY = 90


def _findings(results):
    return [r for r in results if r["outcome"] in campaign.FINDINGS]


def test_a_sample_of_the_campaign_finds_nothing(tmp_path):
    probes = [p for p in campaign.all_probes() if p.cls != "faults" and p.timeout <= 120][::SAMPLE_EVERY]
    assert len(probes) >= 9
    results = campaign.campaign(probes, jobs=2, keep=tmp_path, progress=None)
    assert not _findings(results), _findings(results)


@pytest.mark.nightly
def test_the_whole_campaign_finds_nothing(tmp_path):
    results = campaign.campaign(campaign.all_probes(), jobs=2, keep=tmp_path, progress=None)
    print("\n" + campaign.table(results))
    assert len(results) >= 300
    assert not _findings(results), _findings(results)
