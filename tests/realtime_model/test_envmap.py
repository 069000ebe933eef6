"""The equirect convention of the shared lookup (agreement with Mitsuba: tests/validation)."""
import math

import numpy as np
import pytest

from realtime_model import envmap
from realtime_model._dr import Array3f, Float


def _uv(d):
    u, v = envmap.direction_to_uv(Array3f(*d))
    return float(np.asarray(u)[0]), float(np.asarray(v)[0])


@pytest.mark.parametrize("d,uv", [
    ((0, 0, 1), (None, 0.0)),       # +Z pole is the top row
    ((0, 0, -1), (None, 1.0)),
    ((1, 0, 0), (0.25, 0.5)),       # +X at a quarter
    ((0, -1, 0), (0.5, 0.5)),       # -Y at the image centre
    ((-1, 0, 0), (0.75, 0.5)),
    ((0, 1, 0), (0.0, 0.5)),        # +Y at the seam
])
def test_direction_to_uv(d, uv):
    u, v = _uv(d)
    if uv[0] is not None:
        assert u == pytest.approx(uv[0], abs=1e-6)
    assert v == pytest.approx(uv[1], abs=1e-6)


def test_uv_round_trip():
    rng = np.random.default_rng(0)
    u, v = rng.random(1000).astype(np.float32), (0.01 + 0.98 * rng.random(1000)).astype(np.float32)
    d = envmap.uv_to_direction(Float(u), Float(v))
    u2, v2 = envmap.direction_to_uv(d)
    assert np.allclose(np.asarray(u2), u, atol=2e-6)
    assert np.allclose(np.asarray(v2), v, atol=2e-6)


def _lookup(env, d):
    L = envmap.radiance(env, Array3f(*[np.asarray(c, np.float32) for c in d]))
    return np.stack([np.asarray(L[k]) for k in range(3)], -1)


def test_lookup_hits_texel_values_at_their_data_points():
    rng = np.random.default_rng(1)
    H, W = 16, 32
    rgb = rng.random((H, W, 3)).astype(np.float32)
    env = envmap.Equirect.from_array(rgb)
    ii, jj = np.meshgrid(np.arange(1, H - 1), np.arange(W), indexing="ij")
    u, v = (jj + 0.5) / W, ii / (H - 1)
    d = envmap.uv_to_direction(Float(u.ravel().astype(np.float32)), Float(v.ravel().astype(np.float32)))
    got = _lookup(env, (np.asarray(d.x), np.asarray(d.y), np.asarray(d.z)))
    assert np.allclose(got, rgb[1:-1].reshape(-1, 3), atol=2e-5)


def test_row_zero_is_the_plus_z_pole():
    H, W = 8, 16
    rgb = np.zeros((H, W, 3), np.float32)
    rgb[0] = [3.0, 2.0, 1.0]
    env = envmap.Equirect.from_array(rgb)
    assert np.allclose(_lookup(env, ([0.0], [0.0], [1.0])), [[3, 2, 1]], atol=1e-6)
    assert np.allclose(_lookup(env, ([0.0], [0.0], [-1.0])), 0.0)


def test_columns_are_texel_centred_and_periodic():
    H, W = 4, 8
    rgb = np.zeros((H, W, 3), np.float32)
    rgb[:, 0] = 1.0
    rgb[:, W - 1] = 3.0
    env = envmap.Equirect.from_array(rgb)
    # u = 0 (+Y) lies half way between the last and the first column centres
    assert np.allclose(_lookup(env, ([0.0], [1.0], [0.0])), 2.0, atol=1e-6)


def test_rotation_about_z():
    rng = np.random.default_rng(2)
    rgb = rng.random((32, 64, 3)).astype(np.float32)
    e0 = envmap.Equirect.from_array(rgb, 0.0)
    e90 = envmap.Equirect.from_array(rgb, 90.0)
    # rotating the map by +90 deg about +Z moves what was at +X to +Y
    a = _lookup(e0, ([1.0], [0.0], [0.3]))
    b = _lookup(e90, ([0.0], [1.0], [0.3]))
    assert np.allclose(a, b, atol=1e-5)


def test_quadrature_weights_sum_to_4pi():
    _, w = envmap.texel_directions_and_weights(64, 32)
    assert float(np.sum(np.asarray(w, np.float64))) == pytest.approx(4 * math.pi, rel=1e-6)


# --- downsampling before the SH transform --------------------------------------------------------

def _weighted_sum(env):
    _, w = envmap.texel_directions_and_weights(env.width, env.height)
    w = np.asarray(w, np.float64)
    return np.array([np.dot(np.asarray(c, np.float64), w) for c in env.channels])


@pytest.mark.parametrize("shape,k", [((64, 128), 2), ((64, 128), 3), ((65, 130), 4), ((32, 64), 7), ((512, 1024), 16)])
def test_box_downsample_conserves_the_quadrature_sum(shape, k):
    rng = np.random.default_rng(7)
    rgb = rng.lognormal(0.0, 2.0, size=shape + (3,)).astype(np.float32)
    env = envmap.Equirect.from_array(rgb)
    small = envmap.downsample_box(env, k)
    assert small.width == max(shape[1] // k, 2) and small.height == max((shape[0] - 1) // k + 1, 2)
    np.testing.assert_allclose(_weighted_sum(small), _weighted_sum(env), rtol=2e-6)


def test_box_downsample_keeps_a_constant_map():
    env = envmap.Equirect.from_array(np.full((33, 64, 3), 2.5, np.float32))
    small = envmap.downsample_box(env, 4)
    for c in small.channels:
        np.testing.assert_allclose(np.asarray(c), 2.5, rtol=1e-6)


def test_box_downsample_agrees_with_the_lookup_reference_on_a_smooth_map():
    H, W = 129, 256
    th = np.linspace(0, np.pi, H)[:, None]
    ph = (np.arange(W)[None, :] + 0.5) / W * 2 * np.pi
    f = 1.0 + 0.5 * np.cos(th) + 0.3 * np.sin(th) * np.sin(ph) + 0.2 * np.sin(th) ** 2 * np.cos(2 * ph)
    env = envmap.Equirect.from_array(np.repeat(f[:, :, None], 3, axis=2))
    a, b = envmap.downsample_box(env, 4), envmap.downsample(env, 4)
    np.testing.assert_allclose(np.asarray(a.channels[0]), np.asarray(b.channels[0]), rtol=0, atol=2e-3)


def test_packed_rgba_taps_equal_three_channel_taps_to_the_bit():
    """:func:`bilinear_gather` on the RGBA-packed map gives the values of one gather per channel and tap."""
    from realtime_model._dr import UInt32
    from realtime_model.envmap import bilinear_gather, bilinear_gather_channels, pack_rgba
    rng = np.random.default_rng(4)
    h, w = 13, 29
    chans = tuple(Float(rng.lognormal(0.0, 2.0, h * w).astype(np.float32)) for _ in range(3))
    n = 10_000
    i = [UInt32(rng.integers(0, h * w, n).astype(np.uint32)) for _ in range(4)]
    fx, fy = (Float(rng.random(n).astype(np.float32)) for _ in range(2))
    packed = pack_rgba(chans)
    assert np.array_equal(np.asarray(packed).reshape(-1, 4)[:, :3], np.stack([np.asarray(c) for c in chans], -1))
    a, b = bilinear_gather(packed, *i, fx, fy), bilinear_gather_channels(chans, *i, fx, fy)
    for c in range(3):
        assert np.array_equal(np.asarray(a[c]), np.asarray(b[c]))
