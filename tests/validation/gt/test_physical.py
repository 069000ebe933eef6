"""Physical counterparts: measured conductors, the Mitsuba dicts, and the physics they render."""
import math
import numpy as np
import pytest
from validation.config import PhysicalSpec
from validation.gt import physical as P
from validation.reference import fresnel as F


def test_named_conductor_is_loaded_from_the_measured_spectra():
    eta, k = P.conductor_ior(PhysicalSpec(conductor="Cu"))
    F0 = F.conductor_F0(eta, k)
    assert F0[0] > 0.9 and F0[0] > F0[1] > F0[2]  # copper: red



def test_bsdf_dicts():
    spec = PhysicalSpec(conductor="Cr")
    assert P.bsdf_dict(spec, (0.4, 0.3, 0.2), 0.5, 0.0)["type"] == "roughplastic"
    assert P.bsdf_dict(spec, (0.4, 0.3, 0.2), 0.5, 1.0)["material"] == "Cr"
    mix = P.bsdf_dict(spec, (0.4, 0.3, 0.2), 0.5, 0.2)
    assert mix["type"] == "blendbsdf" and mix["weight"] == 0.2 and mix["bsdf_0"]["alpha"] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="needs a conductor"):
        P.bsdf_dict(PhysicalSpec(), (0.4, 0.3, 0.2), 0.5, 1.0)



def _furnace(write_exr, bsdf, theta):
    from validation.gt import scene as G
    path = write_exr(np.ones((32, 64, 3), np.float32))
    return G.render_case(G.envmap_dict(path), bsdf, theta, 0.0, spp=256, pixels=16, seed=2)



def test_coated_base_colour_is_the_measured_diffuse_albedo(write_exr):
    """At normal view under white light the coated counterpart reflects base colour + its coating's albedo,
    as the model does (the substrate albedo is mapped; without that the coating would darken it by ~25 %)."""
    from validation.gt import scene as G
    c, r = (0.45, 0.30, 0.18), 0.45
    phys = _furnace(write_exr, P.bsdf_dict(PhysicalSpec(), c, r, 0.0), 0.0)
    model = _furnace(write_exr, G.decor_bsdf_dict(c, r, 0.0), 0.0)
    assert abs(phys.luminance / model.luminance - 1) < 0.02
    assert P.plastic_diffuse_gain(r) < 0.85  # ... which the mapping had to undo
    np.testing.assert_allclose(P.substrate_albedo(c, r) * P.plastic_diffuse_gain(r), c, rtol=1e-12)



def test_metal_with_matched_F0_agrees_at_normal_view_and_not_at_grazing(write_exr):
    from validation.gt import scene as G
    spec = PhysicalSpec(conductor="Cr")
    F0 = F.conductor_F0(*P.conductor_ior(spec))
    out = {}
    for theta in (0.0, 85.0):
        phys = _furnace(write_exr, P.bsdf_dict(spec, F0, 0.35, 1.0), theta)
        model = _furnace(write_exr, G.decor_bsdf_dict(F0, 0.35, 1.0), theta)
        out[theta] = model.luminance / phys.luminance - 1
    assert abs(out[0.0]) < 0.01
    # Schlick's curve, anchored at F0, rises towards 1 earlier than chromium's exact Fresnel
    cos85 = math.cos(math.radians(85))
    sch = float(F.fresnel_schlick(cos85, F0) @ [0.2126, 0.7152, 0.0722])
    exact = float(F.fresnel_conductor(cos85, *P.conductor_ior(spec)) @ [0.2126, 0.7152, 0.0722])
    assert (sch > exact) and out[85.0] > 0.02



_SPECTRAL_SCRIPT = r"""
import math, os, sys
import numpy as np
import mitsuba as mi
variant, mat, theta = sys.argv[1], sys.argv[2], float(sys.argv[3])
mi.set_variant(variant)
mi.file_resolver().append(os.path.dirname(mi.__file__))
T = mi.ScalarTransform4f
d = [math.sin(math.radians(theta)), 0.0, math.cos(math.radians(theta))]
white = {"type": "rgb", "value": [1, 1, 1]} if "rgb" in variant else {"type": "d65", "scale": 1.0}
sc = mi.load_dict({"type": "scene", "integrator": {"type": "direct"},
    "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[4 * x for x in d], target=[0, 0, 0],
               up=[0, 0, 1] if theta > 1 else [-1, 0, 0]) @ T().scale([0.01, 0.01, 1]),
               "film": {"type": "hdrfilm", "width": 16, "height": 16, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
               "sampler": {"type": "independent", "sample_count": 512}},
    "emitter": {"type": "constant", "radiance": white},
    "decor": {"type": "rectangle", "to_world": T().scale([10, 10, 1]),
              "bsdf": {"type": "roughconductor", "material": mat, "alpha": 0.1225, "distribution": "ggx"}}})
img = np.array(mi.render(sc)).reshape(-1, 3).mean(0)
print(float(img @ [0.2126, 0.7152, 0.0722]))
"""



@pytest.mark.nightly
@pytest.mark.parametrize("mat", ["Cr", "Au"])
@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0])
def test_rgb_conductors_keep_the_spectral_luminance(tmp_path, mat, theta):
    """Why the physical GT may stay in rgb: under white light the rgb reduction of chromium's and gold's
    measured spectra gives the luminance of the spectral render to 1 % (the chroma differs more: Cr's red
    by 8 %; see docs/accuracy.md)."""
    import subprocess
    import sys
    script = tmp_path / "spectral.py"
    script.write_text(_SPECTRAL_SCRIPT)
    y = {}
    for variant in ("llvm_ad_rgb", "llvm_ad_spectral"):
        out = subprocess.run([sys.executable, str(script), variant, mat, str(theta)], capture_output=True, text=True,
                             check=True, env={**__import__("os").environ})
        y[variant] = float(out.stdout.strip().splitlines()[-1])
    assert y["llvm_ad_rgb"] == pytest.approx(y["llvm_ad_spectral"], rel=0.01)

