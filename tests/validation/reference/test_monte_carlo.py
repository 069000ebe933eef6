"""The drjit MIS Monte Carlo reference: its sampler is consistent and it agrees with the float64 quadrature."""
import math

import numpy as np
import pytest

from realtime_model._dr import Array3f, Float
from realtime_model.pipeline import view_direction
from validation.reference.quadrature import exact_irradiance_up, reference_radiance
from validation.reference.monte_carlo import EnvSampler, specular_mc


@pytest.fixture(scope="module")
def courtyard_sampler(equirect):
    return EnvSampler.build(equirect("courtyard", 30.0))


def test_env_pdf_integrates_to_one_over_the_upper_hemisphere(courtyard_sampler):
    nt, nph = 1500, 3000
    th = (np.arange(nt) + 0.5) / nt * (math.pi / 2)
    ph = (np.arange(nph) + 0.5) / nph * 2 * math.pi
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    p = np.asarray(courtyard_sampler.pdf(Array3f(*[d[:, k].astype(np.float32) for k in range(3)])), np.float64)
    total = np.sum(p * np.sin(T).ravel()) * (math.pi / 2 / nt) * (2 * math.pi / nph)
    assert total == pytest.approx(1.0, abs=5e-3)


def test_sampled_directions_have_the_pdf_they_claim(courtyard_sampler):
    rng = np.random.default_rng(0)
    n = 100_000
    d, p = courtyard_sampler.sample(*[Float(rng.random(n).astype(np.float32)) for _ in range(3)])
    assert np.all(np.asarray(d.z) >= -1e-6)
    p2 = courtyard_sampler.pdf(d)
    # equal but for samples that round onto a neighbouring cell's edge
    same = np.isclose(np.asarray(p), np.asarray(p2), rtol=2e-3)
    assert same.mean() > 0.999


@pytest.mark.parametrize("c,r,m,theta,phi", [((0.56, 0.57, 0.58), 0.35, 1.0, 60.0, 200.0),
                                             ((0.45, 0.30, 0.18), 0.45, 0.0, 0.0, 0.0),
                                             ((0.9, 0.9, 0.9), 0.6, 1.0, 80.0, 45.0)])
def test_mc_agrees_with_float64_quadrature(equirect, courtyard_sampler, c, r, m, theta, phi):
    env = equirect("courtyard", 30.0)
    wo = view_direction(theta, phi)
    spec, se = specular_mc(courtyard_sampler, wo, c, r, m, pairs=1 << 21, seed=3)
    total = spec + (1 - m) * np.asarray(c) / math.pi * exact_irradiance_up(env)
    ref = reference_radiance(env, c, r, m, wo)
    assert np.all(np.abs(total - ref) <= 4 * se + 2e-3 * ref), (total, se, ref)
    assert np.all(se < 3e-3 * total)


def test_estimates_spread_as_their_standard_error_says(monkeypatch, courtyard_sampler):
    """Independent seeds, each estimate made of many batches: the spread of the estimates is their stated SE.

    This fails when batches or seeds share random streams (the variance across seeds is then about the
    number of batches times too large for the stated SE)."""
    import validation.reference.monte_carlo as mc
    monkeypatch.setattr(mc, "BATCH", 1 << 10)
    wo = view_direction(60.0, 200.0)
    runs = [specular_mc(courtyard_sampler, wo, (0.56, 0.57, 0.58), 0.35, 1.0, pairs=1 << 14, seed=s)
            for s in range(12)]
    means = np.array([m[1] for m, _ in runs])
    se2 = np.mean([se[1] ** 2 for _, se in runs])
    ratio = means.var(ddof=1) / se2  # ~ chi2(11)/11: 0.25 and 3.5 are beyond its 1% and 0.005% tails
    assert 0.25 < ratio < 3.5, ratio  # 16 batches sharing their streams give about 16
