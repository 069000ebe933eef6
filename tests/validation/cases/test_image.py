"""Image cases: GT and real-time through one sensor, against the angle cases, and run from a suite."""
import json
import numpy as np
import pytest
from realtime_model import pipeline as P
from realtime_model.off_axis import Screen
from validation.cases import decor
from validation.io.maps import DecorMaps
from validation.cases.image import ImageCase
from validation.gt import image_scene
from validation.cases.harness import RealtimeHarness
from validation.config import EnvmapSpec
from validation.cases.views import View, eye_at, flashlight, named_views
from validation.gt.plugins import load
from validation.gt.variant import mi
from realtime_model.tone_mapping import luminance


def render_gt(case, screen, width, spp, seed, physical=False):
    """GT image and per-pixel standard error of an image case (:func:`validation.gt.image_scene.render_gt`)."""
    r = case.render(screen, width, spp, seed)
    out = image_scene.render_gt(r.as_physical() if physical else r)
    return out["gt"], out["gt_stderr"]



def render_rt(case, screen, width, spp, seed, pre):
    return image_scene.render_rt(case.render(screen, width, spp, seed), pre)



def _uniform_decor(c, r, m, res=8):
    return DecorMaps("uniform", np.full((res, res, 3), c, np.float32), np.full((res, res), r, np.float32),
                           np.full((res, res), m, np.float32),
                           np.broadcast_to(np.array([0, 0, 1], np.float32), (res, res, 3)).copy(), (0.3, 0.3))



def test_uniform_decor_image_agrees_with_the_angle_case_shader(write_exr):
    """A flat uniform decor under constant light: both sides give the furnace value in every pixel."""
    L = 0.8
    path = write_exr(np.full((32, 64, 3), L, np.float32))
    env = EnvmapSpec("const", path)
    case = ImageCase(_uniform_decor((0.45, 0.30, 0.18), 0.45, 0.0), env, View("v", eye_at(60.0)))
    screen = Screen.table(1.2, 0.7)
    gt, se = render_gt(case, screen, 24, 256, 1)
    pre = RealtimeHarness(P.RealtimeSettings().with_overrides({"dp.resolution": 64})).precomputed(EnvmapSpec("c", path))
    rt = render_rt(case, screen, 24, 16, 1, pre)
    assert gt.shape == rt.shape == (14, 24, 3)
    y_gt, y_rt = luminance(gt), luminance(rt)
    # every pixel sees a different view angle; both sides agree to the LUT's and the 32 samples' accuracy
    assert abs(y_rt.mean() / y_gt.mean() - 1) < 0.02
    assert np.all(np.abs(y_rt - y_gt) < 4.5 * se + 0.02 * y_gt)
    assert np.median(se / y_gt) < 0.03



def test_image_cases_run_from_a_suite(tmp_path, suite_toml):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml("interior", name="img", top="ladder = false", extra="""
[images]
decors = ["tile_grout"]
envmaps = ["interior"]
views = ["fig6_cam70_light45", "grazing_85"]
width = 24
spp = 16
"""))
    from validation.cli import main
    out, cache = tmp_path / "out", tmp_path / "cache"
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--gt-cache", str(cache)]) == 0
    data = json.loads((out / "results.json").read_text())
    # a second run renders no GT image it already has, and gets the same numbers
    assert main(["run", str(suite), "--out", str(tmp_path / "again"), "--quiet", "--gt-cache", str(cache)]) == 0
    again = json.loads((tmp_path / "again" / "results.json").read_text())
    assert [r["gt_cached"] for r in data["images"]] == [False, False]
    assert [r["gt_cached"] for r in again["images"]] == [True, True]
    assert [r["metrics"] for r in again["images"]] == [r["metrics"] for r in data["images"]]
    assert data["images_noise"]["target"] == 0.05 and data["images_noise"]["spp_needed"] >= 16
    assert [r["view"] for r in data["images"]] == ["fig6_cam70_light45", "grazing_85"]
    for r in data["images"]:
        assert {"rel_mse", "delta_E_ITP_mean", "flip_hdr_mean", "gt_rel_stderr_median"} <= set(r["metrics"])
        assert all(np.isfinite(v) for v in r["metrics"].values())
        assert (out / r["files"]["gt"]).exists() and (out / r["files"]["rt"]).exists()
        # the normal-map path runs for every decor; the light code where the view has a light
        lights = ["lights"] if r["light"] is not None else []
        assert r["stages"] == {"model": ["sh", "dual_paraboloid", "lut", *lights, "normal_map"], "gt_bsdf": "decor_ggx"}
        assert r["noise_floor"]["mean_abs_rel"] > 0
        assert r["physical"]["bsdf"] == "principled" and (out / r["files"]["physical"]).exists()
        assert np.isfinite(r["physical"]["model_error"]["mean_rel"])
    assert "what the person at the table sees" in (out / "report.html").read_text()
    assert named_views()["grazing_85"].light is None
    # the pictures are tone mapped as the suite's display settings say (they were Reinhard whatever was set)
    from realtime_model.settings import DisplaySettings
    from validation.cases.image import display_png
    from validation.io.exr import read_exr_rgb
    clamp = tmp_path / "clamp"
    assert main(["run", str(suite), "--out", str(clamp), "--quiet", "--gt-cache", str(cache),
                 "--set", "display.operator=clamp"]) == 0
    for r in json.loads((clamp / "results.json").read_text())["images"]:
        gt = read_exr_rgb(clamp / r["files"]["gt"])
        png = (clamp / r["files"]["gt_png"]).read_bytes()
        assert png == display_png(gt, r["exposure"], DisplaySettings(operator="clamp"))
        assert png != display_png(gt, r["exposure"], DisplaySettings())



def test_a_flat_decor_is_shaded_without_a_normal_map_and_to_float_rounding_as_with_its_plus_z_one(write_exr,
                                                                                                  monkeypatch):
    """No normal-map texture on either side, no ``normalmap`` around the physical counterpart, no
    ``normal_map`` stage; the images are those of the same decor through a normal map of +Z everywhere, to
    float32 rounding (GT, real-time and physical counterpart, a metal one included)."""
    from validation.cases.image import image_stages
    from validation.io.maps import DecorMaps
    path = write_exr(np.random.default_rng(4).uniform(0.2, 3.0, (32, 64, 3)).astype(np.float32))
    env = EnvmapSpec("noise", path)
    pre = RealtimeHarness(P.RealtimeSettings().with_overrides({"dp.resolution": 64})).precomputed(env)
    screen = Screen.table(1.2, 0.7)
    cases = [ImageCase(_uniform_decor((0.45, 0.30, 0.18), 0.35, 0.0), env, View("v", eye_at(50.0))),
             ImageCase(_uniform_decor((0.9, 0.8, 0.6), 0.3, 1.0), env, View("v", eye_at(80.0),
                                                                            flashlight(70.0, 0.45, phi_deg=-60.0)))]
    renders = [c.render(screen, 16, 4, 5, "Au" if c.decor.metallic.max() > 0 else None) for c in cases]
    for c, r in zip(cases, renders):
        assert c.decor.flat and not decor.procedural("wood_knot", 16).flat
        tex = image_scene.texture_dicts(c.decor, screen.size)
        assert "normal_map" not in tex and "normal_map" not in image_scene.scene_dict(r, {}, tex)["decor"]["bsdf"]
        assert image_scene.physical_bsdf_dict(tex, r.conductor, float(c.decor.metallic.max()))["type"] != "normalmap"
        assert "normal_map" not in image_stages(c, r, pre)["model"]
        assert r.key_doc()["normal_map"] is False

    def images():
        return [(image_scene.render_gt(r)["gt"], image_scene.render_rt(r, pre),
                 image_scene.render_gt(r.as_physical())["gt"]) for r in renders]
    flat = images()
    monkeypatch.setattr(DecorMaps, "flat", property(lambda self: False))
    assert "normal_map" in image_stages(cases[0], renders[0], pre)["model"]
    mapped = images()
    for a, b in zip(flat, mapped):
        for x, y in zip(a, b):
            assert not np.array_equal(x, np.zeros_like(x))
            np.testing.assert_allclose(x, y, rtol=2e-5, atol=1e-7)


def test_physical_counterpart_of_a_metal_decor_needs_its_conductor():
    from validation.gt.image_scene import physical_bsdf_dict, texture_dicts
    tex = texture_dicts(decor.procedural("rusted_metal", 16), (1.2, 0.7))
    d = physical_bsdf_dict(tex, "Cr", 1.0)
    assert d["type"] == "normalmap" and d["bsdf"]["type"] == "blendbsdf"
    assert d["bsdf"]["bsdf_1"]["material"] == "Cr"
    with pytest.raises(ValueError, match="needs a conductor"):
        physical_bsdf_dict(tex, None, 1.0)



def test_physical_counterpart_agrees_with_the_model_at_normal_view_under_constant_light(write_exr):
    """Flat uniform oak, white furnace, eye above the table: principled (Disney diffuse, exact Fresnel)
    and the model differ only by the diffuse lobes' shape, a few per cent."""
    path = write_exr(np.full((32, 64, 3), 1.0, np.float32))
    case = ImageCase(_uniform_decor((0.45, 0.30, 0.18), 0.45, 0.0), EnvmapSpec("const", path), View("v", eye_at(0.0)))
    screen = Screen.table(1.2, 0.7)
    model, _ = render_gt(case, screen, 24, 128, 1)
    phys, _ = render_gt(case, screen, 24, 128, 1, physical=True)
    assert abs(luminance(phys).mean() / luminance(model).mean() - 1) < 0.05



@pytest.mark.parametrize("theta", [0.0, 70.0])
def test_uniform_decor_image_agrees_with_the_angle_case(envmap_path, theta):
    """The same material seen in the same direction: the image's centre (mean of its four central pixels,
    whose directions straddle the eye's symmetrically) against the angle case, for GT and real-time."""
    from validation.gt import scene as G
    path = envmap_path("courtyard")
    env = EnvmapSpec("courtyard", path)
    c, r, m = (0.45, 0.30, 0.18), 0.45, 0.0
    case = ImageCase(_uniform_decor(c, r, m), env, View("v", eye_at(theta)))
    screen = Screen.table(1.2, 0.7)
    gt, se = render_gt(case, screen, 24, 4096, 3)  # 24 x 14 pixels
    h, w = gt.shape[:2]
    centre = (slice(h // 2 - 1, h // 2 + 1), slice(w // 2 - 1, w // 2 + 1))
    y_img = float(luminance(gt[centre]).mean())
    se_img = float(np.sqrt((se[centre] ** 2).sum()) / 4)
    angle = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(c, r, m), theta, 270.0, 1024, 32, 5)
    z = (y_img - angle.luminance) / np.hypot(se_img, angle.stderr_luminance)
    assert abs(z) < 4, (y_img, angle.luminance, z)
    harness = RealtimeHarness(P.RealtimeSettings())
    pre = harness.precomputed(EnvmapSpec("courtyard", path))
    rt = render_rt(case, screen, 24, 16, 3, pre)
    rt_angle = harness.shade(pre, P.Material("oak", c, r, m), theta, 270.0)
    assert float(luminance(rt[centre]).mean()) == pytest.approx(float(luminance(np.array(rt_angle.rgb))),
                                                                   rel=5e-3)



@pytest.mark.parametrize("theta", [85.0, 87.0, 89.0])
def test_image_gt_and_realtime_see_the_same_footprint_at_grazing_with_the_flashlight(write_exr, theta):
    """Lit by the flashlight alone (no env map, so both sides are deterministic per ray), at 85-89 degrees the
    GT image and the real-time image agree pixel by pixel to float32 accuracy: they share the sensor, so
    each pixel of both averages the light over the same footprint on the table (elongated by 1/cos(theta)),
    never a pixel-centre value against a footprint mean."""
    path = write_exr(np.zeros((32, 64, 3), np.float32))
    view = View("grazing_flashlight", eye_at(theta), flashlight(70.0, 0.45, phi_deg=-60.0))
    case = ImageCase(_uniform_decor((0.45, 0.30, 0.18), 0.35, 0.0), EnvmapSpec("black", path), view)
    r = case.render(Screen.table(1.2, 0.7), 24, 4, 3)
    tex = image_scene.texture_dicts(r.decor, r.screen.size)
    sides = {}
    for name, integrator in (("gt", {"type": "direct"}), ("rt", {"type": "decor_rt"})):
        d = image_scene.scene_dict(r, integrator, tex)
        del d["emitter"]
        scene = load(d)
        if name == "rt":
            pre = RealtimeHarness(P.RealtimeSettings().with_overrides({"dp.resolution": 64})).precomputed(
                EnvmapSpec("black", path))
            scene.integrator().attach(pre, {k: load(tex[k]) for k in image_scene.MODEL_TEXTURES if k in tex},
                                    r.lights)
        sides[name] = luminance(np.array(mi.render(scene, spp=r.spp, seed=r.seed), np.float64)[..., :3])
    gt, rt = sides["gt"], sides["rt"]
    lit = gt > 1e-3 * gt.max()
    assert lit.mean() > 0.3  # the spot covers much of the table
    np.testing.assert_allclose(rt[lit], gt[lit], rtol=1e-3)
    # the light changes across the picture by far more than that: a footprint mismatch would show
    assert gt[lit].max() / gt[lit].min() > 2


def test_the_error_image_greys_what_the_gt_noise_explains_and_scales_the_rest_by_log_magnitude():
    """The signed error map saturated at +-25 % with no noise mask: noise and error looked alike."""
    import io

    from PIL import Image
    from validation.analysis.error_scale import GREY
    from validation.cases.image import error_png
    gt = np.ones((2, 3, 3))
    rt = gt * np.array([1.005, 1.12, 2.09, 0.995, 0.88, 0.5])[:, None].reshape(2, 3, 1)
    se = np.full((2, 3), 0.004)  # Z_RESOLVED = 3 sigma = 1.2 %: the +-0.5 % pixels are noise
    px = np.asarray(Image.open(io.BytesIO(error_png(gt, rt, se)))).reshape(6, 3)
    assert (px[0] == GREY).all() and (px[3] == GREY).all()
    # the grey is what the report calls unresolved (|z| <= 3), not 2 sigma: +1.0 % is noise, +1.3 % is not
    one = np.ones((1, 2, 3))
    edge = np.asarray(Image.open(io.BytesIO(error_png(one, one * np.array([1.010, 1.013])[None, :, None],
                                                      np.full((1, 2), 0.004))))).reshape(2, 3)
    assert (edge[0] == GREY).all() and not (edge[1] == GREY).all()
    assert not (px[1] == px[2]).all()  # +12 % and +109 % look different
    assert px[1][0] > px[1][2] and px[4][2] > px[4][0]  # orange above the GT, purple below


def test_a_texel_lands_where_the_conventions_put_it_on_the_table(write_exr):
    """docs/conventions.md: the table is z = 0, centred at the origin, u along +X and v along +Y from its corner
    (-w/2, -h/2), one repeat of the maps covers ``repeat_m``, and row 0 of a map is v = 0. Rays straight down onto
    the image cases' decor (the scene both sides render) read, through its base-colour texture, the texel those
    rules name, at points spread over the table and several repeats; the GT and the real-time images read the
    same texture, so only this test would see a map flipped, shifted or scaled on the table."""
    H, W = 6, 10
    rng = np.random.default_rng(8)
    base = rng.uniform(0.05, 0.95, (H, W, 3)).astype(np.float32)  # a distinct colour per texel
    repeat = (0.25, 0.15)
    maps = DecorMaps("probe", base, np.full((H, W), 0.5, np.float32), np.zeros((H, W), np.float32),
                     np.broadcast_to(np.array([0, 0, 1], np.float32), (H, W, 3)).copy(), repeat)
    env = EnvmapSpec("grey", write_exr(np.full((8, 16, 3), 0.5, np.float32)))
    screen = Screen.table(1.2, 0.7)
    r = ImageCase(maps, env, View("v", eye_at(30.0))).render(screen, 8, 1, 0)
    tex = image_scene.texture_dicts(maps, screen.size)
    scene = load(image_scene.scene_dict(r, {"type": "direct"}, tex))
    base_tex = load({**tex["base_color"], "filter_type": "nearest"})
    # texel centres, so that nearest and bilinear agree and no point is on a texel's edge
    n = 64
    i, j = rng.integers(0, H, n), rng.integers(0, W, n)
    ku, kv = rng.integers(0, int(1.2 / repeat[0]), n), rng.integers(0, int(0.7 / repeat[1]), n)
    x = -0.6 + (ku + (j + 0.5) / W) * repeat[0]
    y = -0.35 + (kv + (i + 0.5) / H) * repeat[1]
    rays = mi.Ray3f(mi.Point3f(mi.Float(x.astype(np.float32)), mi.Float(y.astype(np.float32)), 1.0),
                    mi.Vector3f(0.0, 0.0, -1.0))
    si = scene.ray_intersect(rays)
    assert np.all(np.asarray(si.is_valid()))
    np.testing.assert_allclose(np.asarray(si.p.x), x, atol=1e-6)
    got = np.asarray(base_tex.eval(si)).T  # (3, n) -> (n, 3)
    np.testing.assert_allclose(got, base[i, j], rtol=1e-6, atol=1e-7)
