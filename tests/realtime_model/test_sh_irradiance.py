"""SH transform/integrate/convolve/matrix form against RH01's values and float64 references."""
import math

import numpy as np
import pytest

from realtime_model import envmap, sh_irradiance as sh
from realtime_model._dr import Array3f


def test_basis_constants_are_rh01():
    # RH01, section 2: the normalisation constants of the real basis
    d = (np.array([1.0]), np.array([0.0]), np.array([0.0]))
    y = [float(np.asarray(v).ravel()[0]) for v in sh.sh_basis(d)]
    assert y[0] == pytest.approx(0.282095, abs=1e-6)
    assert y[3] == pytest.approx(0.488603, abs=1e-6)        # y11 = 0.488603 x
    assert y[8] == pytest.approx(0.546274, abs=1e-6)        # y22 = 0.546274 (x^2 - y^2)
    assert y[6] == pytest.approx(-0.315392, abs=1e-6)       # y20 = 0.315392 (3z^2 - 1)
    d = (np.array([1 / math.sqrt(2)]), np.array([1 / math.sqrt(2)]), np.array([0.0]))
    assert float(sh.sh_basis(d)[4][0]) == pytest.approx(1.092548 / 2, abs=1e-6)  # y2-2 = 1.092548 xy


def test_matrix_constants_follow_from_basis_and_A_hat():
    # RH01 eq. 12 constants are A_hat_l times basis constants; RH01 prints them to six digits from rounded basis
    # constants, so its c2 = 0.511664 and c3 = 0.743125 are the exact 0.5116634 and 0.7431239 rounded up
    for c, printed in zip((sh.C1, sh.C2, sh.C3, sh.C4, sh.C5), (0.429043, 0.511664, 0.743125, 0.886227, 0.247708)):
        assert c == pytest.approx(printed, abs=1.2e-6)
    assert sh.C1 == pytest.approx(math.pi / 4 * math.sqrt(15 / (16 * math.pi)), rel=1e-15)
    assert sh.C2 == pytest.approx(2 * math.pi / 3 * math.sqrt(3 / (4 * math.pi)) / 2, rel=1e-15)
    assert sh.C3 == pytest.approx(math.pi / 4 * math.sqrt(5 / (16 * math.pi)) * 3, rel=1e-15)
    assert sh.C4 == pytest.approx(math.pi * 0.5 / math.sqrt(math.pi), rel=1e-15)
    assert sh.C5 == pytest.approx(math.pi / 4 * math.sqrt(5 / (16 * math.pi)), rel=1e-15)
    assert sh.A_HAT == pytest.approx((math.pi, 2 * math.pi / 3, math.pi / 4, 0.0, -math.pi / 24))


def test_basis_is_orthonormal():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2_000_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Y = np.stack([np.broadcast_to(y, (len(d),)) for y in sh.sh_basis((d[:, 0], d[:, 1], d[:, 2]))])
    G = Y @ Y.T * (4 * math.pi / len(d))
    assert np.allclose(G, np.eye(9), atol=1e-2)


def test_constant_map():
    L = 1.7
    env = envmap.Equirect.from_array(np.full((512, 1024, 3), L, np.float32))
    c = sh.sh_project(env)
    assert c[0] == pytest.approx([2 * math.sqrt(math.pi) * L] * 3, rel=1e-6)
    # exact zeros but for the O(1/H^2) quadrature error of the band weights (y20: 3.5e-6 L00)
    assert np.max(np.abs(c[1:])) < 1e-5 * c[0, 0]
    # and its irradiance is pi L everywhere
    M = sh.irradiance_matrices(c)
    for n in [(0, 0, 1), (1, 0, 0), (0.6, 0, -0.8)]:
        E = sh.eval_irradiance_matrix(M, Array3f(*n))
        assert float(np.asarray(E[0])[0]) == pytest.approx(math.pi * L, rel=1e-4)


def test_constant_4k_map_keeps_precision():
    """SH integrate over 4096 x 2048 texels accumulates in float64."""
    env = envmap.Equirect.from_array(np.full((2048, 4096, 3), 3.0, np.float32))
    c = sh.sh_project(env)
    assert c[0, 1] == pytest.approx(2 * math.sqrt(math.pi) * 3.0, rel=1e-6)


def _synthetic_map(H, W, coeffs):
    """Radiance sum_k coeffs[k] y_k on the lookup's data points (row i at theta = pi i/(H-1))."""
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    th, ph = math.pi * ii / (H - 1), 2 * math.pi * (jj + 0.5) / W
    x, y, z = np.sin(th) * np.sin(ph), np.sin(th) * np.cos(ph), np.cos(th)
    Y = sh.sh_basis((x, y, z))
    L = sum(np.asarray(coeffs)[k][None, None, :] * np.asarray(Y[k] + 0 * x)[..., None] for k in range(9))
    return L.astype(np.float32)


COEFFS = np.array([[2.0, 1.5, 1.0], [0.3, 0.1, 0.0], [0.8, 0.6, 0.4], [-0.2, 0.1, 0.3],
                   [0.1, 0.0, -0.1], [0.05, 0.1, 0.0], [0.3, 0.2, 0.1], [-0.1, 0.0, 0.2], [0.2, -0.1, 0.0]])


def test_projection_recovers_band_limited_map():
    env = envmap.Equirect.from_array(_synthetic_map(512, 1024, COEFFS))
    c = sh.sh_project(env)
    assert np.allclose(c, COEFFS, atol=2e-4 * np.abs(COEFFS).max())


def test_matrix_form_equals_convolved_sh():
    rng = np.random.default_rng(4)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    nd = Array3f(*[n[:, k].astype(np.float32) for k in range(3)])
    E1 = sh.eval_irradiance_matrix(sh.irradiance_matrices(COEFFS), nd)
    E2 = sh.eval_sh(sh.sh_convolve(COEFFS), nd)
    for k in range(3):
        # RH01's constants are given to 6 digits: agreement to that precision
        assert np.allclose(np.asarray(E1[k]), np.asarray(E2[k]), rtol=2e-6, atol=2e-6)


def test_irradiance_matches_brute_force_cosine_integral():
    """For a map within l <= 2 the order-3 SH irradiance is exact (RH01 eq. 7-9)."""
    env = envmap.Equirect.from_array(_synthetic_map(512, 1024, COEFFS))
    M = sh.irradiance_matrices(sh.sh_project(env))
    d, w = envmap.texel_directions_and_weights(1024, 512)
    d = np.stack([np.asarray(d[k], np.float64) for k in range(3)], -1)
    w = np.asarray(w, np.float64)
    L = np.stack([np.asarray(c, np.float64) for c in env.channels], -1)
    for n in [(0, 0, 1), (0.6, 0.0, 0.8), (0.0, -1.0, 0.0), (0.36, 0.48, -0.8)]:
        n = np.asarray(n, float) / np.linalg.norm(n)
        ref = (L * (np.maximum(d @ n, 0) * w)[:, None]).sum(0)
        E = sh.eval_irradiance_matrix(M, Array3f(*[float(v) for v in n]))
        got = np.array([float(np.asarray(E[k])[0]) for k in range(3)])
        assert np.allclose(got, ref, rtol=2e-3)


def test_fused_projection_equals_transform_then_integrate(equirect):
    """sh_project's separable one pass is the two-stage float64 sum, to its float32 partial sums."""
    for name, rot in (("courtyard", 0.0), ("interior", 33.0)):
        env = equirect(name, rot)
        for order in (3, 5):
            a = sh.sh_project(env, order)
            b = sh.sh_integrate(sh.sh_transform(env, order))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.abs(b).max())


def test_fused_projection_is_the_same_on_any_thread_count(equirect):
    """Every bit of the coefficients whatever the number of drjit's threads and however they take its blocks
    (a run on a 1-thread Dask worker and one in a 2-thread process must agree: ``validation.run.cluster``)."""
    from realtime_model._dr import dr
    before = dr.thread_count()
    try:
        for name in ("night", "interior"):
            env = equirect(name)
            got = set()
            for n in (1, 2, 3, 2, 4, 2):
                dr.set_thread_count(n)
                got.add(sh.sh_project(env).tobytes())
            assert len(got) == 1, (name, len(got))
    finally:
        dr.set_thread_count(before)


def test_projection_tables_are_aligned_so_its_kernel_is_the_same_in_every_run(monkeypatch):
    """drjit reads numpy memory in place, and whether a tile's 8 texels of a column table were read as one packet
    or as 8 gathers depended on where numpy had put the table: the projection's kernel hashed differently from
    one run to the next and missed drjit's disk cache (the stability checks compiled it again in warm runs).
    Every table is 64-byte aligned now (``realtime_model._dr.from_numpy``), and rebuilt tables trace the same
    kernel."""
    from realtime_model._dr import ALIGN, dr
    rng = np.random.default_rng(5)
    env = envmap.Equirect.from_array(rng.lognormal(0, 1, (16, 32, 3)).astype(np.float32))
    hashes = set()
    for k in range(4):
        monkeypatch.setattr(sh, "_SH_TABLES", {})
        junk = [np.empty(3 + 5 * k, np.float32) for _ in range(k)]  # other places for numpy's next arrays
        rows, cols = sh._sh_tables(env.width, env.height, 0.0, 3)
        assert all(np.asarray(t).ctypes.data % ALIGN == 0 for t in (rows, *cols))
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            sh.sh_project(env, 3)
            hashes |= {h["hash"] for h in dr.kernel_history() if h["type"] == dr.KernelType.JIT}
        del junk
    assert len(hashes) == 1, hashes


@pytest.mark.parametrize("shape", [(32, 64), (30, 60), (25, 50), (13, 45), (4, 8)])
def test_fused_projection_any_map_size(shape):
    """Packets of 8, 4, 2 and 1 texels, and a last row block shorter than the others."""
    rng = np.random.default_rng(sum(shape))
    env = envmap.Equirect.from_array(rng.lognormal(0, 1, shape + (3,)).astype(np.float32), 71.0)
    a = sh.sh_project(env, 5)
    b = sh.sh_integrate(sh.sh_transform(env, 5))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.abs(b).max())


def test_basis_separates_into_polar_and_azimuthal_factors():
    """y_lm(theta, phi') = a_lm(theta) b_m(phi'), b = 1, cos m phi' or sin m phi' (sh_factors)."""
    rng = np.random.default_rng(3)
    th, ph = np.arccos(rng.uniform(-1, 1, 500)), rng.uniform(-math.pi, math.pi, 500)
    d = (np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th))
    Y = sh.sh_basis(d, 5)
    for k, (m, kind) in enumerate(sh.sh_factors(5)):
        b = {"1": np.ones_like(ph), "cos": np.cos(m * ph), "sin": np.sin(m * ph)}[kind]
        at = math.pi / (2 * m) if kind == "sin" else 0.0
        a = sh.sh_basis((np.sin(th) * math.cos(at), np.sin(th) * math.sin(at), np.cos(th)), 5)[k]
        np.testing.assert_allclose(Y[k], a * b, atol=1e-12)
