"""The shader at general shading points (textured decor, normal maps) against the plane shader."""
import dataclasses
import math

import numpy as np
import pytest

from realtime_model import pipeline as P
from realtime_model._dr import Array3f, Float, dr
from realtime_model.lights import SpotLight


def _rand_dirs(rng, n):
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.05
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _A(a):
    return Array3f(*[np.asarray(a)[:, k].astype(np.float32) for k in range(3)])


@pytest.fixture(scope="module")
def pre(equirect):
    return P.precompute(equirect("interior"), P.RealtimeSettings().with_overrides({"dp.resolution": 64}))


def test_general_shader_is_the_plane_shader_for_a_flat_normal(pre):
    rng = np.random.default_rng(1)
    wo = _A(_rand_dirs(rng, 2000))
    m = P.Material("x", (0.4, 0.3, 0.2), 0.4, 0.3)
    lights = (SpotLight((0.3, 0.2, 0.6), (0.0, 0.0, 0.0), (3.0, 3.0, 3.0), 25.0),)
    p = Array3f(Float(rng.uniform(-0.1, 0.1, 2000).astype(np.float32)),
                Float(rng.uniform(-0.1, 0.1, 2000).astype(np.float32)), dr.zeros(Float, 2000))
    a = P.shade_plane_terms(pre, m, wo, lights, p)
    b = P.shade_terms(pre, Array3f(0.0, 0.0, 1.0), wo, Array3f(*m.base_color), m.roughness, m.metallic, lights, p)
    for k in a:
        np.testing.assert_allclose(np.asarray(b[k]), np.asarray(a[k]), rtol=1e-5, atol=1e-6)


def test_per_lane_parameters_match_uniform_calls(pre):
    rng = np.random.default_rng(2)
    wo = _rand_dirs(rng, 6)
    mats = [((0.4, 0.3, 0.2), 0.4, 0.0), ((0.7, 0.6, 0.6), 0.2, 1.0), ((0.4, 0.2, 0.1), 0.85, 0.4)] * 2
    n = _rand_dirs(rng, 6) * [0.3, 0.3, 1.0]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    c = np.array([m[0] for m in mats])
    batch = P.shade_terms(pre, _A(n), _A(wo), _A(c), Float([m[1] for m in mats]), Float([m[2] for m in mats]))
    for i, (ci, r, mm) in enumerate(mats):
        one = P.shade_terms(pre, _A(n[i:i + 1]), _A(wo[i:i + 1]), Array3f(*ci), r, mm)
        for k in ("diffuse", "specular"):
            np.testing.assert_allclose(np.asarray(batch[k])[:, i], np.asarray(one[k])[:, 0], rtol=1e-5, atol=1e-7)


def test_rotating_light_normal_and_view_together_changes_nothing(equirect):
    """Frame consistency: the map rotated by psi about +Z with n and wo rotated alike gives the same shading
    (up to the dual-paraboloid grid, which does not rotate). With 32 samples the filtered estimate
    depends on how its fixed point set sits around R (the frame of R turns differently from the map), so
    the test converges it first."""
    psi = 37.0
    c, s = math.cos(math.radians(psi)), math.sin(math.radians(psi))
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    n = np.array([[math.sin(0.35), 0.0, math.cos(0.35)]])
    wo = np.array([[-0.5, 0.2, 0.84]])
    wo /= np.linalg.norm(wo)
    out = []
    for rot, R in ((0.0, np.eye(3)), (psi, Rz)):
        pre = P.precompute(equirect("interior", rot), P.RealtimeSettings().with_overrides(
            {"dp.resolution": 256, "specular.samples": 8192, "specular.lod_bias": 0.0}))
        t = P.shade_terms(pre, _A(n @ R.T), _A(wo @ R.T), Array3f(0.4, 0.3, 0.2), 0.5, 0.0)
        out.append({k: np.asarray(v)[:, 0] for k, v in t.items()})
    np.testing.assert_allclose(out[1]["diffuse"], out[0]["diffuse"], rtol=2e-3)
    np.testing.assert_allclose(out[1]["specular"], out[0]["specular"], rtol=0.03)


def test_the_prefiltered_technique_shades_like_the_filtered_one_under_smooth_light():
    """Both techniques estimate the same first sum; under smooth light and at the roughness of one of the chain's
    levels (0.5 is level 3 of 5 with the quadratic mapping: no interpolation between levels) they agree within
    2.5 % (32 filtered samples per pixel against 64 per texel), and the chain is built in the dual paraboloid's stage, timed as its own key."""
    from realtime_model import envmap
    from realtime_model._dr import opaque
    H, W = 64, 128
    th = (np.arange(H) + 0.5) / H * np.pi
    ph = (np.arange(W) + 0.5) / W * 2 * np.pi
    T, F = np.meshgrid(th, ph, indexing="ij")
    sky = 1.0 + 0.6 * np.cos(T) + 0.3 * np.sin(T) * np.cos(F)
    env = envmap.Equirect.from_array(np.stack([sky, 0.8 * sky, 0.6 * sky], -1).astype(np.float32))
    m = P.Material("oak", (0.45, 0.30, 0.18), 0.5, 0.0)
    out = {}
    for method in ("fis_dp", "prefiltered"):
        s = P.RealtimeSettings().with_overrides({"dp.resolution": 64, "specular.method": method})
        pre = P.precompute(env, s)
        assert (pre.prefiltered is not None) == (method == "prefiltered")
        assert (pre.seconds["prefilter"] > 0) == (method == "prefiltered")
        wo = P.view_direction(np.array([0.0, 40.0, 70.0]), np.array([0.0, 90.0, 200.0]))
        spec = P.shade_plane_terms(pre, m, Array3f(*[w.astype(np.float32) for w in wo.T]))["specular"]
        out[method] = np.stack([np.asarray(c) for c in spec], -1)
    assert np.allclose(out["prefiltered"], out["fis_dp"], rtol=0.025)
    with pytest.raises(ValueError, match="no prefiltered chain"):
        P.first_sum(dataclasses.replace(pre, prefiltered=None), opaque([0.0, 0.0, 1.0]), 0.5)


def test_one_kernel_serves_every_spot_light(pre):
    """A light's position, target, intensity and angles are opaque kernel inputs: shading under a second spot
    light (moved, aimed elsewhere, another colour and cone) traces the kernels the first one traced."""
    from realtime_model._dr import opaque

    def hashes(light):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            m = P.Material("m", (0.5, 0.4, 0.3), 0.4, 0.0)
            t = P.shade_plane_terms(pre, m, opaque(P.view_direction(40.0, 10.0)), (light,))
            dr.eval(t["lights"])
            return {h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}

    first = hashes(SpotLight((0.4, -0.3, 0.6), (0.0, 0.0, 0.0), (6.0, 5.5, 4.5), 25.0, 18.0))
    later = hashes(SpotLight((-0.2, 0.5, 0.3), (0.1, 0.0, 0.0), (1.0, 2.0, 3.0), 40.0, None))
    assert first and later <= first, (first, later)


@pytest.mark.parametrize("method,storage", [("fis_dp", "dp"), ("prefiltered", "dp"), ("prefiltered", "cube")])
def test_lanes_without_a_direction_read_nothing_outside_the_textures_and_shade_to_zero(equirect, capfd, method,
                                                                                      storage):
    """A normal or view that is no direction (zero: a camera ray that missed the decor; NaN; infinite) made the
    lookups' indices from NaN, which read anywhere in memory (a segmentation fault now and then). drjit's debug
    mode checks every gather's index: none may be out of bounds, such lanes shade to 0, and the other lanes
    keep their bits."""
    s = P.RealtimeSettings().with_overrides({"dp.resolution": 32, "specular.method": method,
                                             "specular.storage": storage, "specular.prefilter_samples": 16})
    pre = P.precompute(equirect("interior"), s)
    rng = np.random.default_rng(7)
    good_n, good_wo = _rand_dirs(rng, 6), _rand_dirs(rng, 6)
    bad = np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [np.inf, 0.0, 1.0], [1e-30, 0.0, 0.0]])
    n = np.concatenate([good_n, bad, good_n[:4]])
    wo = np.concatenate([good_wo, good_wo[:4], bad])
    r = Float(rng.uniform(0.05, 0.9, 14).astype(np.float32))
    lights = (SpotLight((0.3, 0.2, 0.6), (0.0, 0.0, 0.0), (3.0, 3.0, 3.0), 25.0),)
    capfd.readouterr()
    dr.set_flag(dr.JitFlag.Debug, True)
    try:
        t = P.shade_terms(pre, _A(n), _A(wo), Array3f(0.5, 0.4, 0.3), r, 0.3, lights)
        out = {k: np.asarray(v) for k, v in t.items()}
    finally:
        dr.set_flag(dr.JitFlag.Debug, False)
    log = capfd.readouterr().err
    assert "out-of-bounds" not in log, log[:400]
    ref = P.shade_terms(pre, _A(good_n), _A(good_wo), Array3f(0.5, 0.4, 0.3), Float(np.asarray(r)[:6]), 0.3, lights)
    for k, v in out.items():
        assert np.all(v[:, 6:] == 0.0), (k, v[:, 6:])
        np.testing.assert_array_equal(v[:, :6], np.asarray(ref[k]))
