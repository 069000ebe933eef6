"""LUT and dual-paraboloid files: written with their conventions, read back to what was written."""
import json

import numpy as np
import pytest

from validation.engine import images
from validation.io.errors import InputError


@pytest.fixture(scope="module")
def lut():
    from realtime_model.split_sum import brdf_lut
    return brdf_lut(32, 256)


def test_lut_files_read_back_within_their_precision(lut, tmp_path):
    paths = images.write_lut(tmp_path, lut)
    assert {p.name for p in paths} == {"lut.exr", "lut.exr.convention.json", "lut.png", "lut.png.convention.json"}
    np.testing.assert_array_equal(images.read_lut(tmp_path / "lut.exr"), lut)  # float32: exact
    png = images.read_lut(tmp_path / "lut.png")
    assert np.abs(png - lut).max() <= 0.5 / 65535 + 1e-7  # 16 bits: half a code
    side = json.loads((tmp_path / "lut.exr.convention.json").read_text())
    assert side["channels"] == {"R": "A", "G": "B", "B": "0"} and "roughness" in side["rows"]


def test_lut_rows_are_roughness_and_columns_nov(lut, tmp_path):
    """At n.v -> 1 and roughness -> 0 the LUT is (1 - F_c, F_c) with F_c ~ 0: A ~ 1; at grazing n.v A falls."""
    images.write_lut(tmp_path, lut)
    back = images.read_lut(tmp_path / "lut.exr")
    assert back[0, -1, 0] > 0.95 and back[0, 0, 0] < back[0, -1, 0]
    swapped = images.read_lut(tmp_path / "lut.exr", axes="nov_rows")
    np.testing.assert_array_equal(swapped, lut.transpose(1, 0, 2))


def test_dp_levels_read_back_exactly(equirect, tmp_path):
    from realtime_model import dual_paraboloid as dp
    m = dp.build(equirect("studio"), 32, supersample=2)
    levels = m.level_arrays
    paths = images.write_dp_levels(tmp_path, levels)
    assert len(paths) == 4 * len(levels)
    back = images.read_dp_levels(tmp_path)
    assert len(back) == len(levels)
    for a, b in zip(back, levels):
        np.testing.assert_array_equal(a, b)
    side = json.loads((tmp_path / "level1_lower.exr.convention.json").read_text())
    assert side["size"] == [16, 16] and side["level0_size"] == 32 and side["hemisphere"].startswith("lower")


def test_bad_engine_images_are_one_line(write_exr, tmp_path):
    with pytest.raises(InputError, match="square"):
        images.read_lut(write_exr(np.zeros((8, 16, 3)), "lut.exr"))
    with pytest.raises(InputError, match=r"within \[0, 1\]"):
        images.read_lut(write_exr(np.full((8, 8, 3), 3.0), "big.exr"))
    with pytest.raises(InputError, match="axes"):
        images.read_lut(write_exr(np.zeros((8, 8, 3)), "ok.exr"), axes="sideways")
    d = tmp_path / "dp"
    d.mkdir()
    with pytest.raises(InputError, match="no level"):
        images.read_dp_levels(d)
    from validation.io.exr import write_exr_rgb
    write_exr_rgb(d / "level0_upper.exr", np.ones((8, 8, 3), np.float32))
    with pytest.raises(InputError, match="level0_lower.exr is missing"):
        images.read_dp_levels(d)
    write_exr_rgb(d / "level0_lower.exr", np.ones((8, 8, 3), np.float32))
    write_exr_rgb(d / "level1_upper.exr", np.ones((8, 8, 3), np.float32))
    write_exr_rgb(d / "level1_lower.exr", np.ones((4, 4, 3), np.float32))
    with pytest.raises(InputError, match="level 1 must be 4x4"):
        images.read_dp_levels(d)
