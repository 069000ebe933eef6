"""The real-time lookup L(omega) returns exactly what Mitsuba's envmap emitter renders."""
import numpy as np
import pytest

from validation.gt.variant import mi
import drjit as dr

from realtime_model import envmap
from realtime_model._dr import Array3f
from validation.gt.scene import envmap_dict


def _mitsuba_eval(path, rotation_deg, d):
    em = mi.load_dict(envmap_dict(path, rotation_deg))
    si = dr.zeros(mi.SurfaceInteraction3f, len(d))
    si.wi = mi.Vector3f(*[-d[:, k].astype(np.float32) for k in range(3)])
    v = em.eval(si)
    return np.stack([np.asarray(v[k]) for k in range(3)], -1)


@pytest.mark.parametrize("name,rotation", [("interior", 0.0), ("courtyard", 37.5), ("studio", -90.0), ("city", 0.0)])
def test_lookup_matches_mitsuba_on_random_directions(envmap_path, equirect, name, rotation):
    rng = np.random.default_rng(11)
    d = rng.normal(size=(20_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ref = _mitsuba_eval(envmap_path(name), rotation, d)
    env = equirect(name, rotation)
    L = envmap.radiance(env, Array3f(*[d[:, k].astype(np.float32) for k in range(3)]))
    got = np.stack([np.asarray(L[k]) for k in range(3)], -1)
    # Float precision of a bilinear lookup: each side's texel coordinate carries ~1 ulp of u
    # times W (6e-5 texel at W = 1024), so the difference is bounded by ~2 ulp x W = 1.2e-4 of
    # the local texel values, not of the result (which can be small beside a bright texel).
    u, v = envmap.direction_to_uv(envmap.world_to_map(Array3f(*[d[:, k].astype(np.float32) for k in range(3)]), rotation))
    x = np.floor(np.asarray(u) * env.width - 0.5).astype(int)
    y = np.minimum(np.floor(np.asarray(v) * (env.height - 1)).astype(int), env.height - 2)
    rgb = np.stack([np.asarray(c) for c in env.channels], -1).reshape(env.height, env.width, 3)
    local = np.max([np.abs(rgb[y + dy, (x + dx) % env.width]) for dy in (0, 1) for dx in (0, 1)], axis=0)
    scale = np.maximum(np.maximum(np.abs(ref), local), 1e-6)
    rel = np.abs(got - ref) / scale
    assert np.max(rel) < 2e-4, f"worst difference {np.max(rel):.2e} of the local texel values"
    # and relative to the value itself, almost everywhere
    rel_value = np.abs(got - ref) / np.maximum(np.abs(ref), 1e-6)
    assert np.median(rel_value) < 1e-6 and np.quantile(rel_value, 0.99) < 1e-4


def test_axes_match_mitsuba(envmap_path, equirect):
    """+X, -Y, -X, +Y and two elevations (the poles themselves are singular: there u, and with it
    the blend of the pole row, depends on rounding; tests/realtime_model/test_envmap.py pins row 0)."""
    d = np.array([[1, 0, 0], [0, -1, 0], [-1, 0, 0], [0, 1, 0], [0.6, 0, 0.8], [0, -0.6, -0.8]], float)
    ref = _mitsuba_eval(envmap_path("sunrise"), 0.0, d)
    env = equirect("sunrise")
    L = envmap.radiance(env, Array3f(*[d[:, k].astype(np.float32) for k in range(3)]))
    got = np.stack([np.asarray(L[k]) for k in range(3)], -1)
    assert np.allclose(got, ref, rtol=1e-4, atol=1e-6)


def test_declared_chromaticities_are_adapted_not_reinterpreted(envmap_path):
    """city.exr declares sRGB primaries adapted to D50: with Bradford adaptation that is sRGB/D65 again."""
    import OpenEXR
    from validation.io.exr import read_exr_rgb, to_rec709_matrix
    chroma = OpenEXR.File(str(envmap_path("city"))).header()["chromaticities"]
    assert np.allclose(to_rec709_matrix(chroma), np.eye(3), atol=5e-4)
    raw = np.asarray(OpenEXR.File(str(envmap_path("city"))).channels()["RGB"].pixels, np.float64)
    assert np.allclose(read_exr_rgb(envmap_path("city")), raw, rtol=2e-3, atol=1e-6)
    # Adobe RGB (D65) red is far more saturated than sRGB red
    adobe = (0.64, 0.33, 0.21, 0.71, 0.15, 0.06, 0.3127, 0.3290)
    M = to_rec709_matrix(adobe)
    assert M[0, 0] > 1.3 and M[0, 1] < -0.3
