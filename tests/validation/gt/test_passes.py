"""Renders split into passes: the split, the seeds, and that a split render is the same estimate."""
import numpy as np
import pytest

from validation.gt import passes
from validation.gt import scene as G
from validation.gt.plugins import load


@pytest.mark.parametrize("spp,pixels,cap", [(1024, 1024, 2 ** 24), (7, 3, 6), (2 ** 24, 1024 * 1024, 2 ** 24),
                                            (5, 10 ** 9, 2 ** 24), (1000, 1, 333)])
def test_split_spp_sums_to_spp_and_fits_a_pass(spp, pixels, cap):
    parts = passes.split_spp(spp, pixels, cap)
    assert sum(parts) == spp and min(parts) >= 1
    assert max(parts) - min(parts) <= 1
    assert all(p * pixels <= cap for p in parts) or parts == [1] * spp  # one sample per pixel is the least


def test_pass_seeds_are_32_bit_and_distinct():
    seeds = {passes.pass_seed(12345, k) for k in range(1000)}
    assert len(seeds) == 1000 and passes.pass_seed(12345, 0) == 12345
    assert all(0 <= s < 2 ** 32 for s in seeds)


def test_a_split_render_is_the_same_estimate_as_one_pass(envmap_path):
    """Four passes of 64 spp against one of 256 (independent seeds): the footprint means agree within SE,
    and the per-pixel spread is that of 256 samples, not of 64."""
    d = G.scene_dict(G.envmap_dict(envmap_path("courtyard")), G.decor_bsdf_dict((0.5, 0.4, 0.3), 0.3, 1.0),
                     60.0, 30.0, 256, 16, 0)
    scene = load(d)
    one = np.asarray(passes.render(scene, 256, 7), np.float64)
    split = passes.render(scene, 256, 8, max_samples=16 * 16 * 64)
    assert split.shape == one.shape
    m1, s1, _, _ = G.reduce_image(one)
    m2, s2, _, _ = G.reduce_image(split)
    assert np.all(np.abs(m1 - m2) < 4 * np.hypot(s1, s2)), (m1, m2, s1, s2)
    assert 0.7 < np.mean(s2 / s1) < 1.4  # one pass of 64 would be 2x wider
    quarter = np.asarray(passes.render(scene, 64, 9), np.float64)
    assert np.mean(G.reduce_image(quarter)[1] / s1) > 1.6


def test_one_pass_render_is_unchanged(envmap_path):
    d = G.scene_dict(G.envmap_dict(envmap_path("studio")), G.decor_bsdf_dict((0.5, 0.5, 0.5), 0.5, 0.0),
                     30.0, 0.0, 16, 8, 3)
    from validation.gt.variant import mi
    scene = load(d)
    assert np.array_equal(passes.render(scene, 16, 3), np.array(mi.render(scene, spp=16, seed=3)))
