"""End-to-end conventions: the real-time model and GT agree wherever the model's approximations are exact."""

import numpy as np
import pytest

from realtime_model import envmap, pipeline as P
from realtime_model._dr import Array3f, Float
from validation.gt import scene as G

L_CONST = np.array([0.5, 1.0, 2.0])
MATERIALS = [P.Material("oak", (0.45, 0.30, 0.18), 0.45, 0.0), P.Material("steel", (0.56, 0.57, 0.58), 0.35, 1.0),
             P.Material("gloss", (0.20, 0.11, 0.06), 0.08, 0.0), P.Material("rust", (0.42, 0.20, 0.09), 0.85, 0.2)]


def _rgb(v):
    return np.array([float(np.asarray(v[k])[0]) for k in range(3)])


def _wo(theta, phi):
    return Array3f(*[float(x) for x in G.view_direction(theta, phi)])


@pytest.fixture(scope="module")
def constant(tmp_path_factory):
    from validation.io.exr import write_exr_rgb
    path = tmp_path_factory.mktemp("env") / "constant.exr"
    rgb = np.broadcast_to(L_CONST, (64, 128, 3)).astype(np.float32)
    write_exr_rgb(path, rgb)
    return path, P.precompute(envmap.Equirect.from_array(rgb), P.RealtimeSettings().with_overrides({"dp.resolution": 64}))


@pytest.mark.parametrize("mat", MATERIALS, ids=lambda m: m.name)
@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0])
def test_constant_env_furnace_end_to_end(constant, mat, theta):
    """Under constant L the split sum is exact up to the LUT: L ((1-m) c + F0 A + B)."""
    path, pre = constant
    rt = _rgb(P.shade_plane(pre, mat, _wo(theta, 0.0)))
    gt = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(mat.base_color, mat.roughness, mat.metallic),
                       theta, 0.0, spp=128, pixels=16, seed=7)
    # LUT integration error (<= 9e-3 of the albedo, tests/realtime_model/test_split_sum.py) + 4 sigma
    tol = 4 * np.asarray(gt.stderr) + 9e-3 * L_CONST
    assert np.all(np.abs(rt - np.asarray(gt.rgb)) <= tol), (rt, gt.rgb)


def _band_limited_env(H=256, W=512):
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    d = envmap.uv_to_direction(Float(((jj + 0.5) / W).ravel().astype(np.float32)),
                               Float((ii / (H - 1)).ravel().astype(np.float32)))
    x, y, z = (np.asarray(c, np.float64) for c in (d.x, d.y, d.z))
    rgb = np.stack([1.0 + 0.8 * x + 0.3 * z, 1.0 + 0.5 * y * z + 0.4 * z, 1.2 + 0.6 * (x * x - y * y) - 0.3 * x], -1)
    return rgb.reshape(H, W, 3).astype(np.float32)


def test_sh_diffuse_is_exact_for_band_limited_light(write_exr):
    """For l <= 2 radiance, order-3 SH irradiance is exact: the diffuse term equals GT of a Lambertian plane."""
    rgb = _band_limited_env()
    path = write_exr(rgb)
    pre = P.precompute(envmap.Equirect.from_array(rgb), P.RealtimeSettings().with_overrides({"dp.resolution": 64}))
    c = (0.6, 0.5, 0.4)
    mat = P.Material("lambert", c, 1.0, 0.0)
    rt = _rgb(P.shade_plane_terms(pre, mat, _wo(30.0, 0.0))["diffuse"])
    gt = G.render_case(G.envmap_dict(path), {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(c)}},
                       30.0, 0.0, spp=256, pixels=16, seed=8)
    assert np.all(np.abs(rt - np.asarray(gt.rgb)) <= 4 * np.asarray(gt.stderr) + 1e-3 * rt), (rt, gt.rgb, gt.stderr)


@pytest.mark.parametrize("phi", [0.0, 90.0, 180.0, 270.0])
def test_view_azimuth_convention_agrees(write_exr, phi):
    """A glossy metal under light varying with azimuth: RT follows GT's azimuth, not its mirror image."""
    rgb = _band_limited_env()
    path = write_exr(rgb)
    pre = P.precompute(envmap.Equirect.from_array(rgb), P.RealtimeSettings().with_overrides({"dp.resolution": 128, "specular.samples": 128}))
    mat = P.Material("mirror-ish", (0.9, 0.9, 0.9), 0.1, 1.0)
    rt = _rgb(P.shade_plane(pre, mat, _wo(50.0, phi)))
    gt = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(mat.base_color, mat.roughness, mat.metallic),
                       50.0, phi, spp=256, pixels=16, seed=9)
    assert np.allclose(rt, gt.rgb, rtol=0.02), (phi, rt, gt.rgb)
