"""A case exported as Mitsuba XML renders, loaded by ``mitsuba.load_file``, the case's own GT."""
import json
import math

import numpy as np
import pytest

from validation.cli import main


@pytest.fixture(scope="module")
def exported(tmp_path_factory, suite_toml):
    d = tmp_path_factory.mktemp("xml")
    suite = d / "s.toml"
    suite.write_text(suite_toml(spp=64, gt_pixels=16, materials=(("steel", (0.688, 0.649, 0.687), 0.35, 1.0,
                                                                   'physical = { conductor = "Cr" }\n'),),
                                env="interior", env_extra="rotation_deg = 40.0\nlights = [\"lamp\"]\n",
                                extra='[[lights]]\nname = "lamp"\ntype = "point"\nposition = [0.3, 0.1, 0.5]\n'
                                      "intensity = [2.0, 2.0, 2.0]\n"))
    assert main(["export-case", str(suite), "--material", "steel", "--envmap", "interior", "--theta", "80",
                 "--phi", "30", "--out", str(d / "case")]) == 0
    return suite, d / "case"


def _render(path, spp, seed):
    from validation.gt import plugins
    from validation.gt.scene import reduce_image
    from validation.gt.variant import mi
    plugins.register()
    img = np.array(mi.render(mi.load_file(str(path)), spp=spp, seed=seed))
    _, _, y, se = reduce_image(img)
    return y, se


@pytest.mark.parametrize("which", ["physical", "model"])
def test_the_exported_scene_renders_the_cases_gt_within_3_sigma(exported, which):
    from validation.cases.angle import gt_request
    from validation.config import Case, load_suite
    from validation.gt import physical
    from validation.gt.scene import case_seed
    suite_path, folder = exported
    suite = load_suite(suite_path)
    m, env = suite.materials[0], suite.envmaps[0]
    case = Case(m, env, 80.0, 30.0)
    seed = case_seed(*suite.seed_key(*case.key))
    bsdf = physical.bsdf_dict(suite.physical_spec(m.name), m.base_color, m.roughness, m.metallic) \
        if which == "physical" else None
    gt = gt_request(suite, case, seed, bsdf=bsdf).render()
    meta = json.loads((folder / "case.json").read_text())
    assert meta["seed"] == seed and meta["spp"] == 64 and meta["pixels"] == 16
    y, se = _render(folder / f"{which}.xml", 64, seed + 1)  # independent samples: a real agreement test
    z = (y - gt.luminance) / math.hypot(se, gt.stderr_luminance)
    assert abs(z) < 3, (which, y, gt.luminance, z)


def test_the_physical_scene_names_only_mitsubas_plugins(exported):
    text = (exported[1] / "physical.xml").read_text()
    assert 'type="roughconductor"' in text and "decor_ggx" not in text and 'name="filename" value="envmap.exr"' in text
    assert 'type="point"' in text  # the suite's light
    assert "decor_ggx" in (exported[1] / "model.xml").read_text()


def test_unknown_material_is_one_line(exported, tmp_path, capsys):
    assert main(["export-case", str(exported[0]), "--material", "gold", "--envmap", "interior", "--theta", "10",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--material 'gold': not in the suite (has: steel)" in err and "\n" not in err
