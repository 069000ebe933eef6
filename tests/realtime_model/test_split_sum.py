"""Split sum: BRDF LUT against float64 quadrature and furnace identities; prefiltered radiance."""

import numpy as np
import pytest

from realtime_model import dual_paraboloid as dp
from realtime_model import envmap, split_sum as ss
from realtime_model import importance_sampling as isamp
from realtime_model._dr import Array3f, Float, UInt32
from validation.reference.quadrature import specular_albedo_quadrature as albedo_quadrature


@pytest.fixture(scope="module")
def lut():
    return ss.brdf_lut(32, 1024)


def _worst_furnace_error(lut, step=4, j0=0):
    S = lut.shape[0]
    worst = 0.0
    for i in range(0, S, step):
        for j in range(j0, S, step):
            r, NoV = (i + 0.5) / S, (j + 0.5) / S
            worst = max(worst, abs(lut[i, j].sum() - albedo_quadrature(NoV, r)))
    return worst


def test_lut_axes_and_white_furnace_against_quadrature(lut):
    """A + B is the directional albedo of the white (F0 = 1) specular lobe: the furnace value.

    With Karis' 1024 Hammersley samples the worst cell (grazing, roughness ~0.5)
    is off by ~8e-3; that is integration error: with 65536 samples it is < 2e-3
    (away from n.v < 0.09, where the reference quadrature itself converges slowly).
    """
    assert _worst_furnace_error(lut) < 9e-3
    assert _worst_furnace_error(ss.brdf_lut(16, 65536), step=3, j0=1) < 2e-3


def test_lut_fresnel_split_against_quadrature(lut):
    """F0 A + B is the albedo with Schlick's Fresnel, for a dielectric and a metal F0."""
    S = lut.shape[0]
    for i, j in [(5, 20), (14, 3), (25, 28), (31, 1)]:
        r, NoV = (i + 0.5) / S, (j + 0.5) / S
        for F0 in (0.04, 0.9):
            assert F0 * lut[i, j, 0] + lut[i, j, 1] == pytest.approx(albedo_quadrature(NoV, r, F0), abs=9e-3)


def test_lut_masking_only_is_one_where_nothing_goes_below_the_horizon():
    lut = ss.brdf_lut(16, 1024, g_term="masking_only")
    S = 16
    rough = (np.arange(S) + 0.5) / S
    nov = (np.arange(S) + 0.5) / S
    total = lut.sum(-1)
    assert np.all(total <= 1 + 3e-3)
    sel = (rough[:, None] <= 0.2) & (nov[None, :] >= 0.5)
    assert np.allclose(total[sel], 1.0, atol=3e-3)


def test_lut_lookup_at_texel_centres_and_clamped(lut):
    S = lut.shape[0]
    A, B = ss.lut_lookup(lut, Float([(3 + 0.5) / S, 0.0, 1.0]), Float([(7 + 0.5) / S, 0.0, 1.0]))
    A, B = np.asarray(A), np.asarray(B)
    assert A[0] == pytest.approx(lut[7, 3, 0], rel=1e-6) and B[0] == pytest.approx(lut[7, 3, 1], rel=1e-6)
    assert A[1] == pytest.approx(lut[0, 0, 0], rel=1e-6)
    assert A[2] == pytest.approx(lut[-1, -1, 0], rel=1e-6)
    An, _ = ss.lut_lookup(lut, Float((3 + 0.4) / S), Float((7 + 0.6) / S), "nearest")
    assert np.asarray(An)[0] == pytest.approx(lut[7, 3, 0])


def test_prefiltered_radiance_of_constant_env_is_that_constant():
    env = envmap.Equirect.from_array(np.full((64, 128, 3), [0.5, 1.0, 2.0], np.float32))
    m = dp.build(env, 64)
    R = Array3f([0.0, 0.8, 0.0], [0.0, 0.0, 0.6], [1.0, 0.6, 0.8])
    for r in (0.05, 0.5, 1.0):
        L = ss.prefiltered_radiance(m, R, r, 32)
        for k, want in enumerate((0.5, 1.0, 2.0)):
            assert np.allclose(np.asarray(L[k]), want, rtol=1e-5)


def test_prefiltered_radiance_at_low_roughness_is_the_mirror_lookup():
    H, W = 128, 256
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    d = envmap.uv_to_direction(Float(((jj + 0.5) / W).ravel().astype(np.float32)),
                               Float((ii / (H - 1)).ravel().astype(np.float32)))
    rgb = np.stack([1 + 0.5 * np.asarray(d.x), 1 + 0.5 * np.asarray(d.z), 1 + 0 * np.asarray(d.z)], -1)
    env = envmap.Equirect.from_array(rgb.reshape(H, W, 3).astype(np.float32))
    m = dp.build(env, 128)
    R = Array3f(0.6, 0.0, 0.8)
    L = ss.prefiltered_radiance(m, R, 0.02, 32)
    assert float(np.asarray(L[0])[0]) == pytest.approx(1 + 0.5 * 0.6, rel=2e-3)
    assert float(np.asarray(L[1])[0]) == pytest.approx(1 + 0.5 * 0.8, rel=2e-3)


@pytest.mark.parametrize("n_samples", [8, 32, 100])
def test_sample_sums_are_each_points_sum_over_its_point_set(n_samples):
    """Each point's sum over its samples (:func:`_sample_sums`) is the float64 sum of its terms, to float32
    rounding: here u1 + 2 u2 of the rotated Hammersley set, which differs from point to point."""
    from realtime_model import importance_sampling as _is
    from realtime_model._dr import UInt32, dr
    n_pts = 1000
    (got,) = ss._sample_sums(n_pts, n_samples, "hammersley_rotated", lambda u1, u2: (u1 + 2.0 * u2,),
                             (dr.zeros(Float, n_pts),))
    k = np.arange(n_samples)
    u1, u2 = k / n_samples, np.array([int(f"{i:032b}"[::-1], 2) / 2.0 ** 32 for i in k])  # Hammersley
    r1, r2 = (np.asarray(x, np.float64)[:, None] for x in _is.hash_to_unit(dr.arange(UInt32, n_pts)))
    want = ((u1 + r1) % 1.0 + 2.0 * ((u2 + r2) % 1.0)).sum(axis=1)
    np.testing.assert_allclose(np.asarray(got), want, rtol=1e-6 * n_samples)


def _random_dp(side=32):
    rng = np.random.default_rng(3)
    return dp.build(envmap.Equirect.from_array(rng.lognormal(0, 2, (64, 128, 3)).astype(np.float32)), side)


def test_a_points_samples_are_summed_in_its_own_lane():
    """The kernels of the first sum and of the filtered specular of 3 points at 32 samples are 3 lanes wide:
    no point's samples span lanes, which drjit's threads could take in either order (with a lane per sample,
    scatter-added into its point's sum, a single point's value changed in its last bit now and then). The one
    other kernel, 32 lanes wide, is the first sum's table of its samples (one lane per sample, no sums)."""
    from realtime_model._dr import dr, vec3_from_numpy
    m = _random_dp()
    d = np.array([[0.3, -0.2, 0.93], [0.0, 0.6, 0.8], [-0.5, 0.1, 0.86]], np.float32)
    for f in (lambda: ss.prefiltered_radiance(m, vec3_from_numpy(d), 0.45, 32),
              lambda: ss.specular_filtered_is(m, vec3_from_numpy(d * [-1, -1, 1]), (0.5, 0.4, 0.3), 0.45, 0.0, 32)):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            dr.eval(f())
            sizes = {h["size"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}
        assert 3 in sizes and sizes <= {3, 32}, sizes


def test_one_kernel_serves_every_sample_count():
    """The sample count N (the loop's bound, Hammersley's 1/N, the lod's N) and the lod bias are opaque kernel
    inputs: the first sum and the filtered specular at another N and bias trace the kernels of the first (with N a
    literal, each point of the quick suite's Pareto sweep compiled 13-17 kernels of its own), and 1/N is the
    float32 a literal gives."""
    from realtime_model._dr import dr, vec3_from_numpy
    m = _random_dp()
    d = np.array([[0.3, -0.2, 0.93], [0.0, 0.6, 0.8], [-0.5, 0.1, 0.86]], np.float32)

    def run(n, bias):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            out = [ss.prefiltered_radiance(m, vec3_from_numpy(d), 0.45, n, bias),
                   ss.specular_filtered_is(m, vec3_from_numpy(d * [-1, -1, 1]), (0.5, 0.4, 0.3), 0.45, 0.0, n,
                                           bias),
                   ss.prefiltered_radiance(m, vec3_from_numpy(d), 0.45, n, bias, "hammersley_rotated")]
            dr.eval(out)
            hashes = {h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}
        return [np.asarray(o) for o in out], hashes

    _, first = run(32, 1.0)
    for n, bias in ((8, 1.0), (128, 0.5), (5000, 1.0)):  # 5000: the compensated sums
        got, hashes = run(n, bias)
        if n < ss.COMPENSATED_SAMPLES:
            assert hashes <= first, (n, hashes - first)
        # the same values as the estimator written with N as a Python number (what a literal gives)
        u1, u2 = isamp.hammersley(dr.arange(UInt32, n), n)
        np.testing.assert_array_equal(np.asarray(u1), np.arange(n, dtype=np.float32) * np.float32(1.0 / n))
        assert all(np.all(np.isfinite(g)) for g in got)


def test_a_points_specular_has_the_same_bits_on_any_thread_count_and_every_run():
    """One shading point's first sum and filtered specular (the ladder's and the angle cases' single points)
    repeat to the bit, at 1 to 4 threads: drjit splits a small launch among its threads, and a sum over lanes
    shared by them changed in its last bit now and then (with 8-lane vectors, about one evaluation in 40 of
    the behaviour suite's grazing oak at 2 threads)."""
    from realtime_model._dr import dr
    m = _random_dp()
    before = dr.thread_count()
    got = set()
    try:
        for i in range(240):
            dr.set_thread_count((1, 2, 3, 4, 2, 2)[i % 6])
            a = ss.prefiltered_radiance(m, Array3f(0.3, -0.2, 0.93), 0.45, 32)
            b = ss.specular_filtered_is(m, np.array([-0.3, 0.2, 0.93]), (0.5, 0.4, 0.3), 0.45, 0.0, 32)
            got.add(tuple(float(np.asarray(x[c])[0]) for x in (a, b) for c in range(3)))
    finally:
        dr.set_thread_count(before)
    assert len(got) == 1, got


def test_sums_of_many_samples_keep_float32_precision(monkeypatch):
    """From :data:`COMPENSATED_SAMPLES` on, a point's sum over N samples is the exact sum to float32 precision:
    here the Hammersley set's u1 = k/N and u2 (a permutation of the same values), each summing to (N - 1)/2
    exactly. A plain float32 sum drops each term below half an ulp of the sum so far, and is checked to."""
    from realtime_model._dr import dr
    n_pts, N = 16, 1 << 20
    want = (N - 1) / 2.0

    def sums():
        got = ss._sample_sums(n_pts, N, "hammersley", lambda u1, u2: (u1, u2), (dr.zeros(Float, n_pts),) * 2)
        return [np.asarray(g, np.float64) for g in got]
    for s in sums():
        np.testing.assert_allclose(s, want, rtol=1e-6)
    monkeypatch.setattr(ss, "COMPENSATED_SAMPLES", 2 * N)  # the plain sum
    assert max(np.max(np.abs(s / want - 1)) for s in sums()) > 1e-5


@pytest.mark.parametrize("lod_formula", ["colbert_krivanek", "none"])
def test_the_first_sums_table_of_samples_gives_the_samples_made_at_every_point(lod_formula):
    """At one roughness the first sum reads its samples' half vectors and pdfs from a table made once
    (:func:`_first_sum_samples`); with a roughness per point it makes them at every point, as the estimator is
    written. The two give the same bits (the same operations, in another kernel)."""
    from realtime_model._dr import dr, vec3_from_numpy
    m = _random_dp(64)
    rng = np.random.default_rng(11)
    d = rng.normal(size=(500, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.05
    d = vec3_from_numpy((d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32))
    for r in (0.05, 0.45, 0.9):
        table = ss.prefiltered_radiance(m, d, r, 32, lod_formula=lod_formula)
        made = ss.prefiltered_radiance(m, d, dr.full(Float, r, 500), 32, lod_formula=lod_formula)
        a = np.stack([np.asarray(table[c]) for c in range(3)])
        b = np.stack([np.asarray(made[c]) for c in range(3)])
        assert np.array_equal(a, b), np.max(np.abs(a - b) / np.abs(b))
