"""The drjit MIS Monte Carlo reference: its sampler is consistent and it agrees with the float64 quadrature."""
import math

import numpy as np
import pytest

from realtime_model._dr import Array3f, Float, UInt32
from realtime_model.pipeline import view_direction
from validation.reference.quadrature import exact_irradiance_up, reference_radiance
from validation.reference.monte_carlo import (EnvSampler, alias_table, pack_alias_table, pick_probabilities,
                                              specular_mc)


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


def _uniform_inputs(sampler, n, seed=0):
    """``n`` sets of :meth:`EnvSampler.sample`'s inputs from numpy's generator: a cell, a 32-bit coin, two floats."""
    rng = np.random.default_rng(seed)
    return (UInt32(rng.integers(0, sampler.cells, n).astype(np.uint32)),
            UInt32(rng.integers(0, 1 << 32, n, dtype=np.uint64).astype(np.uint32)),
            Float(rng.random(n).astype(np.float32)), Float(rng.random(n).astype(np.float32)))


def test_sampled_directions_have_the_pdf_they_claim(courtyard_sampler):
    n = 100_000
    d, p = courtyard_sampler.sample(*_uniform_inputs(courtyard_sampler, n))
    assert np.all(np.asarray(d.z) >= -1e-6)
    p2 = courtyard_sampler.pdf(d)
    # equal but for samples that round onto a neighbouring cell's edge
    same = np.isclose(np.asarray(p), np.asarray(p2), rtol=2e-3)
    assert same.mean() > 0.999


def test_the_alias_table_picks_each_cell_with_the_probability_the_pdf_divides_by(courtyard_sampler):
    """Every cell's exact pick probability (its own coin threshold plus what its aliases pass on, thresholds of
    1/2^32) is the cell's pmf, which :meth:`EnvSampler.pdf` divides by, to float32's rounding of the pmf;
    cells of pmf 0 (below the horizon) are never picked. A cdf in float32 searched with a float32 uniform
    (2^-23 steps) had picked cells up to 6 % off their pmf on a 1024 x 512 map, 1 % on average (weighted)."""
    pmf = np.asarray(courtyard_sampler.pmf, np.float64)
    got = pick_probabilities(np.asarray(courtyard_sampler.table))
    assert got.shape == pmf.shape and got.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(got[pmf == 0] == 0)
    some = pmf > 1e-3 / pmf.size
    np.testing.assert_allclose(got[some], pmf[some], rtol=2e-7)
    # the construction itself, on a hard case: a few cells holding most of the mass, zeros, and many tiny ones
    rng = np.random.default_rng(5)
    p = rng.lognormal(0.0, 4.0, 20_000)
    p[rng.integers(0, p.size, 300)] = 0.0
    p /= p.sum()
    prob, alias = alias_table(p)
    exact = prob / p.size
    np.add.at(exact, alias, (1.0 - prob) / p.size)
    np.testing.assert_allclose(exact, p, rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(pick_probabilities(pack_alias_table(prob, alias)), p, rtol=1e-6, atol=1e-13)


def test_sampled_cells_follow_the_pmf(courtyard_sampler):
    """What the kernel decodes from the packed table is what :func:`pick_probabilities` says: 2^22 samples'
    counts per row of cells against the rows' pmf (a chi-square test; a swapped coin or alias fails it)."""
    n = 1 << 22
    d, _ = courtyard_sampler.sample(*_uniform_inputs(courtyard_sampler, n, seed=2))
    H, W = courtyard_sampler.env.height, courtyard_sampler.env.width
    cos0 = np.asarray(courtyard_sampler.cos0, np.float64)
    z = np.clip(np.asarray(d.z, np.float64), -1, 1)
    # the row from the direction's polar angle, in the map's frame (rotation is about z: theta is kept)
    row = np.clip(np.searchsorted(-cos0, -z, side="right") - 1, 0, H - 2)
    counts = np.bincount(row, minlength=H - 1)
    expect = n * np.asarray(courtyard_sampler.pmf, np.float64).reshape(H - 1, W).sum(1)
    big = expect > 20
    chi2 = float(np.sum((counts[big] - expect[big]) ** 2 / expect[big]))
    dof = int(big.sum()) - 1
    assert chi2 < dof + 6 * math.sqrt(2 * dof), (chi2, dof)
    assert counts[~big].sum() <= 5 * max(expect[~big].sum(), 1.0)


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
    """Independent seeds, each estimate made of many lanes' partial sums: the spread of the estimates is
    their stated SE.

    This fails when lanes or seeds share random streams (the variance across seeds is then about the
    number of pairs per lane times too large for the stated SE)."""
    import validation.reference.monte_carlo as mc
    monkeypatch.setattr(mc, "LANES", 1 << 10)
    wo = view_direction(60.0, 200.0)
    runs = [specular_mc(courtyard_sampler, wo, (0.56, 0.57, 0.58), 0.35, 1.0, pairs=1 << 14, seed=s)
            for s in range(12)]
    means = np.array([m[1] for m, _ in runs])
    se2 = np.mean([se[1] ** 2 for _, se in runs])
    ratio = means.var(ddof=1) / se2  # ~ chi2(11)/11: 0.25 and 3.5 are beyond its 1% and 0.005% tails
    assert 0.25 < ratio < 3.5, ratio  # 16 batches sharing their streams give about 16


@pytest.mark.parametrize("pairs,lanes", [(100_003, 1 << 16), (5_000, 1 << 10), (2, 1 << 16)])
def test_in_kernel_float64_sums_equal_numpy_sums_of_every_pair(monkeypatch, courtyard_sampler, pairs, lanes):
    """The looped kernel's float64 partial sums give the mean and SE of summing every pair's X in numpy
    (:func:`pair_values`: the same streams, one lane per pair, no loop), whatever the lanes per pair."""
    import validation.reference.monte_carlo as mc
    monkeypatch.setattr(mc, "LANES", lanes)
    wo = view_direction(60.0, 10.0)
    x = mc.pair_values(courtyard_sampler, wo, (0.5, 0.4, 0.3), 0.3, 0.5, pairs, seed=9)
    mean, se = specular_mc(courtyard_sampler, wo, (0.5, 0.4, 0.3), 0.3, 0.5, pairs, seed=9)
    assert x.shape == (pairs, 3)
    np.testing.assert_allclose(mean, x.mean(0), rtol=1e-12)
    np.testing.assert_allclose(se, x.std(0, ddof=1) / math.sqrt(pairs), rtol=1e-6)


def test_one_kernel_serves_every_view_material_and_seed(courtyard_sampler):
    """The estimate's per-case values are opaque inputs: new views, materials and seeds trace the kernel
    the first estimate traced (same hash), so there is nothing to compile."""
    import drjit as dr

    def hashes(calls):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            for th, phi, c, r, m, seed in calls:
                specular_mc(courtyard_sampler, view_direction(th, phi), c, r, m, 1 << 12, seed=seed)
            return {h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}

    first = hashes([(10.0, 0.0, (0.1, 0.2, 0.3), 0.2, 0.0, 1)])
    later = hashes([(20.0, 3.0, (0.6, 0.5, 0.4), 0.5, 1.0, 5), (85.0, 7.0, (0.9, 0.1, 0.4), 0.05, 0.3, 6),
                    (45.0, 200.0, (0.2, 0.2, 0.2), 0.9, 0.0, 7)])
    assert first and later <= first, (first, later)
