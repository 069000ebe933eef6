r"""Numerical stability of the real-time model at the extremes, checked against float64 references.

Every check returns a :class:`Check` (name, the measured value, the bound it must meet, pass/fail),
so that the tests assert them and every run reports them (``results.json`` ``stability``, and the
report's *Stability at the extremes* section). The checks, and what they guard against:

- **finite everywhere**: the shader's diffuse, specular and light terms are finite for roughness
  0 (clamped to alpha = 1e-4), 1e-3, 0.02, 1; view zenith 0, 85, 89, 89.9 deg; metallic 0 and 1;
  base colour 0 and 1; normals tilted below the view; under env maps that are black, constant,
  a single hot pixel, a sun of 1e5, values near the float16 limit (6e4) and near the float32 one
  (1e37: the largest decade that stays finite -- at 1e38 the 32-sample prefiltered sum overflows,
  and L00 = 3.54 L itself exceeds float32 above 9.6e37), and of 8 x 4 texels;
- **furnace**: under constant L a white Lambertian plane returns L (SH of a constant is exact) for
  any normal, and the metal's specular term is L times the LUT's F0 A + B;
- **SH of a constant map**: L00 = 2 sqrt(pi) L to 1e-6 at 8192 x 4096 (float64 accumulation; a
  float32 sum would drift by ~1e-4);
- **SH float32 vs float64**: the drjit transform against a float64 numpy quadrature on a real map;
- **LUT**: every stored value in [0, 1] for every precision, and the float32 LUT against a
  float64 quadrature of the directional albedo;
- **lod**: the filtered-sample lod is finite for pdf 0, 1e-30 and 1e30;
- **DP seam**: the dual-paraboloid lookup is continuous across the horizon seam (the two
  paraboloids meet at z = 0) on a smooth map, up to the variation of the map across one texel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from realtime_model import dual_paraboloid as _dp
from realtime_model import envmap as _envmap
from realtime_model import importance_sampling as _is
from realtime_model import pipeline as _pipe
from realtime_model import sh_irradiance as _sh
from realtime_model import split_sum as _ss
from realtime_model._dr import Array3f, Float, from_numpy, vec3_from_numpy
from realtime_model.lights import SpotLight

from ..reference.quadrature import sh_float64, specular_albedo_quadrature

ROUGHNESS = (0.0, 1e-3, 0.02, 1.0)
THETA_DEG = (0.0, 85.0, 89.0, 89.9)


@dataclass(frozen=True)
class Check:
    name: str
    value: float
    bound: float
    ok: bool
    detail: str = ""


def _settings(**over):
    return _pipe.RealtimeSettings().with_overrides({"dp.resolution": 32, "dp.supersample": 2, "lut.size": 16,
                                                    "lut.samples": 256, **over})


def extreme_envmaps() -> dict:
    """The env maps of the checks (32 x 64 unless said), as (H, W, 3) float32 arrays."""
    H, W = 32, 64
    hot = np.zeros((H, W, 3), np.float32)
    hot[10, 20] = 1e4
    sun = np.full((H, W, 3), 0.2, np.float32)
    sun[12, 40] = 1e5
    return {"black": np.zeros((H, W, 3), np.float32), "constant": np.ones((H, W, 3), np.float32),
            "hot_pixel": hot, "sun_1e5": sun, "near_float16_max": np.full((H, W, 3), 6.0e4, np.float32),
            "1e37": np.full((H, W, 3), 1e37, np.float32), "8x4": np.full((4, 8, 3), 0.7, np.float32)}


def _grid_views():
    th = np.radians(THETA_DEG)
    wo = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], -1)
    return wo


def check_finite() -> list:
    """Shader outputs finite over materials x views x extreme maps (and normals tilted below the view)."""
    out = []
    settings = _settings()
    lut = _pipe.build_lut(settings)
    wo = _grid_views()
    mats = [(c, r, m) for c in (0.0, 1.0) for r in ROUGHNESS for m in (0.0, 1.0)]
    light = SpotLight((0.2, 0.0, 0.3), (0.0, 0.0, 0.0), (5.0, 5.0, 5.0), 30.0)
    # every (material, view) pair as a lane; one normal straight up and one tilted 30 deg away from the
    # view (so that at grazing views the view lies below the shading normal)
    lanes = [(c, r, m, w, n) for (c, r, m) in mats for w in wo
             for n in ((0.0, 0.0, 1.0), (-math.sin(0.52), 0.0, math.cos(0.52)))]
    C = Array3f(Float([ln[0] for ln in lanes]), Float([ln[0] for ln in lanes]), Float([ln[0] for ln in lanes]))
    R = Float([ln[1] for ln in lanes])
    M = Float([ln[2] for ln in lanes])
    V = Array3f(*[Float([ln[3][k] for ln in lanes]) for k in range(3)])
    N = Array3f(*[Float([ln[4][k] for ln in lanes]) for k in range(3)])
    for name, rgb in extreme_envmaps().items():
        pre = _pipe.precompute(_envmap.Equirect.from_array(rgb), settings, lut)
        t = _pipe.shade_terms(pre, N, V, C, R, M, (light,), Array3f(0.0, 0.0, 0.0))
        vals = np.concatenate([np.asarray(t[k], np.float64).ravel() for k in ("diffuse", "specular", "lights")])
        bad = int((~np.isfinite(vals)).sum())
        neg = int((vals < 0).sum())
        out.append(Check(f"finite: {name} map", float(bad + neg), 0.0, bad + neg == 0,
                         f"{len(lanes)} shading points x 3 terms; max {np.nanmax(np.abs(vals)):.3g}"))
    return out


def check_furnace(tol: float = 2e-3) -> list:
    """Constant light L: white Lambertian = L at any normal; metal specular = L (F0 A + B) of the LUT."""
    L = 1.7
    settings = _settings(**{"specular.samples": 64})
    pre = _pipe.precompute(_envmap.Equirect.from_array(np.full((64, 128, 3), L, np.float32)), settings)
    n = np.array([[0, 0, 1], [0.6, 0, 0.8], [0, -0.8, 0.6]], float)
    wo = np.array([[0, 0, 1], [0.6, 0, 0.8], [0, -0.6, 0.8]], float)
    t = _pipe.shade_terms(pre, vec3_from_numpy(n), vec3_from_numpy(wo), Array3f(1.0, 1.0, 1.0), 0.5, 0.0)
    d = np.asarray(t["diffuse"], np.float64)
    err_d = float(np.abs(d / L - 1).max())
    t = _pipe.shade_terms(pre, vec3_from_numpy(n), vec3_from_numpy(wo), Array3f(1.0, 1.0, 1.0), 0.5, 1.0)
    A, B = _ss.lut_lookup(pre.lut, Float(1.0), Float(0.5))
    want = L * (float(np.asarray(A)[0]) + float(np.asarray(B)[0]))
    s = np.asarray(t["specular"], np.float64)
    err_s = float(np.abs(s / want - 1).max())
    return [Check("furnace: white Lambertian = L", err_d, tol, err_d <= tol, "3 normals, relative"),
            Check("furnace: metal specular = L (A + B)", err_s, 0.02, err_s <= 0.02,
                  "64 filtered samples of a constant map, relative")]


def check_sh_constant_large(width: int = 8192, tol: float = 1e-6) -> Check:
    """L00 of a constant 8192 x 4096 map: 2 sqrt(pi) L to 1e-6 (float64 accumulation)."""
    H = width // 2
    L = 3.0
    env = _envmap.Equirect.from_array(np.full((H, width, 3), L, np.float32))
    c = _sh.sh_project(env, 3)
    err = float(abs(c[0, 1] / (2 * math.sqrt(math.pi) * L) - 1))
    return Check(f"SH of a constant {width}x{H} map: L00", err, tol, err <= tol,
                 f"other coefficients <= {np.abs(c[1:]).max() / c[0, 1]:.1e} of L00")


def check_sh_float32(rgb: np.ndarray, tol: float = 1e-4) -> Check:
    ref = sh_float64(rgb)
    got = _sh.sh_project(_envmap.Equirect.from_array(rgb), 3)
    err = float(np.abs(got - ref).max() / np.abs(ref[0]).max())
    return Check("SH float32 transform vs float64 quadrature", err, tol, err <= tol, "max |error| / L00, 9 x RGB")


def check_lut(tol: float = 1e-2) -> list:
    out = []
    lut = _ss.brdf_lut(16, 1024)
    for prec in ("float32", "float16", "unorm8"):
        q = _ss.quantize_lut(lut, prec)
        lo, hi = float(q.min()), float(q.max())
        out.append(Check(f"LUT {prec} inside [0, 1]", max(-lo, hi - 1.0, 0.0), 0.0, lo >= 0.0 and hi <= 1.0,
                         f"min {lo:.3g}, max {hi:.3g}"))
    S = lut.shape[0]
    err = 0.0
    for i in (0, S // 2, S - 1):
        for j in (0, S // 2, S - 1):
            r, nv = (i + 0.5) / S, (j + 0.5) / S
            ref = specular_albedo_quadrature(nv, r, 1.0)
            err = max(err, abs(float(lut[i, j, 0] + lut[i, j, 1]) - float(np.asarray(ref).ravel()[0])))
    out.append(Check("LUT float32 (1024 samples) vs float64 quadrature, A + B", err, tol, err <= tol,
                     "9 texels incl. the corners"))
    return out


def check_lod() -> Check:
    pdf = Float([0.0, 1e-30, 1e-6, 1.0, 1e30, float("inf")])
    lod = np.asarray(_is.lod_filtered(pdf, 32, Float(1e-4), 1.0), np.float64)
    bad = int((~np.isfinite(lod)).sum())
    return Check("lod finite for pdf 0 ... inf", float(bad), 0.0, bad == 0, f"lods {np.round(lod, 2).tolist()}")


def check_dp_seam() -> Check:
    r"""Values just above and just below the horizon (the seam of the two paraboloids) on a smooth map.

    A level-``k`` texel at the rim spans :math:`\Delta s = 2^{k+1}/R`, i.e. the zenith angles
    :math:`\Delta\theta = \pi/2 - 2\arctan(1 - \Delta s)` (:math:`s = \tan(\theta/2)`), so the two
    paraboloids, each averaging its own side, may differ by up to the map's gradient across the seam
    times one texel, :math:`|\partial f/\partial\theta|\,\Delta\theta` -- and by no more: the check's
    value is the worst jump over that bound (<= 1: the seam is as continuous as the texel grid allows).
    """
    H, W = 64, 128
    th = np.linspace(0, math.pi, H)[:, None]
    ph = (np.arange(W)[None, :] + 0.5) / W * 2 * math.pi
    f = 1.0 + 0.3 * np.sin(th) * np.cos(ph) + 0.2 * np.cos(th)  # |df/dtheta| = 0.2 at the horizon
    env = _envmap.Equirect.from_array(np.repeat(f[:, :, None], 3, axis=2).astype(np.float32))
    R = 64
    dp = _dp.build(env, R, None, 2, True)
    a = np.linspace(0, 2 * math.pi, 360, endpoint=False)
    eps = 1e-4
    ca, sa = from_numpy(np.cos(a)), from_numpy(np.sin(a))
    up = Array3f(ca, sa, from_numpy(np.full(360, eps)))
    dn = Array3f(ca, sa, from_numpy(np.full(360, -eps)))
    worst, at = 0.0, 0
    for lod in range(0, 5):
        u = np.asarray(_dp.lookup(dp, up, float(lod))[0], np.float64)
        d = np.asarray(_dp.lookup(dp, dn, float(lod))[0], np.float64)
        dtheta = math.pi / 2 - 2 * math.atan(max(1.0 - 2.0 ** (lod + 1) / R, 0.0))
        ratio = float(np.abs(u - d).max()) / (0.2 * dtheta)
        if ratio > worst:
            worst, at = ratio, lod
    return Check("dual-paraboloid seam continuity (jump / one texel's variation)", worst, 1.0, worst <= 1.0,
                 f"360 azimuths, lod 0-4, worst at lod {at}; R = {R}")


def check_gt_plugin_finite() -> Check:
    """The GT's ``decor_ggx``: eval, pdf and sample finite over the extreme materials and views
    (a tilted normal map included)."""
    import drjit as dr_

    from ..gt.scene import decor_bsdf_dict
    from ..gt.plugins import load
    from ..gt.variant import mi
    rng = np.random.default_rng(0)
    n = 4096
    bad = 0
    total = 0
    for c in (0.0, 1.0):
        for r in ROUGHNESS:
            for m in (0.0, 1.0):
                for nm in (None, {"type": "rgb", "value": [0.5 + 0.5 * math.sin(0.5), 0.5, 0.5 + 0.5 * math.cos(0.5)]}):
                    d = decor_bsdf_dict((c, c, c), r, m)
                    if nm is not None:
                        d["normal_map"] = nm
                    b = load(d)
                    for th in THETA_DEG:
                        si = dr_.zeros(mi.SurfaceInteraction3f, n)
                        si.wi = mi.Vector3f(math.sin(math.radians(th)), 0.0, math.cos(math.radians(th)))
                        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
                        ctx = mi.BSDFContext()
                        bs, w = b.sample(ctx, si, from_numpy(rng.random(n), mi.Float),
                                         mi.Point2f(*[from_numpy(rng.random(n), mi.Float) for _ in range(2)]))
                        e, p = b.eval_pdf(ctx, si, bs.wo)
                        vals = np.concatenate([np.asarray(w, np.float64).ravel(), np.asarray(e, np.float64).ravel(),
                                               np.asarray(p, np.float64).ravel(), np.asarray(bs.pdf, np.float64)])
                        bad += int((~np.isfinite(vals)).sum() + (vals < 0).sum())
                        total += vals.size
    return Check("finite: GT plugin decor_ggx (sample, eval, pdf)", float(bad), 0.0, bad == 0,
                 f"{total} values over roughness {ROUGHNESS}, theta {THETA_DEG}, metallic and colour 0/1, tilted normal")


def run_checks(large: bool = False, real_map: np.ndarray | None = None) -> list:
    """All checks (``large``: include the 8192 x 4096 SH check, ~1.6 GB and a few seconds)."""
    checks = check_finite() + [check_gt_plugin_finite()] + check_furnace() + check_lut() + [check_lod(),
                                                                                              check_dp_seam()]
    if real_map is not None:
        checks.append(check_sh_float32(real_map))
    if large:
        checks.append(check_sh_constant_large())
    return checks
