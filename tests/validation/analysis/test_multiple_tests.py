"""Holm's and Šidák's corrections and the normal tails (validation.analysis.multiple_tests), by hand-worked values."""
import pytest

from validation.analysis.multiple_tests import holm, sidak_level, sidak_p, two_sided_p, z_for_p


def test_holm_against_hand_worked_values():
    # m = 4, alpha = 0.05: levels 0.0125, 0.01667, 0.025, 0.05 for the sorted p-values
    rej, lev = holm([0.01, 0.04, 0.03, 0.005], 0.05)
    assert list(rej) == [True, False, False, True]
    assert lev == pytest.approx([0.05 / 3, 0.05 / 1, 0.05 / 2, 0.05 / 4])
    # a step that fails stops the procedure, even when a later p-value is below its own level
    rej, _ = holm([0.001, 0.03, 0.04], 0.05)
    assert list(rej) == [True, False, False]  # 0.03 > 0.05/2 stops it; 0.04 < 0.05 is kept anyway


def test_sidak_and_normal_tails():
    assert two_sided_p(1.959964) == pytest.approx(0.05, rel=1e-5)
    assert z_for_p(0.01) == pytest.approx(2.575829, rel=1e-5)
    assert sidak_level(0.01, 1) == pytest.approx(0.01)
    a = sidak_level(0.01, 1000)
    assert 1 - (1 - a) ** 1000 == pytest.approx(0.01, rel=1e-9)
    assert sidak_p(a, 1000) == pytest.approx(0.01, rel=1e-9)
    assert sidak_p(1.0, 5) == 1.0
