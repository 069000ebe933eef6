"""The float64 quadrature reference itself: furnace values and the exact irradiance of the plane."""
import math

import numpy as np
import pytest

from realtime_model import envmap
from validation.reference.quadrature import exact_irradiance_up, reference_radiance

L_CONST = np.array([0.5, 1.0, 2.0])


def test_exact_irradiance_of_constant_env_is_pi_L():
    env = envmap.Equirect.from_array(np.broadcast_to(L_CONST, (256, 512, 3)).astype(np.float32))
    assert exact_irradiance_up(env) == pytest.approx(math.pi * L_CONST, rel=1e-4)


def test_lower_hemisphere_light_does_not_reach_the_plane():
    rgb = np.zeros((256, 512, 3), np.float32)
    rgb[129:] = 5.0  # only below the horizon
    env = envmap.Equirect.from_array(rgb)
    assert np.all(exact_irradiance_up(env) < 1e-3)


def test_reference_furnace_lambert_like():
    env = envmap.Equirect.from_array(np.broadcast_to(L_CONST, (128, 256, 3)).astype(np.float32))
    # metallic 0, c = 1: diffuse part must be exactly L; the specular adds the F0 = 0.04 albedo
    out = reference_radiance(env, (1, 1, 1), 1.0, 0.0, [0, 0, 1], supersample=2)
    assert np.all(out > L_CONST) and np.all(out < 1.1 * L_CONST)


def test_specular_albedo_is_memoised_by_view_and_roughness_only():
    """F0 enters as F0 A + B, so one (n.v, roughness) quadrature serves every RGB F0; the memoised value is
    the quadrature's own."""
    import numpy as np
    from validation.reference import quadrature as Q
    Q._albedo_scale_bias.cache_clear()
    a = Q.specular_albedo_quadrature(0.37, 0.41, np.array([0.9, 0.6, 0.3]), n_u=256, n_phi=64)
    b = Q.specular_albedo_quadrature(0.37, 0.41, np.array([0.04, 0.04, 0.04]), n_u=256, n_phi=64)
    info = Q._albedo_scale_bias.cache_info()
    assert (info.misses, info.hits) == (1, 1)
    A, B = Q._albedo_scale_bias(0.37, 0.41, "separable", 256, 64)
    assert np.array_equal(a, np.array([0.9, 0.6, 0.3]) * A + B) and np.array_equal(b, np.full(3, 0.04) * A + B)
    assert Q.specular_albedo_quadrature(0.37, 0.41, 0.04, n_u=256, n_phi=64) == 0.04 * A + B
    g_vis, Fc = Q._lobe(0.37, 0.41, "separable", 256, 64)
    assert Q.specular_albedo_quadrature(0.37, 0.41, 0.04, n_u=256, n_phi=64) == pytest.approx(
        float(np.mean(g_vis * (0.04 + 0.96 * Fc))), rel=1e-14)


@pytest.mark.parametrize("g_term", ["separable", "masking_only"])
@pytest.mark.parametrize("NoV, roughness", [(1.0, 0.02), (0.5, 0.4), (0.0871557, 0.05), (0.05, 1.0), (0.3, 0.0)])
def test_albedo_kernel_sums_the_numpy_grid(NoV, roughness, g_term):
    """The drjit float64 kernel evaluates the very grid :func:`_lobe` states in numpy: equal to float64 rounding
    (drjit's and numpy's sine and square root may differ in the last bit)."""
    import numpy as np
    from validation.reference import quadrature as Q
    g_vis, Fc = Q._lobe(NoV, roughness, g_term, 512, 128)
    S0, S1 = Q._albedo_sums(NoV, roughness, g_term, 512, 128)
    assert S0 == pytest.approx(float(np.mean(g_vis)), rel=1e-13, abs=1e-300)
    assert S1 == pytest.approx(float(np.mean(g_vis * Fc)), rel=1e-13, abs=1e-300)


def test_the_float64_sh_reference_is_exact_where_its_quadrature_is():
    """The bands' solid angles sum to 4 pi exactly, so a constant map's L00 is 2 sqrt(pi) L to float64; with
    the rounded constants RH01 publishes (0.282095, ...) it was 7e-7 off, more than the drjit pass it judges.
    On a random map the drjit pass then agrees with it to float32 accumulation."""
    from realtime_model import envmap as E, sh_irradiance as SH
    from validation.reference.quadrature import sh_float64
    rgb = np.full((64, 128, 3), 3.0)
    c = sh_float64(rgb)
    np.testing.assert_allclose(c[0], 2.0 * np.sqrt(np.pi) * 3.0, rtol=1e-12)
    rgb = np.random.default_rng(7).lognormal(0.0, 1.0, (128, 256, 3)).astype(np.float32)
    ref = sh_float64(rgb)
    got = SH.sh_project(E.Equirect.from_array(rgb), 3)
    assert np.abs(got - ref).max() <= 2e-6 * np.abs(ref[0]).max()
