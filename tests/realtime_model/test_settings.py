"""The knobs: parsing and validation, and that each moves the result the way theory says."""
import math
import re

import numpy as np
import pytest

from realtime_model import dual_paraboloid as dp
from realtime_model import envmap, pipeline as P, sh_irradiance as sh, split_sum as ss
from realtime_model._dr import Array3f, Float
from realtime_model.settings import RealtimeSettings, parse_value


def _rgb(v, i=0):
    return np.array([float(np.asarray(v[k])[i]) for k in range(3)])


def test_defaults_and_overrides():
    s = RealtimeSettings()
    assert s.sh.order == 3 and s.specular.samples == 32 and s.specular.lod_bias == 1.0
    assert s.lut.samples == 1024 and s.lut.precision == "float32"
    t = s.with_overrides({"specular.samples": 64, "dp.border": False})
    assert t.specular.samples == 64 and t.dp.border is False and s.specular.samples == 32
    assert RealtimeSettings.from_dict({"lut": {"size": 16}}).lut.size == 16
    assert set(t.flat()) == set(RealtimeSettings.keys())


@pytest.mark.parametrize("key,text,value", [("specular.samples", "16", 16), ("dp.border", "false", False),
                                            ("specular.lod_bias", "0.5", 0.5), ("lut.precision", "unorm8", "unorm8"),
                                            ("ldr.exposure_ev", "-1", -1.0), ("ldr.capture", "off", False),
                                            ("display.white", "4", 4.0)])
def test_parse_value(key, text, value):
    assert parse_value(key, text) == value


@pytest.mark.parametrize("flat,msg", [({"sh.order": 6}, "sh.order = 6: an integer 1..5"),
                                      ({"dp.resolution": 300}, "power of two"),
                                      ({"lut.precision": "int4"}, "allowed: float32, float16, unorm8"),
                                      ({"specular.nope": 1}, "specular.nope: unknown setting"),
                                      ({"ldr.bits": 0}, "ldr.bits = 0: an integer 1..16"),
                                      ({"ldr.itmo": "banterle"}, "allowed: iorns_rhee, none"),
                                      ({"ldr.base": 0.0}, "ldr.base = 0.0: a number in (0, 1e+06]"),
                                      ({"specular.lod_bias": float("inf")}, "lod_bias = inf: a finite number"),
                                      ({"specular.lod_bias": float("nan")}, "lod_bias = nan: a finite number"),
                                      ({"ldr.exposure_ev": 1e308}, "exposure_ev = 1e+308: a number in [-40, 40]"),
                                      ({"display.exposure_ev": -41}, "exposure_ev = -41: a number in [-40, 40]"),
                                      ({"ldr.boost": 1e300}, "boost = 1e+300: a number in [0, 1e+06]"),
                                      ({"ldr.exponent": float("-inf")}, "exponent = -inf: a finite number"),
                                      ({"display.operator": "aces"}, "allowed: reinhard, clamp"),
                                      ({"display.white": -1}, "display.white = -1: a number in [0, 1e+12]")])
def test_bad_settings_name_the_key(flat, msg):
    with pytest.raises(ValueError, match=re.escape(msg)):
        RealtimeSettings().with_overrides(flat)


# --- SH -------------------------------------------------------------------------------------------

def test_sh_basis_orthonormal_up_to_order_5():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2_000_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Y = np.stack([np.broadcast_to(y, (len(d),)) for y in sh.sh_basis((d[:, 0], d[:, 1], d[:, 2]), 5)])
    assert Y.shape[0] == 25
    assert np.allclose(Y @ Y.T * (4 * math.pi / len(d)), np.eye(25), atol=1.5e-2)


def _map_from(func, H=256, W=512):
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    d = envmap.uv_to_direction(Float(((jj + 0.5) / W).ravel().astype(np.float32)),
                               Float((ii / (H - 1)).ravel().astype(np.float32)))
    x, y, z = (np.asarray(c, np.float64) for c in (d.x, d.y, d.z))
    return envmap.Equirect.from_array(np.repeat(func(x, y, z)[:, None], 3, 1).reshape(H, W, 3).astype(np.float32))


def _exact_E(env, n):
    d, w = envmap.texel_directions_and_weights(env.width, env.height)
    d = np.stack([np.asarray(d[k], np.float64) for k in range(3)], -1)
    L = np.asarray(env.channels[0], np.float64)
    return float(np.sum(L * np.maximum(d @ n, 0) * np.asarray(w, np.float64)))


def test_order_5_is_exact_for_band_4_light_and_order_3_is_not():
    env = _map_from(lambda x, y, z: 2.0 + 35 * z ** 4 - 30 * z ** 2 + 3)  # l = 0, 2, 4 content
    n = np.array([0.0, 0.6, 0.8])
    ref = _exact_E(env, n)
    nd = Array3f(*[float(v) for v in n])
    e = {k: float(np.asarray(sh.eval_sh(sh.sh_convolve(sh.sh_project(env, k)), nd)[0])[0]) for k in (3, 5)}
    assert abs(e[5] - ref) < 2e-3 * ref
    assert abs(e[3] - ref) > 20 * abs(e[5] - ref)


def test_order_3_sum_equals_matrix_form_in_the_pipeline():
    env = _map_from(lambda x, y, z: 1 + 0.5 * x + 0.2 * x * y + np.maximum(z, 0) ** 8)
    a = P.precompute(env, RealtimeSettings().with_overrides({"dp.resolution": 16}))
    assert a.irradiance_matrices is not None
    n = Array3f(0.3, 0.4, math.sqrt(0.75))
    assert np.allclose(_rgb(P.irradiance(a, n)), _rgb(sh.eval_sh(a.irradiance_sh, n)), rtol=1e-5)


def test_window_reduces_ringing_of_a_small_bright_source():
    """Order-3 SH of a small bright spot rings negative opposite to it; windows reduce that (Sloan 2017)."""
    env = _map_from(lambda x, y, z: 0.01 + 1000.0 * (z > math.cos(math.radians(5))))
    L = sh.sh_project(env)
    down = Array3f(0.0, 0.0, -1.0)
    side = Array3f(1.0, 0.0, 0.0)
    e = {w: (float(np.asarray(sh.eval_sh(sh.sh_convolve(L, w), down)[0])[0]),
             float(np.asarray(sh.eval_sh(sh.sh_convolve(L, w), side)[0])[0])) for w in ("none", "hanning", "lanczos")}
    # exact irradiance straight down is ~0.01 pi; order 3 without window goes far above it (positive
    # lobe of the truncated cosine) -- and a window must bring it closer.
    exact_down = 0.01 * math.pi
    assert abs(e["hanning"][0] - exact_down) < abs(e["none"][0] - exact_down)
    assert abs(e["lanczos"][0] - exact_down) < abs(e["none"][0] - exact_down)


def test_downsampling_keeps_the_low_bands(equirect):
    env = equirect("courtyard")
    L1 = sh.sh_project(env)
    for k, tol in ((2, 2e-4), (4, 1e-3), (16, 1e-2)):
        Lk = sh.sh_project(envmap.downsample_box(env, k))
        assert np.max(np.abs(Lk - L1)) < tol * np.abs(L1[0]).max(), k
        # the box filter conserves the quadrature sum, so the DC term is exact
        np.testing.assert_allclose(Lk[0], L1[0], rtol=1e-6)
    assert envmap.downsample_box(env, 4).width == 256 and envmap.downsample_box(env, 4).height == 128


# --- dual paraboloid -----------------------------------------------------------------------------

def _below_horizon_only():
    return _map_from(lambda x, y, z: np.where(z < -0.05, 10.0, 0.0))


def test_border_carries_light_from_beyond_the_horizon():
    env = _below_horizon_only()
    with_b = dp.build(env, 64, border=True)
    without = dp.build(env, 64, border=False)
    rim = Array3f(1.0, 0.0, 0.02)  # just above the horizon, upper paraboloid
    coarse = float(with_b.levels - 1)  # 1 x 1: the mean over the whole square, corners included
    assert _rgb(dp.lookup(with_b, rim, coarse))[0] > 0.1
    assert _rgb(dp.lookup(without, rim, coarse))[0] < 1e-3


def test_box_mips_do_not_conserve_solid_angle_weighted_radiance():
    # light near the horizon: where the paraboloid's texels are smallest, a plain mean overweights it
    env = _map_from(lambda x, y, z: 0.1 + 10.0 * (np.abs(z) < 0.2))

    def totals(m):
        return np.array([(lv * dp.texel_solid_angles(lv.shape[1])[None, ..., None]).sum() for lv in m.level_arrays])
    t_sa = totals(dp.build(env, 64, mip_filter="solid_angle"))
    t_box = totals(dp.build(env, 64, mip_filter="box"))
    assert np.allclose(t_sa, t_sa[0], rtol=1e-5)
    assert abs(t_box[-1] / t_box[0] - 1) > 0.02


# --- filtered importance sampling -----------------------------------------------------------------

def _directions(n, seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.3
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d


def test_more_samples_bring_plain_importance_sampling_to_the_exact_first_sum(equirect):
    """lod 0 + rotated Hammersley is plain Monte Carlo: its mean error falls as N grows."""
    from validation.reference.quadrature import exact_first_sum
    env = equirect("courtyard")
    m = dp.build(env, 256)
    R = _directions(24, 1)
    exact = np.array([exact_first_sum(env, r, 0.4, supersample=2) for r in R])
    err = []
    for N in (4, 64, 1024):
        v = ss.prefiltered_radiance(m, Array3f(*[R[:, k].astype(np.float32) for k in range(3)]), 0.4, N, 0.0,
                                    "hammersley_rotated", "none")
        got = np.stack([np.asarray(v[k]) for k in range(3)], -1)
        err.append(np.sqrt(np.mean(((got - exact) / exact) ** 2)))
    assert err[0] > err[1] > err[2] and err[2] < 0.03, err


def test_lod_bias_blurs_a_sharp_feature():
    env = _map_from(lambda x, y, z: 0.1 + 50.0 * (z > math.cos(math.radians(3))))
    m = dp.build(env, 256)
    R = Array3f(0.0, 0.0, 1.0)
    vals = [float(np.asarray(ss.prefiltered_radiance(m, R, 0.1, 32, b)[0])[0]) for b in (-1.0, 0.0, 1.0, 2.0, 3.0)]
    assert all(a > b for a, b in zip(vals, vals[1:])), vals


def test_rotated_sequence_differs_per_point_and_is_deterministic():
    env = _map_from(lambda x, y, z: 1 + x + 0.5 * y)
    m = dp.build(env, 64)
    R = Array3f([0.0, 0.0], [0.0, 0.0], [1.0, 1.0])
    a = ss.prefiltered_radiance(m, R, 0.5, 8, 0.0, "hammersley_rotated", "none")
    b = ss.prefiltered_radiance(m, R, 0.5, 8, 0.0, "hammersley_rotated", "none")
    assert np.allclose(np.asarray(a[0]), np.asarray(b[0]))
    assert abs(np.asarray(a[0])[0] - np.asarray(a[0])[1]) > 1e-4


# --- LUT ------------------------------------------------------------------------------------------

def test_lut_precision_bounds():
    lut = ss.brdf_lut(16, 256)
    assert np.array_equal(ss.quantize_lut(lut, "float32"), lut)
    assert np.max(np.abs(ss.quantize_lut(lut, "float16") - lut)) <= 2 ** -11
    q8 = ss.quantize_lut(lut, "unorm8")
    assert np.max(np.abs(q8 - lut)) <= 0.5 / 255 + 1e-7
    assert np.allclose(q8 * 255, np.round(q8 * 255), atol=1e-4)


def test_height_correlated_G_reflects_more_than_separable():
    sep = ss.brdf_lut(16, 512, "separable").sum(-1)
    hc = ss.brdf_lut(16, 512, "height_correlated").sum(-1)
    assert np.all(hc >= sep - 1e-6) and np.max(hc - sep) > 0.01


def test_schlick_ggx_G_matches_smith_only_when_smooth_and_frontal():
    """Karis' k = alpha/2 Schlick-GGX agrees with Smith-GGX for low roughness away from grazing, not beyond."""
    S = 16
    sep = ss.brdf_lut(S, 512, "separable").sum(-1)
    sg = ss.brdf_lut(S, 512, "schlick_ggx").sum(-1)
    rough = (np.arange(S) + 0.5) / S
    nov = (np.arange(S) + 0.5) / S
    smooth_frontal = (rough[:, None] <= 0.1) & (nov[None, :] >= 0.5)
    assert np.max(np.abs(sg - sep)[smooth_frontal]) < 1e-2
    assert np.max(np.abs(sg - sep)) > 0.05


def test_bigger_luts_and_bilinear_lookup_approach_the_exact_albedo():
    """Between texel centres the LUT interpolates; the error falls with size, and bilinear beats nearest."""
    from validation.reference.quadrature import specular_albedo_quadrature
    rng = np.random.default_rng(7)
    pts = list(zip(0.1 + 0.85 * rng.random(12), 0.1 + 0.85 * rng.random(12)))
    ref = np.array([specular_albedo_quadrature(nov, r, n_u=1024, n_phi=256) for nov, r in pts])

    def err(size, filt):
        lut = ss.brdf_lut(size, 4096)
        A, B = ss.lut_lookup(lut, Float([p[0] for p in pts]), Float([p[1] for p in pts]), filt)
        return float(np.max(np.abs(np.asarray(A) + np.asarray(B) - ref)))
    e8, e32 = err(8, "bilinear"), err(32, "bilinear")
    assert e32 < e8 / 3
    assert err(8, "nearest") > e8


def test_the_prefiltered_knobs_are_checked():
    from realtime_model.settings import RealtimeSettings
    for key, bad in (("specular.method", "cubemap"), ("specular.storage", "octahedral"),
                     ("specular.lod_mapping", "log"), ("specular.prefilter_samples", 0),
                     ("specular.prefilter_levels", 33), ("specular.prefilter_min_size", 0)):
        with pytest.raises(ValueError, match=key.replace(".", r"\.")):
            RealtimeSettings().with_overrides({key: bad})


def test_the_modules_defaults_are_the_settings_defaults():
    """A function called without the settings gets what a run gets: dual_paraboloid once built level 0 at 4^2
    lookups while dp.supersample said 16."""
    import inspect

    from realtime_model import (dual_paraboloid as dpm, importance_sampling as ism, inverse_tone_mapping as itm,
                                prefiltered as pfm, sh_irradiance as shm, split_sum as ssm, tone_mapping as tmm)
    s = RealtimeSettings()

    def default(f, name):
        return inspect.signature(f).parameters[name].default
    pairs = [
        (dpm.DP_RESOLUTION, s.dp.resolution), (dpm.DP_SUPERSAMPLE, s.dp.supersample),
        (default(dpm.build_level0, "supersample"), s.dp.supersample), (default(dpm.build, "border"), s.dp.border),
        (ssm.SPECULAR_SAMPLES, s.specular.samples), (ssm.LUT_SIZE, s.lut.size), (ssm.LUT_SAMPLES, s.lut.samples),
        (ism.LOD_BIAS, s.specular.lod_bias), (shm.SH_ORDER, s.sh.order),
        (default(pfm.prefilter, "levels"), s.specular.prefilter_levels),
        (default(pfm.prefilter, "n_samples"), s.specular.prefilter_samples),
        (default(pfm.prefilter, "min_side"), s.specular.prefilter_min_size),
        (default(pfm.prefilter, "lod_mapping"), s.specular.lod_mapping),
        (default(itm.reconstruct_hdr, "boost"), s.ldr.boost), (default(itm.reconstruct_hdr, "base"), s.ldr.base),
        (default(itm.reconstruct_hdr, "exponent"), s.ldr.exponent), (default(itm.capture_ldr, "bits"), s.ldr.bits),
        (default(tmm.display_encode, "operator"), s.display.operator),
        (default(tmm.display_encode, "white"), s.display.white),
    ]
    assert [a for a, _ in pairs] == [b for _, b in pairs]
