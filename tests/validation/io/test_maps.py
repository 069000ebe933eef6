"""Decor map folders: normals from a height map, a folder of user maps and its errors."""
import numpy as np
import pytest

from validation.io import maps


def test_normals_from_height_of_a_slope():
    H = W = 16
    slope = 0.1  # metres per metre along u
    u = (np.arange(W) + 0.5) / W * 0.4
    h = np.broadcast_to(slope * np.sin(2 * np.pi * u / 0.4) * 0.4 / (2 * np.pi), (H, W))
    n = maps.normals_from_height(h, (0.4, 0.4))
    # at u = 0 the slope dh/du = 0.1: n ~ (-0.1, 0, 1)/|.| (central differences of a 16-texel sine: 2.5 % low)
    assert n[0, 0, 0] / n[0, 0, 2] == pytest.approx(-slope * np.cos(2 * np.pi * u[0] / 0.4), rel=0.03)
    assert np.allclose(n[..., 1], 0.0)



def test_user_maps_folder(tmp_path):
    from PIL import Image
    H, W = 8, 12
    Image.fromarray(np.full((H, W, 3), 188, np.uint8)).save(tmp_path / "base_color.png")
    Image.fromarray(np.full((H, W), 128, np.uint8)).save(tmp_path / "roughness.png")
    m = maps.load_maps(tmp_path, "mine", (0.3, 0.3), {"metallic": 0.0})
    assert m.base_color[0, 0, 0] == pytest.approx(0.5029, abs=2e-3)  # sRGB decoded
    assert m.roughness[0, 0] == pytest.approx(128 / 255) and m.metallic.max() == 0.0
    np.testing.assert_allclose(m.normal[..., 2], 1.0)
    Image.fromarray(np.full((4, 4), 10, np.uint8)).save(tmp_path / "metallic.png")
    with pytest.raises(ValueError, match="different sizes"):
        maps.load_maps(tmp_path, "mine", (0.3, 0.3), {})


def test_a_decor_is_flat_only_where_every_normal_is_the_surfaces_own(tmp_path):
    """Flat: no normal or height map, or a height map without relief. An 8-bit normal map's (128, 128, 255)
    decodes to a tilt of 0.3 degrees, so it is not flat."""
    from PIL import Image
    H, W = 8, 12
    Image.fromarray(np.full((H, W, 3), 188, np.uint8)).save(tmp_path / "base_color.png")
    uniform = {"roughness": 0.4, "metallic": 0.0}
    assert maps.load_maps(tmp_path, "plain", (0.3, 0.3), uniform).flat
    Image.fromarray(np.full((H, W), 77, np.uint8)).save(tmp_path / "height.png")
    assert maps.load_maps(tmp_path, "level", (0.3, 0.3), uniform, height_scale_m=1e-3).flat
    relief = np.full((H, W), 77, np.uint8)
    relief[3, 5] = 80
    Image.fromarray(relief).save(tmp_path / "height.png")
    assert not maps.load_maps(tmp_path, "relief", (0.3, 0.3), uniform, height_scale_m=1e-3).flat
    (tmp_path / "height.png").unlink()
    Image.fromarray(np.full((H, W, 3), (128, 128, 255), np.uint8)).save(tmp_path / "normal.png")
    assert not maps.load_maps(tmp_path, "eight_bit", (0.3, 0.3), uniform).flat
