"""The approximation ladder: step order, exactness where approximations are exact, and the final step."""
import math

import numpy as np

from validation.config import EnvmapSpec
import pytest

from realtime_model import inverse_tone_mapping as itm, pipeline as P
from validation.gt import scene as G
from validation.analysis.ladder import marginal
from validation.cases.ladder import exact_reference, ladder_steps
from validation.records.vocabulary import ladder_steps_of

STEPS = ladder_steps_of("fis_dp")
from validation.cases.harness import RealtimeHarness
from validation.reference.quadrature import exact_irradiance_up
from validation.reference.monte_carlo import EnvSampler

L_CONST = np.array([0.5, 1.0, 2.0])


def _run(path, rgb, mat, theta, phi, settings=P.RealtimeSettings(), ldr=False):
    h = RealtimeHarness(settings)
    pre = h.precomputed(EnvmapSpec("env", path))
    gt = G.render_case(G.envmap_dict(path), G.decor_bsdf_dict(mat.base_color, mat.roughness, mat.metallic),
                       theta, phi, spp=128, pixels=16, seed=5)
    rt = h.shade(pre, mat, theta, phi)
    rt_ldr = h.shade(h.ldr_precomputed(EnvmapSpec("env", path))[0], mat, theta, phi) if ldr else None
    E = exact_irradiance_up(pre.env)
    diffuse_exact = (1 - mat.metallic) * np.asarray(mat.base_color) / math.pi * E
    ex = exact_reference(EnvSampler.build(pre.env), mat, theta, phi, gt, diffuse_exact, (), 1)
    steps = ladder_steps(pre, mat, theta, phi, gt, ex, rt, rt_ldr)
    return [{**st.to_json(), **({"z": ex.z} if st.step == "exact" else {})} for st in steps], rt


@pytest.mark.parametrize("theta", [0.0, 70.0])
def test_constant_env_ladder(write_exr, theta):
    rgb = np.broadcast_to(L_CONST, (64, 128, 3)).astype(np.float32)
    path = write_exr(rgb)
    mat = P.Material("oak", (0.45, 0.30, 0.18), 0.45, 0.0)
    lad, rt = _run(path, rgb, mat, theta, 0.0, P.RealtimeSettings().with_overrides({"dp.resolution": 64}), ldr=True)
    steps = [s["step"] for s in lad]
    assert steps == list(STEPS)
    assert lad[0]["rel_error"] == pytest.approx(0.0, abs=1e-12)
    assert abs(lad[1]["z"]) < 4
    d = marginal(lad)
    assert abs(d["sh_diffuse"]) < 5e-4          # SH of constant light is exact (but for a 64 x 128 map's quadrature)
    assert abs(d["dp_filtered"]) < 0.02          # 32 samples of the albedo integral, nothing else
    assert abs(lad[4]["rel_error"] - lad[1]["rel_error"]) < 1e-3  # split sum is exact under constant light
    assert abs(d["lut_storage"]) < 1e-2          # the LUT's integration error
    assert lad[-2]["rgb"] == pytest.approx(rt.rgb)
    # constant light metered to middle grey: nothing clips, and the model is linear in the light, so the
    # step scales each channel by the round trip of that one radiance through 8 bits and the boost
    k = 0.18 / float(L_CONST @ [0.2126, 0.7152, 0.0722])
    ratio = itm.reconstruct_hdr(itm.capture_ldr(L_CONST, k), k) / L_CONST
    np.testing.assert_allclose(np.divide(lad[-1]["rgb"], lad[-2]["rgb"]), ratio, rtol=2e-5)
    assert 0.0 < np.max(np.abs(ratio - 1)) < 0.02


def test_without_ldr_capture_the_ladder_ends_at_the_model(write_exr):
    rgb = np.broadcast_to(L_CONST, (64, 128, 3)).astype(np.float32)
    mat = P.Material("oak", (0.45, 0.30, 0.18), 0.45, 0.0)
    lad, rt = _run(write_exr(rgb), rgb, mat, 30.0, 0.0, P.RealtimeSettings().with_overrides({"dp.resolution": 64}))
    assert [s["step"] for s in lad] == list(STEPS[:-1])
    assert lad[-1]["rgb"] == pytest.approx(rt.rgb)


def test_metal_skips_the_diffuse_step(write_exr):
    rgb = np.broadcast_to(L_CONST, (64, 128, 3)).astype(np.float32)
    path = write_exr(rgb)
    lad, _ = _run(path, rgb, P.Material("steel", (0.56, 0.57, 0.58), 0.35, 1.0), 30.0, 0.0,
                  P.RealtimeSettings().with_overrides({"dp.resolution": 64}))
    assert "sh_diffuse" not in [s["step"] for s in lad]


def test_more_samples_bring_the_filtered_step_toward_the_exact_one(envmap_path):
    """The dp_filtered step's error (against the exact step) falls with specular.samples."""
    path = envmap_path("studio")
    mat = P.Material("steel", (0.56, 0.57, 0.58), 0.45, 1.0)
    errs = []
    for n in (4, 64, 16384):
        s = P.RealtimeSettings().with_overrides({"specular.samples": n, "specular.lod_bias": 0.0})
        lad, _ = _run(path, None, mat, 30.0, 0.0, s)
        by = {x["step"]: x["rel_error"] for x in lad}
        errs.append(abs(by["dp_filtered"] - by["exact"]))
    assert errs[2] < errs[1] < errs[0] and errs[2] < 0.02, errs


def test_the_prefiltered_technique_has_its_storage_step_instead_of_the_filtered_one(write_exr):
    """Under constant light the prefilter and its chain are exact: both steps add nothing but float32."""
    rgb = np.broadcast_to(L_CONST, (64, 128, 3)).astype(np.float32)
    mat = P.Material("oak", (0.45, 0.30, 0.18), 0.45, 0.0)
    settings = P.RealtimeSettings().with_overrides({"dp.resolution": 64, "specular.method": "prefiltered"})
    lad, rt = _run(write_exr(rgb), rgb, mat, 60.0, 0.0, settings)
    assert [s["step"] for s in lad] == list(ladder_steps_of("prefiltered")[:-1])
    d = marginal(lad)
    assert abs(d["prefiltered_storage"]) < 1e-5 and abs(lad[4]["rel_error"] - lad[1]["rel_error"]) < 1e-3
    assert lad[-1]["rgb"] == pytest.approx(rt.rgb)
