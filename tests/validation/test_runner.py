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

    def exact(scale, z):
        return [{"step": "gt", "rgb": list(rgb)},
                {"step": "exact", "rgb": list(rgb * scale), "stderr": [0.0, 0.0, 0.0], "z": z}]

    inside = exact(1.0, 2.5)  # within 3: nothing to confirm
    runner._confirm_exact(case, inside)
    assert "confirm" not in inside[1]
    # a true bias of 20 sigma shows up again in an independent render ...
    biased = exact(1.0 + 20 * se_y / y, 20.0)
    runner._confirm_exact(case, biased)
    c = biased[1]["confirm"]
    assert c["seed"] != gt["seed"] and abs(c["z"]) > 10
    # ... an outlier of noise does not: the value equals the first GT, the second GT is independent
    noisy = exact(1.0, 3.4)
    runner._confirm_exact(case, noisy)
    assert abs(noisy[1]["confirm"]["z"]) < 5
