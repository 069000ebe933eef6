"""Longer checks, run with ``pytest -m nightly`` (``bash bootstrap.sh nightly``)."""
import numpy as np
import pytest

from validation.gt import scene as G
from validation.reference.quadrature import reference_radiance
from validation.config import load_suite

pytestmark = pytest.mark.nightly


@pytest.mark.parametrize("envname", ["interior", "courtyard", "city"])
@pytest.mark.parametrize("theta", [0.0, 45.0, 75.0])
def test_gt_is_unbiased_against_reference_for_the_quick_materials(envmap_path, equirect, envname, theta):
    """Every rough-enough quick material: GT within 4 sigma (+ reference discretisation) of the float64 reference."""
    suite = load_suite(envmap_path("x").parents[1] / "suites" / "quick.toml")
    for m in suite.materials:
        if m.roughness < 0.2:
            continue  # the grid reference does not resolve narrower lobes
        gt = G.render_case(G.envmap_dict(envmap_path(envname)), G.decor_bsdf_dict(m.base_color, m.roughness, m.metallic),
                           theta, 33.0, spp=2048, pixels=32, seed=int(theta) + 1)
        ref = reference_radiance(equirect(envname), m.base_color, m.roughness, m.metallic, G.view_direction(theta, 33.0))
        diff = np.abs(np.asarray(gt.rgb) - ref)
        assert np.all(diff <= 4 * np.asarray(gt.stderr) + 2e-3 * ref), (m.name, gt.rgb, gt.stderr, ref)


def test_exact_ladder_step_agrees_with_gt_on_the_quick_suite(tmp_path, envmap_path):
    """On every quick case the exact step and GT differ by noise only: z is ~N(0, 1).

    With 200 cases a few |z| near 3 are expected by chance; a bias would show as a shifted
    or widened z distribution, or as a case far outside (|z| > 4.5, p ~ 1e-3 over 200 cases).
    """
    import numpy as np
    from validation.run.runner import run_suite
    suite = load_suite(envmap_path("x").parents[1] / "suites" / "quick.toml")
    data = run_suite(suite, tmp_path / "quick", progress=None)
    z = np.array([s["z"] for c in data["cases"] for s in c["ladder"] if s["step"] == "exact"])
    assert len(z) == len(data["cases"])
    assert np.max(np.abs(z)) < 4.5
    assert abs(np.mean(z)) < 0.3 and np.std(z) < 1.3
    assert np.mean(np.abs(z) > 2) < 0.12
