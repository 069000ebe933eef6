"""The GT of an angle case is the radiance of the patch centre, at every view zenith up to 89.9 degrees, with lights.

The GT's orthographic film is scaled by cos(theta) along the tilt axis, so that its footprint on the
table stays the square of half-side ``PATCH_HALF_SIZE`` (an unscaled film images a strip
1/cos(theta) long: 1.15 m at 89 degrees for a 0.02 m film, over which a light 0.45 m away changes by
tens of percent). Checked three ways:

- geometry: the rays through the film's corners hit the table inside the square;
- lights alone (no env map, so the direct integrator is deterministic per ray): the GT equals the
  float64 value at the patch centre (:mod:`validation.reference.lights`) to 1e-4, near and far,
  above and beside, point and spot, dielectric and metal;
- the acceptance grid (captured map + lights): GT equals the float64 quadrature of the map plus the
  lights' centre value within 3 sigma, and the exact reference (Monte Carlo) agrees with GT within
  3 sigma; a reduced grid by default, the full one ``nightly``.
"""
import math

import numpy as np
import pytest

from realtime_model import envmap as _envmap
from realtime_model import pipeline as P
from realtime_model.lights import PointLight, SpotLight
from realtime_model.tone_mapping import luminance
from validation.cases.ladder import exact_reference
from validation.gt import scene as G
from validation.gt.plugins import load
from validation.gt.variant import mi
from validation.io.exr import read_envmap
from validation.reference.lights import footprint_light_stats, lights_radiance_float64
from validation.reference.monte_carlo import EnvSampler
from validation.reference.quadrature import exact_irradiance_up, reference_radiance

THETAS = (0.0, 60.0, 80.0, 85.0, 89.0, 89.9)
#: Point and spot lights 0.2-1 m from the patch, above it and beside it (W/sr, metres).
LIGHTS = {
    "point_above_0.2m": PointLight((0.0, 0.0, 0.2), (0.08, 0.08, 0.08)),
    "point_beside_0.45m": PointLight((0.0, 0.42, 0.16), (0.4, 0.38, 0.35)),
    "point_behind_viewer_1m": PointLight((-0.8, -0.2, 0.57), (2.0, 2.0, 2.0)),
    "spot_above_0.6m": SpotLight((0.05, 0.0, 0.6), (0.0, 0.0, 0.0), (1.5, 1.4, 1.2), 25.0, 18.0),
    "spot_beside_0.35m": SpotLight((0.3, -0.15, 0.1), (0.0, 0.0, 0.0), (0.6, 0.6, 0.6), 30.0, None),
    "spot_grazing_1m": SpotLight((0.97, 0.0, 0.25), (0.0, 0.0, 0.0), (8.0, 7.5, 7.0), 20.0, 12.0),
    # aimed 20 degrees off the patch: it sits half-way down the falloff's linear ramp (15 to 25 degrees)
    "spot_ramp_0.5m": SpotLight((0.0, 0.0, 0.5), (0.5 * math.tan(math.radians(20.0)), 0.0, 0.0), (3.0, 3.0, 3.0),
                                25.0, 15.0),
}
MATERIALS = {
    "satin_oak": P.Material("satin_oak", (0.45, 0.30, 0.18), 0.45, 0.0),
    "gold": P.Material("gold", (0.967, 0.802, 0.324), 0.3, 1.0),
}


def _lights_only(light, mat, theta, phi, spp=4, pixels=16):
    """GT of the lights alone: no env map, so every ray's estimate is deterministic."""
    d = G.scene_dict({"type": "constant"}, G.decor_bsdf_dict(mat.base_color, mat.roughness, mat.metallic),
                     theta, phi, spp, pixels, 1, (light,))
    del d["emitter"]
    img = np.array(mi.render(load(d), spp=spp, seed=1), np.float64)
    return img.reshape(-1, 3).mean(axis=0)


@pytest.mark.parametrize("theta", THETAS)
@pytest.mark.parametrize("phi", [0.0, 135.0])
def test_film_footprint_is_the_patch_at_every_theta(theta, phi):
    """Rays through the film's corners and edges land within the square of half-side PATCH_HALF_SIZE."""
    sensor = load(G.sensor_dict(theta, phi, 1, 8))
    a = G.PATCH_HALF_SIZE
    ph = math.radians(phi)
    along, across = np.array([math.cos(ph), math.sin(ph)]), np.array([-math.sin(ph), math.cos(ph)])
    hits = []
    for u in (0.0, 0.5, 1.0):
        for v in (0.0, 0.5, 1.0):
            ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5, 0.5))
            o, d = np.array(ray.o).ravel(), np.array(ray.d).ravel()
            p = o - o[2] / d[2] * d
            hits.append((p[:2] @ along, p[:2] @ across))
    hits = np.array(hits)
    # the corners reach the square's edges in both directions (float32 origins: ~5e-7 m at 89.9 degrees)
    assert np.all(np.abs(hits) <= a * 1.3), hits
    assert np.abs(hits[:, 0]).max() >= 0.7 * a and np.abs(hits[:, 1]).max() >= 0.7 * a, hits


@pytest.mark.parametrize("theta", THETAS)
@pytest.mark.parametrize("light", ["point_above_0.2m", "point_beside_0.45m", "spot_beside_0.35m",
                                   "spot_grazing_1m", "spot_ramp_0.5m"])
@pytest.mark.parametrize("mat", sorted(MATERIALS))
def test_lights_alone_gt_is_the_patch_centre_value(theta, light, mat):
    m, L = MATERIALS[mat], LIGHTS[light]
    wo = P.view_direction(theta, 0.0)
    gt = _lights_only(L, m, theta, 0.0)
    ref = lights_radiance_float64((L,), wo, m.base_color, m.roughness, m.metallic)
    assert float(luminance(ref)) > 0
    assert np.allclose(gt, ref, rtol=1e-4, atol=1e-7 * float(luminance(ref))), (gt, ref)


def test_the_strip_of_an_unscaled_film_is_what_the_scaling_fixes(monkeypatch):
    """With the film unscaled (the GT before this check), the same GT is off by percents at 89 degrees:
    the check above can fail."""
    m, L = MATERIALS["satin_oak"], LIGHTS["point_beside_0.45m"]
    wo = P.view_direction(89.0, 0.0)
    ref = lights_radiance_float64((L,), wo, m.base_color, m.roughness, m.metallic)
    monkeypatch.setattr(G, "PATCH_HALF_SIZE", 0.01)
    monkeypatch.setattr(G, "CAMERA_DISTANCE", 4.0)
    real = G.sensor_dict

    def unscaled(theta_deg, phi_deg, spp, pixels=G.GT_PIXELS, seed=0):
        d = real(theta_deg, phi_deg, spp, pixels, seed)
        T = mi.ScalarTransform4f
        up = [0.0, 0.0, 1.0]
        origin = [G.CAMERA_DISTANCE * float(x) for x in P.view_direction(theta_deg, phi_deg)]
        d["to_world"] = T().look_at(origin=origin, target=[0, 0, 0], up=up) @ T().scale([0.01, 0.01, 1.0])
        d["far_clip"] = 100.0
        return d
    monkeypatch.setattr(G, "sensor_dict", unscaled)
    gt = _lights_only(L, m, 89.0, 0.0)
    assert abs(float(luminance(gt)) / float(luminance(ref)) - 1) > 0.02


def test_the_ramp_spot_is_in_its_ramp():
    from validation.reference.lights import spot_falloff_float64
    L = LIGHTS["spot_ramp_0.5m"]
    axis = np.subtract(L.target, L.position)
    cos = -np.asarray(L.position) @ axis / (np.linalg.norm(L.position) * np.linalg.norm(axis))
    assert spot_falloff_float64(cos, L.cutoff_angle, L.beam_width) == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("theta,phi", [(60.0, 30.0), (85.0, 200.0)])
def test_footprint_stats_see_what_the_film_sees(monkeypatch, theta, phi):
    """The footprint's mean of a light (Gauss-Legendre over the square) is what the film renders when the
    footprint is made 5,000x larger (2 cm), where the light varies across it by tens of percent."""
    m, L = MATERIALS["satin_oak"], LIGHTS["point_beside_0.45m"]
    half = 0.01
    st = footprint_light_stats((L,), P.view_direction(theta, phi), m.base_color, m.roughness, m.metallic, half, phi)
    assert st["spread_luminance"] > 0.05 * float(luminance(st["centre"]))
    monkeypatch.setattr(G, "PATCH_HALF_SIZE", half)
    monkeypatch.setattr(G, "CAMERA_DISTANCE", 1.0)
    gt = _lights_only(L, m, theta, phi, spp=16, pixels=64)
    # the film's 64 x 64 pixel means against the quadrature's mean: equal to the pixels' midpoint-rule error
    np.testing.assert_allclose(gt, st["mean"], rtol=2e-3)
    assert abs(float(luminance(st["mean"])) / float(luminance(st["centre"])) - 1) > 5e-4


@pytest.fixture(scope="module")
def small_map(tmp_path_factory, envmap_path):
    """A captured map (the courtyard, with a sun) box-filtered to 256 x 128, so that the float64 quadrature
    is quick; GT and references read the same array."""
    from validation.io.exr import write_exr_rgb
    rgb = read_envmap(envmap_path("courtyard")).astype(np.float64)
    H, W = rgb.shape[:2]
    small = rgb.reshape(128, H // 128, 256, W // 256, 3).mean(axis=(1, 3)).astype(np.float32)
    p = tmp_path_factory.mktemp("footprint") / "courtyard_256.exr"
    write_exr_rgb(p, small)
    env = _envmap.Equirect.from_array(small, 0.0)
    return p, env, EnvSampler.build(env), exact_irradiance_up(env)


_QUADRATURE: dict = {}


def _map_quadrature(env, m, theta, phi):
    """The float64 quadrature of the map (16x supersampled: at 89.9 degrees a metal's lobe lies along the
    horizon, where 4x is 0.8 % low on this map), cached per material and view."""
    key = (m.name, theta, phi)
    if key not in _QUADRATURE:
        _QUADRATURE[key] = reference_radiance(env, m.base_color, m.roughness, m.metallic,
                                              P.view_direction(theta, phi), supersample=16)
    return _QUADRATURE[key]


def _grid_case(small_map, mat, light, theta, phi=0.0, spp=256, confirm=False):
    """(z of GT against the patch-centre value, z of the exact reference against GT) of one case."""
    path, env, sampler, E = small_map
    m, L = MATERIALS[mat], LIGHTS[light]
    seed = G.case_seed("footprint", mat, light, theta, phi, *(("confirm",) if confirm else ()))
    gt = G.render_case(G.envmap_dict(str(path)), G.decor_bsdf_dict(m.base_color, m.roughness, m.metallic),
                       theta, phi, spp, 32, seed, (L,))
    wo = P.view_direction(theta, phi)
    centre = _map_quadrature(env, m, theta, phi) + lights_radiance_float64((L,), wo, m.base_color, m.roughness,
                                                                           m.metallic)
    z_quad = (gt.luminance - float(luminance(centre))) / gt.stderr_luminance
    diffuse = [(1.0 - m.metallic) * c / np.pi * e for c, e in zip(m.base_color, E)]
    ex = exact_reference(sampler, m, theta, phi, gt, diffuse, (L,), seed)
    return z_quad, ex.z


def _check_grid(small_map, mats, lights, thetas):
    """Every case within 3 sigma of both references. As in a run (:mod:`validation.analysis.gt_check`), a case
    beyond 3 sigma is rendered again with an independent seed, and fails only if that render is beyond 3 sigma
    too; the first renders' outliers must be as few as noise explains (0.27 % of the z each)."""
    rows = [(mat, light, th, *_grid_case(small_map, mat, light, th)) for mat in mats for light in lights
            for th in thetas]
    outliers = [r for r in rows if abs(r[3]) > 3.0 or abs(r[4]) > 3.0]
    assert len(outliers) <= max(1, int(3 * 0.0027 * 2 * len(rows) + 0.5)), outliers
    again = [(m, lt, t, *_grid_case(small_map, m, lt, t, confirm=True)) for m, lt, t, *_ in outliers]
    bad = [r for r in again if abs(r[3]) > 3.0 or abs(r[4]) > 3.0]
    assert not bad, "GT vs patch centre (z_quad) or vs exact (z_exact) beyond 3 sigma twice: " + "; ".join(
        f"{m} {lt} theta={t:g}: z_quad {zq:+.2f} z_exact {ze:+.2f}" for m, lt, t, zq, ze in bad)


@pytest.mark.parametrize("mat", sorted(MATERIALS))
def test_gt_with_lights_is_the_patch_centre_at_grazing(small_map, mat):
    _check_grid(small_map, [mat], ["point_beside_0.45m", "spot_above_0.6m"], (85.0, 89.9))


@pytest.mark.nightly
def test_gt_with_lights_is_the_patch_centre_full_grid(small_map):
    """The acceptance grid: 7 lights x 2 materials x 6 view zeniths."""
    _check_grid(small_map, sorted(MATERIALS), sorted(LIGHTS), THETAS)
