"""Angle cases: the independent second check of exact-vs-GT outliers."""
import math

import numpy as np

from realtime_model.tone_mapping import luminance
from validation.cases.angle import CONFIRM_SPP_FACTOR, AngleCases
from validation.config import load_suite


def test_outliers_get_an_independent_check_with_more_samples(tmp_path, suite_toml):
    """The second check draws both sides again: a GT with its own seed and 4x the samples, and an exact
    reference with its own Monte Carlo seed; for a case without bias it agrees (a biased GT is the subject
    of tests/validation/run/test_gt_suspect.py)."""
    p = tmp_path / "s.toml"
    p.write_text(suite_toml("interior", name="confirm", spp=64, theta=(30,), top="ladder = false"))
    suite = load_suite(p)
    runner = AngleCases(suite)
    case = suite.cases()[0]
    rec = runner.record(case)
    gt, ex = rec["gt"], rec["exact"]
    c = runner.confirmation(case, rec["reference"]["diffuse_rgb"])
    assert c["seed"] != gt["seed"] and c["spp"] == CONFIRM_SPP_FACTOR * gt["spp"]
    # 4x the samples: half the standard error
    assert math.isclose(c["gt_stderr_luminance"], gt["stderr_luminance"] / 2, rel_tol=0.25)
    assert c["exact_luminance"] != float(luminance(ex["rgb"]))  # its own Monte Carlo estimate
    assert abs(c["z"]) < 4 and np.isfinite(c["z"])
