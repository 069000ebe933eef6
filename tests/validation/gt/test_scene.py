"""GT renders: furnace identities, specular albedo by quadrature, and agreement with the float64 reference."""
import math

import numpy as np
import pytest

from validation.gt import scene as G
from validation.reference.quadrature import reference_radiance
from validation.reference.quadrature import specular_albedo_quadrature as albedo_quadrature

L_CONST = np.array([0.5, 1.0, 2.0])


@pytest.fixture
def constant_env(write_exr):
    return write_exr(np.broadcast_to(L_CONST, (64, 128, 3)).copy())


def _agree(gt, expect, k=4.0, rel_floor=0.0):
    se = np.asarray(gt.stderr)
    diff = np.abs(np.asarray(gt.rgb) - expect)
    assert np.all(diff <= k * se + rel_floor * np.abs(expect)), (gt.rgb, gt.stderr, expect)


@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0])
def test_white_furnace_lambert(constant_env, theta):
    """A white Lambertian plane under constant radiance L reflects exactly L."""
    gt = G.render_case(G.envmap_dict(constant_env), {"type": "diffuse", "reflectance": {"type": "rgb", "value": 1.0}},
                       theta, 30.0, spp=64, pixels=16, seed=1)
    assert np.allclose(gt.rgb, L_CONST, rtol=2e-3)
    _agree(gt, L_CONST, rel_floor=1e-6)


@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0])
def test_white_furnace_decor_ggx_diffuse_lobe(constant_env, theta):
    """The model's diffuse lobe with c = 1 and metallic = 0 is Lambert: L (1 + specular albedo at F0 = 0.04)."""
    gt = G.render_case(G.envmap_dict(constant_env), G.decor_bsdf_dict((1, 1, 1), 0.6, 0.0), theta, 0.0,
                       spp=128, pixels=16, seed=2)
    spec = albedo_quadrature(math.cos(math.radians(theta)), 0.6, F0=0.04)
    _agree(gt, L_CONST * (1 + spec), k=4.0, rel_floor=1e-4)


@pytest.mark.parametrize("roughness", [0.2, 0.6])
@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0])
def test_constant_env_specular_is_directional_albedo(constant_env, roughness, theta):
    """White metal (F0 = 1) under constant L: L times the directional albedo by quadrature."""
    gt = G.render_case(G.envmap_dict(constant_env), G.decor_bsdf_dict((1, 1, 1), roughness, 1.0), theta, 0.0,
                       spp=128, pixels=16, seed=3)
    albedo = albedo_quadrature(math.cos(math.radians(theta)), roughness)
    _agree(gt, L_CONST * albedo, k=4.0, rel_floor=2e-4)


@pytest.mark.parametrize("name,c,r,m,theta,phi", [
    ("courtyard", (0.45, 0.30, 0.18), 0.45, 0.0, 30.0, 90.0),
    ("interior", (0.56, 0.57, 0.58), 0.35, 1.0, 60.0, 200.0),
    ("studio", (0.42, 0.20, 0.09), 0.85, 0.2, 75.0, 10.0),
])
def test_gt_agrees_with_float64_reference_on_captured_maps(envmap_path, equirect, name, c, r, m, theta, phi):
    gt = G.render_case(G.envmap_dict(envmap_path(name)), G.decor_bsdf_dict(c, r, m), theta, phi,
                       spp=512, pixels=32, seed=4)
    ref = reference_radiance(equirect(name), c, r, m, G.view_direction(theta, phi))
    # the reference's own discretisation error is ~1e-3 relative for these lobes
    _agree(gt, ref, k=4.0, rel_floor=2e-3)
    assert np.all(np.asarray(gt.stderr) < 0.01 * np.asarray(gt.rgb))


def test_env_rotation_is_applied_like_the_lookup(envmap_path, equirect):
    gt = G.render_case(G.envmap_dict(envmap_path("courtyard"), 120.0), G.decor_bsdf_dict((0.5, 0.5, 0.5), 0.3, 1.0),
                       60.0, 0.0, spp=512, pixels=32, seed=5)
    ref = reference_radiance(equirect("courtyard", 120.0), (0.5, 0.5, 0.5), 0.3, 1.0, G.view_direction(60.0, 0.0))
    ref0 = reference_radiance(equirect("courtyard", 0.0), (0.5, 0.5, 0.5), 0.3, 1.0, G.view_direction(60.0, 0.0))
    assert not np.allclose(ref, ref0, rtol=0.05)  # the rotation matters for this view
    _agree(gt, ref, k=4.0, rel_floor=2e-3)


def test_reduce_image_standard_error():
    rng = np.random.default_rng(0)
    img = rng.normal(loc=[1.0, 2.0, 3.0], scale=[0.1, 0.2, 0.3], size=(64, 64, 3))
    mean, se, y, se_y = G.reduce_image(img)
    assert np.allclose(mean, [1, 2, 3], atol=0.02)
    assert np.allclose(se, np.array([0.1, 0.2, 0.3]) / 64, rtol=0.05)


def test_view_direction_convention():
    assert np.allclose(G.view_direction(0, 123), [0, 0, 1])
    assert np.allclose(G.view_direction(90, 0), [1, 0, 0], atol=1e-12)
    assert np.allclose(G.view_direction(90, 90), [0, 1, 0], atol=1e-12)


def test_case_seed_is_deterministic():
    assert G.case_seed("q", "oak", 1.0) == G.case_seed("q", "oak", 1.0) != G.case_seed("q", "oak", 2.0)


def test_a_reused_world_renders_every_view_as_a_fresh_scene_does(envmap_path):
    """Views rendered through one loaded world (:func:`loaded_world`, only the camera loaded per view) are the
    same to the bit as renders of the whole scene loaded for each view, with or without lights."""
    from realtime_model.lights import SpotLight
    from validation.gt import passes
    from validation.gt.plugins import load
    em = G.envmap_dict(str(envmap_path("courtyard")), 20.0)
    bsdf = G.decor_bsdf_dict((0.5, 0.4, 0.3), 0.3, 0.2)
    spot = SpotLight((0.3, -0.2, 0.5), (0.0, 0.0, 0.0), (2.0, 1.5, 1.0), 25.0, 18.0)
    for lights in ((), (spot,)):
        key = ("test-world", len(lights))
        for theta, phi, seed in ((0.0, 0.0, 3), (75.0, 200.0, 11), (85.0, 10.0, 4)):
            whole = passes.render(load(G.scene_dict(em, bsdf, theta, phi, 64, 8, seed, lights)), 64, seed)
            reused = G.render_case(em, bsdf, theta, phi, 64, 8, seed, lights, world_key=key)
            assert np.array_equal(G.reduce_image(whole)[0], reused.rgb)
    assert list(G._WORLDS) == [("test-world", 1)]  # one world at a time: the last one


def test_one_kernel_serves_every_material_of_a_bsdf_type_under_every_map(envmap_path):
    """Rendered world by world (:func:`render_world_major`), a world's kernel is its structure's: other
    decor_ggx materials (colour, roughness, a metallic below 1) under another map trace the kernels the first
    world traced, and each result is the same to the bit as the request rendered on its own. A second world
    left loaded would be in every kernel (the reason one is kept)."""
    import drjit as dr
    reqs = [G.AngleRender(str(envmap_path(n)), 0.0, G.decor_bsdf_dict(c, r, m), th, 0.0, 32, 8, seed)
            for n in ("courtyard", "interior") for c, r, m in (((0.5, 0.4, 0.3), 0.3, 0.2), ((0.1, 0.2, 0.3), 0.8, 0.0))
            for th, seed in ((30.0, 1), (80.0, 2))]

    def hashes(rs):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            got = G.render_world_major(None, rs)
            return got, {h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}

    G.clear_worlds()
    first, h_first = hashes(reqs[:2])
    rest, h_rest = hashes(reqs[2:])
    assert h_first and h_rest <= h_first, (h_first, h_rest)
    assert len(G._WORLDS) == 1
    G.clear_worlds()
    for r, (rec, cached) in zip(reqs, first + rest):
        assert not cached and np.array_equal(G.render_cached(None, r)[0].rgb, rec.rgb)
    keep = G.loaded_world(G.envmap_dict(str(envmap_path("studio"))), G.decor_bsdf_dict((0.9, 0.9, 0.9), 0.5, 0.0))
    _, h_two = hashes(reqs[2:3])  # with a second world alive: another kernel
    assert not h_two <= h_first
    del keep
