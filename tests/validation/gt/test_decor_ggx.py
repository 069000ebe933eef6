"""The decor_ggx Mitsuba plugin: same BRDF as the real-time model, sampling passes chi-square."""
import math

import numpy as np
import pytest

from validation.gt.plugins import load, register
from validation.gt.variant import mi
import drjit as dr
from mitsuba.chi2 import BSDFAdapter, ChiSquareTest, SphericalDomain

from realtime_model import microfacet as mf
from realtime_model._dr import Array3f
from validation.gt.scene import decor_bsdf_dict
from validation.reference.quadrature import brdf_numpy

register()  # mitsuba.chi2's BSDFAdapter loads the plugin by its name

MATERIALS = [((0.45, 0.30, 0.18), 0.45, 0.0), ((0.56, 0.57, 0.58), 0.35, 1.0),
             ((0.20, 0.11, 0.06), 0.05, 0.0), ((0.42, 0.20, 0.09), 0.85, 0.2)]


def _dirs(n, seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _si(wi):
    si = dr.zeros(mi.SurfaceInteraction3f, len(wi))
    si.wi = mi.Vector3f(*[wi[:, k].astype(np.float32) for k in range(3)])
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    return si


@pytest.mark.parametrize("c,r,m", MATERIALS)
def test_eval_equals_realtime_brdf_and_float64_reference(c, r, m):
    bsdf = load(decor_bsdf_dict(c, r, m))
    v, l = _dirs(5000, 1), _dirs(5000, 2)
    val = bsdf.eval(mi.BSDFContext(), _si(v), mi.Vector3f(*[l[:, k].astype(np.float32) for k in range(3)]))
    got = np.stack([np.asarray(val[k]) for k in range(3)], -1)
    f_rt = mf.brdf(Array3f(*[l[:, k].astype(np.float32) for k in range(3)]),
                   Array3f(*[v[:, k].astype(np.float32) for k in range(3)]), Array3f(*c), r, m)
    rt = np.stack([np.asarray(f_rt[k]) for k in range(3)], -1) * l[:, 2:3]
    assert np.allclose(got, rt, rtol=1e-6, atol=1e-9)
    ref = brdf_numpy(l, v[0], c, r, m)[:1] * l[0, 2]
    assert np.allclose(got[:1], ref, rtol=1e-4)
    for i in range(0, 5000, 97):
        ref = brdf_numpy(l[i:i + 1], v[i], c, r, m) * l[i, 2]
        assert np.allclose(got[i], ref[0], rtol=2e-4, atol=1e-7)


def _chi2(c, r, m, theta_i, res, ires):
    t = math.radians(theta_i)
    sf, pf = BSDFAdapter("decor_ggx", decor_bsdf_dict(c, r, m), wi=[math.sin(t), 0.0, math.cos(t)])
    test = ChiSquareTest(domain=SphericalDomain(), sample_func=sf, pdf_func=pf, sample_dim=3,
                         sample_count=1_000_000, res=res, ires=ires)
    return test.run(0.01), test.messages


@pytest.mark.parametrize("c,r,m", [MATERIALS[0], MATERIALS[1], MATERIALS[3]])
@pytest.mark.parametrize("theta_i", [0.0, 45.0, 85.0])
def test_chi2_sampling_matches_pdf(c, r, m, theta_i):
    ok, messages = _chi2(c, r, m, theta_i, res=101, ires=16)
    assert ok, messages


@pytest.mark.parametrize("m", [0.0, 1.0])
@pytest.mark.parametrize("theta_i", [30.0, 60.0])
def test_chi2_sampling_matches_pdf_very_glossy(m, theta_i):
    """Roughness 0.05 (alpha = 0.0025): the lobe is ~0.3 deg wide, so the harness needs fine cells.

    At theta_i = 0 or 85 deg the lobe falls where the harness's (cos theta, phi)
    cells are too coarse for its pdf quadrature ("PDF integrates to > 1"); there
    the sampler is checked by :func:`test_sampled_mass_equals_pdf_integral`.
    """
    ok, messages = _chi2((0.2, 0.11, 0.06) if m == 0 else (0.56, 0.57, 0.58), 0.05, m, theta_i, res=201, ires=64)
    assert ok, messages


@pytest.mark.parametrize("c,r,m,theta_i", [(MATERIALS[2][0], 0.05, 0.0, 0.0), (MATERIALS[1][0], 0.05, 1.0, 0.0),
                                           (MATERIALS[1][0], 0.2, 1.0, 85.0), (MATERIALS[0][0], 0.45, 0.0, 85.0)])
def test_sampled_mass_equals_pdf_integral(c, r, m, theta_i):
    """Fraction of samples above the horizon == integral of pdf() over the upper hemisphere.

    (Roughness 0.05 at 85 deg is too narrow for this grid quadrature as well; there the
    sampler is covered by the weight == eval/pdf test and the GT-vs-reference tests.)
    """
    bsdf = load(decor_bsdf_dict(c, r, m))
    t = math.radians(theta_i)
    n = 2_000_000
    rng = np.random.default_rng(9)
    si = _si(np.tile([math.sin(t), 0.0, math.cos(t)], (n, 1)))
    bs, _ = bsdf.sample(mi.BSDFContext(), si, mi.Float(rng.random(n).astype(np.float32)),
                        mi.Point2f(*[rng.random(n).astype(np.float32) for _ in range(2)]))
    frac = float(np.mean(np.asarray(bs.pdf) > 0))
    # pdf quadrature in half-vector-like coordinates would be best; a fine (theta, phi) grid
    # concentrated around the mirror direction suffices for roughness >= 0.05
    nt, nph = 6000, 3000
    T = (np.arange(nt) + 0.5) / nt * (math.pi / 2)
    P = (np.arange(nph) + 0.5) / nph * 2 * math.pi - math.pi
    TT, PP = np.meshgrid(T, P, indexing="ij")
    l = np.stack([np.sin(TT) * np.cos(PP), np.sin(TT) * np.sin(PP), np.cos(TT)], -1).reshape(-1, 3)
    si2 = _si(np.tile([math.sin(t), 0.0, math.cos(t)], (len(l), 1)))
    p = np.asarray(bsdf.pdf(mi.BSDFContext(), si2, mi.Vector3f(*[l[:, k].astype(np.float32) for k in range(3)])), np.float64)
    integral = float((p * np.sin(TT).ravel()).sum() * (math.pi / 2 / nt) * (2 * math.pi / nph))
    assert integral == pytest.approx(frac, abs=3e-3)


@pytest.mark.parametrize("c,r,m", MATERIALS)
@pytest.mark.parametrize("theta_i", [10.0, 60.0, 85.0])
def test_sample_weight_is_eval_over_pdf(c, r, m, theta_i):
    bsdf = load(decor_bsdf_dict(c, r, m))
    n = 20_000
    t = math.radians(theta_i)
    v = np.tile([math.sin(t), 0.0, math.cos(t)], (n, 1))
    rng = np.random.default_rng(5)
    si = _si(v)
    ctx = mi.BSDFContext()
    bs, w = bsdf.sample(ctx, si, mi.Float(rng.random(n).astype(np.float32)),
                        mi.Point2f(*[rng.random(n).astype(np.float32) for _ in range(2)]))
    e, p = bsdf.eval_pdf(ctx, si, bs.wo)
    ok = np.asarray(bs.pdf) > 0
    assert ok.mean() > 0.7
    for k in range(3):
        expect = np.asarray(e[k])[ok] / np.asarray(p)[ok]
        assert np.allclose(np.asarray(w[k])[ok], expect, rtol=1e-4, atol=1e-7)
    assert np.allclose(np.asarray(bs.pdf)[ok], np.asarray(p)[ok], rtol=1e-5)
    # white furnace of the sampler: E[weight] is the directional albedo, never above 1 for c <= 1
    assert np.mean(np.asarray(w[1])) < 1.0 + 5e-3


# --- textured parameters and normal maps -----------------------------------------------------------

def _tilted(deg, az=0.0):
    t, a = math.radians(deg), math.radians(az)
    n = np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
    return {"type": "rgb", "value": [float(x) for x in (n + 1) / 2]}


def test_constant_textures_and_a_flat_normal_map_change_nothing():
    c, r, m = MATERIALS[3]
    plain = load(decor_bsdf_dict(c, r, m))
    tex = load({**decor_bsdf_dict(c, r, m), "roughness": {"type": "uniform", "value": r},
                        "metallic": {"type": "uniform", "value": m}, "normal_map": _tilted(0.0)})
    v, l = _dirs(3000, 3), _dirs(3000, 4)
    wo = mi.Vector3f(*[l[:, k].astype(np.float32) for k in range(3)])
    a = np.asarray(plain.eval(mi.BSDFContext(), _si(v), wo))
    b = np.asarray(tex.eval(mi.BSDFContext(), _si(v), wo))
    np.testing.assert_allclose(b, a, rtol=2e-5, atol=1e-7)


def test_normal_map_rotates_the_lobe_and_blocks_light_from_below():
    """Tilt 20 deg about +Y: the model in the tilted frame; directions below the geometric surface are zero."""
    c, r, m = MATERIALS[0]
    b = load({**decor_bsdf_dict(c, r, m), "normal_map": _tilted(20.0)})
    v, l = _dirs(4000, 5), _dirs(4000, 6)
    l[:, 2] = np.where(np.arange(len(l)) % 4 == 0, -l[:, 2], l[:, 2])  # a quarter from below
    got = np.asarray(b.eval(mi.BSDFContext(), _si(v), mi.Vector3f(*[l[:, k].astype(np.float32) for k in range(3)])))
    t = math.radians(20.0)
    R = np.array([[math.cos(t), 0, -math.sin(t)], [0, 1, 0], [math.sin(t), 0, math.cos(t)]])  # world -> tilted
    vl, ll = v @ R.T, l @ R.T
    A = lambda a: Array3f(*[a[:, k].astype(np.float32) for k in range(3)])  # noqa: E731
    f = np.asarray(mf.brdf(A(ll), A(vl), Array3f(*c), r, m), np.float64).T * np.maximum(ll[:, 2], 0)[:, None]
    f[(l[:, 2] <= 0) | (v[:, 2] <= 0)] = 0.0
    np.testing.assert_allclose(got.T, f, rtol=2e-4, atol=1e-6)
    assert np.all(got[:, l[:, 2] <= 0] == 0)


@pytest.mark.parametrize("theta_i", [0.0, 60.0])
def test_chi2_with_a_tilted_normal_map(theta_i):
    t = math.radians(theta_i)
    d = {**decor_bsdf_dict(*MATERIALS[0]), "normal_map": _tilted(25.0, 30.0)}
    sf, pf = BSDFAdapter("decor_ggx", d, wi=[math.sin(t), 0.0, math.cos(t)])
    test = ChiSquareTest(domain=SphericalDomain(), sample_func=sf, pdf_func=pf, sample_dim=3,
                         sample_count=1_000_000, res=101, ires=16)
    assert test.run(0.01), test.messages


def test_textured_weight_is_eval_over_pdf():
    d = {**decor_bsdf_dict(*MATERIALS[3]), "normal_map": _tilted(15.0, 80.0),
         "roughness": {"type": "uniform", "value": 0.3}, "metallic": {"type": "uniform", "value": 0.6}}
    bsdf = load(d)
    n = 20_000
    rng = np.random.default_rng(8)
    si = _si(_dirs(n, 9))
    ctx = mi.BSDFContext()
    bs, w = bsdf.sample(ctx, si, mi.Float(rng.random(n).astype(np.float32)),
                        mi.Point2f(*[rng.random(n).astype(np.float32) for _ in range(2)]))
    e, p = bsdf.eval_pdf(ctx, si, bs.wo)
    ok = np.asarray(bs.pdf) > 0
    assert ok.mean() > 0.6 and np.all(np.asarray(bs.wo.z)[ok] > 0)
    for k in range(3):
        assert np.allclose(np.asarray(w[k])[ok], np.asarray(e[k])[ok] / np.asarray(p)[ok], rtol=1e-4, atol=1e-7)
