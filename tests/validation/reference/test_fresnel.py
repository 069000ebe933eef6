"""Exact Fresnel in float64: published values and limits, and Schlick's end points."""
import math

import numpy as np
import pytest

from validation.reference import fresnel as F


def test_dielectric_fresnel_published_values():
    assert float(F.fresnel_dielectric(1.0, 1.5)) == pytest.approx(0.04, abs=1e-12)
    assert float(F.fresnel_dielectric(0.0, 1.5)) == pytest.approx(1.0, abs=1e-12)
    # Brewster's angle, atan(1.5) = 56.31 deg: the p-polarised part vanishes, F = Rs / 2
    c = math.cos(math.atan(1.5))
    ct = math.sqrt(1 - (1 - c * c) / 1.5 ** 2)
    rs = (c - 1.5 * ct) / (c + 1.5 * ct)
    assert float(F.fresnel_dielectric(c, 1.5)) == pytest.approx(0.5 * rs * rs, rel=1e-12)



def test_conductor_fresnel_reduces_to_the_dielectric_when_k_is_zero():
    cs = np.linspace(0.01, 1.0, 50)
    np.testing.assert_allclose(F.fresnel_conductor(cs, [1.5] * 3, [0.0] * 3)[:, 0], F.fresnel_dielectric(cs, 1.5),
                               rtol=1e-10)



def test_conductor_fresnel_at_normal_and_grazing_incidence():
    eta, k = np.array([0.2, 0.9, 1.1]), np.array([3.9, 2.5, 2.1])
    np.testing.assert_allclose(F.fresnel_conductor(1.0, eta, k), F.conductor_F0(eta, k), rtol=1e-12)
    np.testing.assert_allclose(F.fresnel_conductor(0.0, eta, k), 1.0, atol=1e-12)



def test_schlick_endpoints():
    np.testing.assert_allclose(F.fresnel_schlick(1.0, [0.04, 0.5, 0.9]), [0.04, 0.5, 0.9])
    np.testing.assert_allclose(F.fresnel_schlick(0.0, [0.04, 0.5, 0.9]), 1.0)



def test_the_causes_of_the_model_error_are_computed_from_the_model():
    """A white lacquer at 89 degrees: the diffuse lobe without (1 - F) is most of the model's excess (the seed's
    +840 %); at normal view it is F(0) = 4 % of the diffuse; Schlick's part vanishes at normal view."""
    from validation.reference.fresnel import fresnel_dielectric, model_error_causes
    white = (0.9, 0.9, 0.9)
    c = model_error_causes(math.cos(math.radians(89.0)), [0.3] * 3, [0.1] * 3, white, 0.0, 0.05)
    assert c["diffuse_without_fresnel"] == pytest.approx(0.3 * float(fresnel_dielectric(math.cos(math.radians(89)), 1.5)) / 0.05)
    assert c["diffuse_without_fresnel"] > 5 * abs(c["schlick_fresnel"])
    n = model_error_causes(1.0, [0.3] * 3, [0.1] * 3, white, 0.0, 0.4)
    assert n["diffuse_without_fresnel"] == pytest.approx(0.3 * 0.04 / 0.4, rel=1e-6)
    assert abs(n["schlick_fresnel"]) < 1e-12  # Schlick is exact at normal incidence
    assert model_error_causes(0.5, [1] * 3, [1] * 3, white, 0.0, 0.0) == {"diffuse_without_fresnel": None,
                                                                         "schlick_fresnel": None}


def test_the_physical_counterparts_default_coating_is_the_models_dielectric_f0():
    """The model's metalness workflow fixes F0 = 0.04 for dielectrics; the physical counterpart's coating
    defaults to the index 1.5 that gives it ((n - 1) / (n + 1))^2, so the default model error is the
    material model's, not a mismatched index's."""
    from realtime_model.microfacet import DIELECTRIC_F0
    from validation.config.specs import PhysicalSpec
    from validation.reference.fresnel import ior_to_F0
    assert ior_to_F0(PhysicalSpec().ior) == pytest.approx(DIELECTRIC_F0, rel=1e-12)
