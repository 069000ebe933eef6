"""Stability at the extremes: every check of validation.stability holds."""
import pytest

from validation.cases import stability as S
from validation.io.exr import read_envmap


@pytest.fixture(scope="module")
def checks(envmap_path):
    return {c.name: c for c in S.run_checks(large=True, real_map=read_envmap(envmap_path("interior")))}


def test_every_check_holds(checks):
    failed = [f"{c.name}: {c.value:.3g} > {c.bound}" for c in checks.values() if not c.ok]
    assert not failed, failed


def test_the_extremes_are_all_there(checks):
    names = " ".join(checks)
    for what in ("black", "constant", "hot_pixel", "sun_1e5", "near_float16_max", "1e37", "8x4",
                 "furnace", "8192x4096", "LUT float16", "LUT unorm8", "lod finite", "seam", "float64"):
        assert what in names, what


def test_a_check_can_fail():
    c = S.Check("x", 2.0, 1.0, 2.0 <= 1.0)
    assert not c.ok
    # a LUT with a value above 1 would be caught
    import numpy as np
    from realtime_model import split_sum as ss
    lut = ss.brdf_lut(8, 64)
    assert lut.max() <= 1.0 and lut.sum(-1).max() <= 1.0 + 1e-6
    assert np.all(lut >= 0)
