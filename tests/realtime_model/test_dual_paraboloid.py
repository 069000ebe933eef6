"""Dual-paraboloid mapping, mip chain and lookups."""
import math

import numpy as np
import pytest

from realtime_model import dual_paraboloid as dp
from realtime_model import envmap
from realtime_model._dr import Array3f, Float


def _arr(v):
    return np.stack([np.asarray(v[k]) for k in range(3)], -1)


def _dirs(n, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_mapping_round_trip_both_hemispheres():
    d = _dirs(5000)
    s, t, upper = dp.direction_to_st(Array3f(*[d[:, k].astype(np.float32) for k in range(3)]))
    s, t, upper = np.asarray(s), np.asarray(t), np.asarray(upper)
    assert np.all(s * s + t * t <= 1 + 1e-6)
    back = np.where(upper[:, None], dp.st_to_direction(s, t, True), dp.st_to_direction(s, t, False))
    assert np.allclose(back, d, atol=1e-5)


def test_exact_texel_solid_angles():
    om = dp.texel_solid_angles(64)
    s, t = dp.texel_centers(64)
    # small texels: the Jacobian at the centre times the texel area
    assert np.allclose(om, 4 / (1 + s * s + t * t) ** 2 * (2 / 64) ** 2, rtol=2e-3)
    # the whole square (it reaches past the horizon to z = -1/3): dense midpoint quadrature of the Jacobian
    n = 4000
    c = (np.arange(n) + 0.5) / n * 2 - 1
    S, T = np.meshgrid(c, c)
    assert om.sum() == pytest.approx(np.mean(4 / (1 + S * S + T * T) ** 2) * 4, rel=1e-6)


def test_texel_solid_angles_cover_a_hemisphere():
    R = 512
    s, t = dp.texel_centers(R)
    inside = s * s + t * t <= 1
    d = dp.st_to_direction(s[inside], t[inside], True)
    om = np.asarray(dp.texel_solid_angle(type("M", (), {"resolution": R})(), Array3f(*[d[:, k].astype(np.float32) for k in range(3)])))
    assert om.sum() == pytest.approx(2 * math.pi, rel=2e-3)
    # at the pole a texel is (2/R)^2 * 4
    assert om.max() == pytest.approx(16 / R ** 2, rel=1e-3)


def _smooth_env():
    H, W = 256, 512
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    d = envmap.uv_to_direction(Float(((jj + 0.5) / W).ravel().astype(np.float32)),
                               Float((ii / (H - 1)).ravel().astype(np.float32)))
    x, y, z = (np.asarray(c) for c in (d.x, d.y, d.z))
    rgb = np.stack([1.0 + 0.5 * x, 1.0 + 0.3 * y + 0.2 * z, 0.5 + 0.4 * z * z], -1).reshape(H, W, 3)
    return envmap.Equirect.from_array(rgb.astype(np.float32)), lambda d: np.stack(
        [1.0 + 0.5 * d[:, 0], 1.0 + 0.3 * d[:, 1] + 0.2 * d[:, 2], 0.5 + 0.4 * d[:, 2] ** 2], -1)


def test_level0_lookup_reproduces_the_environment():
    env, f = _smooth_env()
    m = dp.build(env, 128)
    d = _dirs(4000, 1)
    got = _arr(dp.lookup(m, Array3f(*[d[:, k].astype(np.float32) for k in range(3)]), 0.0))
    assert np.allclose(got, f(d), atol=3e-3)


def test_mips_preserve_solid_angle_weighted_mean():
    rng = np.random.default_rng(5)
    env = envmap.Equirect.from_array((rng.random((64, 128, 3)) ** 4 * 10).astype(np.float32))
    m = dp.build(env, 64)
    assert m.levels == 7
    totals = []
    for lv in m.level_arrays:
        R = lv.shape[1]
        w = dp.texel_solid_angles(R)
        totals.append((lv * w[None, ..., None]).sum(axis=(0, 1, 2)))
    totals = np.array(totals)
    assert np.allclose(totals, totals[0], rtol=1e-5)


@pytest.mark.parametrize("sub,mip_filter,rotation", [(3, "solid_angle", 20.0), (1, "box", 0.0), (4, "solid_angle", -75.0)])
def test_chain_matches_the_float64_reference(sub, mip_filter, rotation):
    """The drjit build (both hemispheres per kernel) against the float64 numpy chain, level by level."""
    from validation.reference.quadrature import dual_paraboloid_float64
    rng = np.random.default_rng(sub)
    rgb = rng.lognormal(0.0, 1.5, (32, 64, 3)).astype(np.float32)
    m = dp.build(envmap.Equirect.from_array(rgb, rotation), 32, None, sub, True, mip_filter)
    ref = dual_paraboloid_float64(rgb, 32, sub, rotation, mip_filter)
    assert len(ref) == m.levels == 6
    for got, want in zip(m.level_arrays, ref):
        # float32 directions move a lookup by ~1e-5 texel near the poles (acos), times this map's
        # texel-to-texel contrast of up to ~30: a few texels differ by 1e-4, the median by ~1e-6
        np.testing.assert_allclose(got, want, rtol=5e-4, atol=1e-6 * np.abs(want).max())
        assert np.median(np.abs(got / want - 1)) < 1e-5


def test_lookup_at_integer_lod_reads_that_level():
    env, _ = _smooth_env()
    m = dp.build(env, 32)
    for lod in range(m.levels):
        lv = m.level_arrays[lod]
        R = lv.shape[1]
        s, t = dp.texel_centers(R)
        i, j = R // 2 - 1 if R > 1 else 0, R // 3
        d = dp.st_to_direction(np.array([s[i, j]]), np.array([t[i, j]]), True)
        got = _arr(dp.lookup(m, Array3f(*[d[:, k].astype(np.float32) for k in range(3)]), float(lod)))[0]
        assert np.allclose(got, lv[0, i, j], rtol=1e-4, atol=1e-6)


def test_bad_parameters():
    env, _ = _smooth_env()
    with pytest.raises(ValueError, match="power of two"):
        dp.build(env, 100)
    with pytest.raises(ValueError, match="mip levels"):
        dp.build(env, 64, levels=9)


def test_a_chain_packed_from_its_levels_is_the_chain(equirect):
    """from_levels(level_arrays) packs the levels as build does: every lookup the same to the bit."""
    m = dp.build(equirect("studio"), 32, supersample=2)
    again = dp.from_levels(m.level_arrays)
    assert (again.resolution, again.levels, again.hemi_size) == (m.resolution, m.levels, m.hemi_size)
    rng = np.random.default_rng(1)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    D = Array3f(*(d[:, i].astype(np.float32) for i in range(3)))
    for lod in (0.0, 1.5, 4.0):
        a, b = dp.lookup(m, D, lod), dp.lookup(again, D, lod)
        for c in range(3):
            np.testing.assert_array_equal(np.asarray(a[c]), np.asarray(b[c]))
    with pytest.raises(ValueError, match="level 1"):
        dp.from_levels([m.level_arrays[0], m.level_arrays[2]])
