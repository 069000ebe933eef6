"""Hammersley points, GGX sampling densities, filtered-sample lods and frames."""
import math

import numpy as np
import pytest

from realtime_model import importance_sampling as IS
from realtime_model._dr import Array3f, Float, UInt32


def test_hammersley_first_points():
    u, v = IS.hammersley(UInt32([0, 1, 2, 3, 4, 5]), 8)
    assert np.allclose(np.asarray(u), [0, 1 / 8, 2 / 8, 3 / 8, 4 / 8, 5 / 8])
    assert np.allclose(np.asarray(v), [0, 0.5, 0.25, 0.75, 0.125, 0.625])


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.9])
def test_ggx_h_sampling_matches_D_cos(alpha):
    """Histogram of cos(theta_h) against the analytic CDF of D(h) cos(theta_h)."""
    n = 200_000
    rng = np.random.default_rng(0)
    h = IS.sample_ggx_h(Float(rng.random(n)), Float(rng.random(n)), Float(alpha))
    mu = np.asarray(h.z, np.float64)
    assert np.allclose(np.linalg.norm(np.stack([np.asarray(h.x), np.asarray(h.y), mu], -1), axis=1), 1, atol=1e-5)
    # P(cos <= c) = 1 - u(c) with u from cos^2 = (1-u)/(1+(a^2-1)u)
    for c in (0.3, 0.6, 0.9, 0.99):
        c2 = c * c
        u = (1 - c2) / (1 + (alpha ** 2 - 1) * c2)
        assert np.mean(mu <= c) == pytest.approx(1 - u, abs=4e-3)


@pytest.mark.parametrize("alpha", [0.1, 0.5])
@pytest.mark.parametrize("theta_o", [0.0, 60.0, 85.0])
def test_vndf_pdf_integrates_to_one(alpha, theta_o):
    """The density of reflected directions under VNDF sampling integrates to 1 over the sphere."""
    to = math.radians(theta_o)
    wo = Array3f(math.sin(to), 0.0, math.cos(to))
    nt, nphi = 2000, 1024
    th = (np.arange(nt) + 0.5) / nt * math.pi
    ph = (np.arange(nphi) + 0.5) / nphi * 2 * math.pi
    T, P = np.meshgrid(th, ph, indexing="ij")
    l = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    wo_np = np.array([math.sin(to), 0.0, math.cos(to)])
    h = l + wo_np
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    H = Array3f(*[h[:, k].astype(np.float32) for k in range(3)])
    pdf = np.asarray(IS.pdf_vndf_l(wo, H, alpha), np.float64) * (h @ wo_np > 0)
    total = np.sum(pdf * np.sin(T).ravel()) * (math.pi / nt) * (2 * math.pi / nphi)
    assert total == pytest.approx(1.0, abs=5e-3)


def test_vndf_samples_are_visible_normals():
    rng = np.random.default_rng(1)
    n = 100_000
    wo = Array3f(0.8, 0.0, 0.6)
    h = IS.sample_vndf(wo, Float(rng.random(n)), Float(rng.random(n)), 0.4)
    hz = np.asarray(h.z)
    assert np.all(hz > 0)
    assert np.all(np.asarray(h.x) * 0.8 + np.asarray(h.z) * 0.6 > -1e-5)


def test_lod_from_pdf():
    om_p = 1e-4
    # a sample standing for exactly one texel reads level `bias`
    pdf = Float(1.0 / (32 * om_p))
    assert float(np.asarray(IS.lod_filtered(pdf, 32, om_p, 1.0))[0]) == pytest.approx(1.0, abs=1e-5)
    # four texels -> one level coarser; never below 0
    assert float(np.asarray(IS.lod_filtered(pdf / 4, 32, om_p, 1.0))[0]) == pytest.approx(2.0, abs=1e-5)
    assert float(np.asarray(IS.lod_filtered(pdf * 1e6, 32, om_p, 0.0))[0]) == 0.0


def test_frame_is_orthonormal():
    rng = np.random.default_rng(2)
    n = rng.normal(size=(1000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    N = Array3f(*[n[:, k].astype(np.float32) for k in range(3)])
    for local in [(1, 0, 0), (0, 1, 0), (0, 0, 1)]:
        v = IS.to_world(Array3f(*local), N)
        v = np.stack([np.asarray(v[k]) for k in range(3)], -1)
        assert np.allclose(np.linalg.norm(v, axis=1), 1, atol=1e-5)
        if local == (0, 0, 1):
            assert np.allclose(v, n, atol=1e-6)
        else:
            assert np.allclose(np.sum(v * n, axis=1), 0, atol=1e-5)
