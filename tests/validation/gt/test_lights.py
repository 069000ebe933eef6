"""Analytic point and spot lights of the real-time model against Mitsuba's point and spot emitters."""
import math

import numpy as np

from validation.config import EnvmapSpec
import pytest

from validation.gt.plugins import load
from validation.gt.variant import mi

from realtime_model import lights, pipeline as P
from realtime_model._dr import Array3f, Float
from validation.gt import scene as G


def _gt_with(emitter, mat, theta, phi):
    T = mi.ScalarTransform4f
    scene = load({
        "type": "scene", "integrator": {"type": "direct"},
        "sensor": G.sensor_dict(theta, phi, 256, 16, seed=3),
        "light": emitter,
        "decor": {"type": "rectangle", "to_world": T().scale([10.0, 10.0, 1.0]),
                  "bsdf": G.decor_bsdf_dict(mat.base_color, mat.roughness, mat.metallic)},
    })
    img = np.array(mi.render(scene, spp=256, seed=3))
    mean, se, _, _ = G.reduce_image(img)
    return mean, se


def _rt(light, mat, theta, phi):
    wo = Array3f(*[float(x) for x in G.view_direction(theta, phi)])
    v = lights.radiance_from_light(light, Array3f(0.0, 0.0, 0.0), wo, Array3f(*mat.base_color),
                                   mat.roughness, mat.metallic)
    return np.array([float(np.asarray(v[k])[0]) for k in range(3)])


MAT = P.Material("satin", (0.45, 0.30, 0.18), 0.45, 0.0)


@pytest.mark.parametrize("theta,phi", [(0.0, 0.0), (60.0, 200.0)])
def test_point_light_matches_mitsuba(theta, phi):
    light = lights.PointLight((0.6, -0.3, 1.2), (10.0, 8.0, 6.0))
    gt, se = _gt_with({"type": "point", "position": list(light.position),
                       "intensity": {"type": "rgb", "value": list(light.intensity)}}, MAT, theta, phi)
    rt = _rt(light, MAT, theta, phi)
    # the GT's footprint is a 2 um square: it sees the patch centre, as the model does (light alone:
    # every ray's estimate is deterministic, so float32 is the only difference)
    assert np.allclose(rt, gt, rtol=1e-4), (rt, gt)


@pytest.mark.parametrize("offset_deg", [5.0, 17.0, 25.0])
def test_spot_falloff_matches_mitsuba(offset_deg):
    """A spot aimed so that the patch sits inside the beam, in the linear ramp, and outside the cutoff."""
    pos = np.array([0.0, 0.0, 1.5])
    off = math.tan(math.radians(offset_deg)) * 1.5
    light = lights.SpotLight(tuple(pos), (off, 0.0, 0.0), (20.0, 20.0, 20.0), cutoff_angle=20.0)
    T = mi.ScalarTransform4f
    emitter = {"type": "spot", "to_world": T().look_at(origin=list(pos), target=list(light.target), up=[0, 1, 0]),
               "intensity": {"type": "rgb", "value": list(light.intensity)}, "cutoff_angle": 20.0}
    gt, se = _gt_with(emitter, MAT, 30.0, 0.0)
    rt = _rt(light, MAT, 30.0, 0.0)
    assert np.allclose(rt, gt, rtol=1e-4, atol=1e-7), (offset_deg, rt, gt)
    if offset_deg > 20.0:
        assert np.all(rt == 0.0)


def test_spot_falloff_is_linear_in_angle():
    cos = Float([math.cos(math.radians(a)) for a in (0.0, 15.0, 17.5, 20.0, 30.0)])
    f = np.asarray(lights.spot_falloff(cos, 20.0, 15.0))
    assert np.allclose(f, [1.0, 1.0, 0.5, 0.0, 0.0], atol=1e-5)


def test_spot_with_env_map_end_to_end(write_exr):
    """A case with a spot light on top of an env map: the light term adds exactly what GT adds."""
    from validation.cases.harness import RealtimeHarness
    rgb = np.full((64, 128, 3), 0.05, np.float32)
    path = write_exr(rgb)
    spot = lights.SpotLight((0.4, -0.3, 0.6), (0.0, 0.0, 0.0), (6.0, 5.5, 4.5), 25.0, 18.0)
    h = RealtimeHarness(P.RealtimeSettings().with_overrides({"dp.resolution": 64}))
    pre = h.precomputed(EnvmapSpec("dim", path))
    with_l = h.shade(pre, MAT, 40.0, 120.0, (spot,))
    without = h.shade(pre, MAT, 40.0, 120.0)
    g1 = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(MAT.base_color, MAT.roughness, MAT.metallic),
                       40.0, 120.0, 256, 16, 4, (spot,))
    g0 = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(MAT.base_color, MAT.roughness, MAT.metallic),
                       40.0, 120.0, 256, 16, 4)
    added_gt = np.asarray(g1.rgb) - np.asarray(g0.rgb)
    added_rt = np.asarray(with_l.rgb) - np.asarray(without.rgb)
    assert np.allclose(added_rt, with_l.lights, rtol=1e-6)
    se = np.hypot(np.asarray(g1.stderr), np.asarray(g0.stderr))
    assert np.all(np.abs(added_rt - added_gt) <= 4 * se + 2e-3 * added_gt), (added_rt, added_gt, se)
