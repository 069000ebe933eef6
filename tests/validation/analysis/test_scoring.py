import pytest

from realtime_model.tone_mapping import srgb_encode
from validation.analysis.scoring import display_record, error_record


def test_error_record_units():
    e = error_record([1.1, 1.1, 1.1], [1.0, 1.0, 1.0], 0.01)
    assert e["rel"]["luminance"] == pytest.approx(0.1)
    assert e["z"] == pytest.approx(10.0)
    assert e["gt_rel_stderr"] == pytest.approx(0.01)


def test_display_record_in_8bit_code_values():
    # Reinhard eq. 3 at exposure 1: grey 1 -> 1/2, grey 2 -> 2/3, then sRGB
    d = display_record([2.0, 2.0, 2.0], [1.0, 1.0, 1.0], 0.0, 1.0, "reinhard", 0.0)
    assert d["gt_code"] == pytest.approx([255 * float(srgb_encode(0.5))] * 3)
    assert d["code_diff"] == pytest.approx(255 * float(srgb_encode(2 / 3) - srgb_encode(0.5)))
    assert d["gt_stderr_code"] == 0.0


def test_display_record_of_equal_values_is_zero_and_noise_is_carried():
    d = display_record([0.3, 0.2, 0.1], [0.3, 0.2, 0.1], 0.01, 2.0, "reinhard", 0.0)
    assert d["code_diff"] == 0.0
    assert 0.0 < d["gt_stderr_code"] < 2.0
    # a burnt-out white hides differences: both clip to 255
    d = display_record([50.0] * 3, [40.0] * 3, 0.0, 1.0, "clamp", 0.0)
    assert d["code_diff"] == 0.0 and d["gt_code"] == pytest.approx([255.0] * 3)
