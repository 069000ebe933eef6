"""Procedural decors: reproducible for a seed, physically plausible maps."""
import numpy as np

from validation.cases import decor


def test_procedural_decors_are_reproducible_and_physical():
    for name in decor.PROCEDURAL:
        a, b = decor.procedural(name, 64, seed=3), decor.procedural(name, 64, seed=3)
        assert np.array_equal(a.base_color, b.base_color) and np.array_equal(a.normal, b.normal)
        assert a.base_color.min() >= 0 and a.base_color.max() <= 1
        np.testing.assert_allclose(np.linalg.norm(a.normal, axis=-1), 1.0, atol=1e-5)
        assert np.all(a.normal[..., 2] > 0.3)
    rust = decor.procedural("rusted_metal", 64)
    assert rust.metallic.min() == 0.0 and rust.metallic.max() == 1.0  # the mask drives metallic
