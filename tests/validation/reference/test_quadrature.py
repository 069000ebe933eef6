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
