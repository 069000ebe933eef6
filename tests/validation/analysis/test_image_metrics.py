"""Image metrics: zero for identical images, growing with the error, the GT noise removed from the excess."""
import numpy as np
import pytest

from realtime_model.tone_mapping import luminance
from validation.analysis.image_metrics import image_metrics


def test_metrics_of_identical_images_are_zero_and_scale_with_the_error():
    rng = np.random.default_rng(0)
    gt = rng.uniform(0.2, 1.0, size=(24, 40, 3))
    se = np.zeros(gt.shape[:2])
    m0 = image_metrics(gt, gt, se, 1.0)
    assert m0["rel_mse"] == 0 and m0["mean_abs_rel"] == 0 and m0["delta_E_ITP_mean"] == 0
    assert m0["flip_hdr_mean"] == pytest.approx(0.0, abs=1e-6)
    m1, m5 = image_metrics(gt, gt * 1.01, se, 1.0), image_metrics(gt, gt * 1.05, se, 1.0)
    assert m1["mean_rel"] == pytest.approx(0.01, rel=1e-6) and m1["p95_abs_rel"] == pytest.approx(0.01, rel=1e-6)
    assert m5["rel_mse"] == pytest.approx(25 * m1["rel_mse"], rel=1e-3)
    assert 0 < m1["delta_E_ITP_mean"] < m5["delta_E_ITP_mean"]
    assert 0 < m1["flip_hdr_mean"] < m5["flip_hdr_mean"]
    # the GT noise's part of the relMSE is removed in the excess
    noisy = image_metrics(gt, gt, 0.1 * luminance(gt), 1.0)
    assert noisy["noise_rel_mse"] == pytest.approx(0.01, rel=1e-3) and noisy["rel_mse_excess"] < 0

