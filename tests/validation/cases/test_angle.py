"""Angle cases: the independent re-render of exact-vs-GT outliers."""

import numpy as np

from validation.cases.angle import AngleCases
from validation.config import load_suite



def test_outliers_of_the_exact_step_get_an_independent_gt(tmp_path, suite_toml):
    p = tmp_path / "s.toml"
    p.write_text(suite_toml("interior", name="confirm", spp=64, theta=(30,), top="ladder = false"))
    suite = load_suite(p)
    runner = AngleCases(suite)
    case = suite.cases()[0]
    gt = runner.record(case)["gt"]
    se_y = gt["stderr_luminance"]
    y = gt["luminance"]
    rgb = np.asarray(gt["rgb"])

    def confirm(scale, z):
        """The independent GT's verdict on an exact step of ``scale`` times the GT with the given z."""
        return runner.confirmation(case, list(rgb * scale), [0.0, 0.0, 0.0], z)

    assert confirm(1.0, 2.5) is None  # within 3: nothing to confirm
    # a true bias of 20 sigma shows up again in an independent render ...
    c = confirm(1.0 + 20 * se_y / y, 20.0)
    assert c["seed"] != gt["seed"] and abs(c["z"]) > 10
    # ... an outlier of noise does not: the value equals the first GT, the second GT is independent
    assert abs(confirm(1.0, 3.4)["z"]) < 5
