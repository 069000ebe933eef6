"""Engine data in a suite: decorval's own export, read back, scores as decorval; engine data in a wrong
convention shows as the error it causes, in the ladder step of its stage; bad engine data is one line."""
import json

import numpy as np
import pytest

from validation.cli import main

SETTINGS = {"dp.resolution": 32, "dp.supersample": 2, "lut.size": 16}
OAK = ("oak", (0.45, 0.30, 0.18), 0.45, 0.0)
STEEL = ("steel", (0.688, 0.649, 0.687), 0.35, 1.0)


@pytest.fixture(scope="module")
def export(tmp_path_factory):
    d = tmp_path_factory.mktemp("engine")
    from conftest import ENVMAPS
    sets = [a for k, v in SETTINGS.items() for a in ("--set", f"{k}={v}")]
    assert main(["export", str(ENVMAPS / "courtyard.exr"), "--out", str(d / "x"), "--rotation-deg", "25",
                 "--cube-size", "16"] + sets) == 0
    return d / "x"


def _suite(tmp_path, suite_toml, env_extra="", settings_extra=""):
    top = "ladder = true\nphysical = false\n[settings]\n" + "".join(f"{k} = {v}\n" for k, v in SETTINGS.items())
    p = tmp_path / "s.toml"
    p.write_text(suite_toml(env="courtyard", materials=(OAK, STEEL), theta=(0, 70), spp=64,
                            top=top + settings_extra, env_extra="rotation_deg = 25.0\n" + env_extra))
    return p


def _run(suite, out):
    assert main(["run", str(suite), "--out", str(out), "--no-gt-cache"]) in (0, 1)
    return json.loads((out / "results.json").read_text())


def _steps(res):
    return {(c["material"], c["theta_deg"]): {s["step"]: s["rel_error"] for s in c["ladder"]} for c in res["cases"]}


@pytest.fixture(scope="module")
def own(tmp_path_factory, suite_toml):
    d = tmp_path_factory.mktemp("own")
    return _run(_suite(d, suite_toml), d / "out")


@pytest.mark.parametrize("fmt", ["gltf", "unity"])  # the two with a frame and sign change; all four read back in
# tests/validation/engine/test_sh.py
def test_the_models_own_export_scores_as_the_model(export, own, suite_toml, tmp_path, fmt):
    from validation.engine.sh import FILE_NAMES
    extra = (f'sh.coefficients = "{export / fmt / FILE_NAMES[fmt]}"\ndp.levels = "{export / "dp"}"\n')
    res = _run(_suite(tmp_path, suite_toml, extra, f'lut.file = "{export / "lut.exr"}"\n'), tmp_path / "out")
    eng = res["envmaps"][0]["engine"]
    assert eng["sh"]["format"] == fmt and eng["dual_paraboloid"]["resolution"] == 32 and eng["lut"]["axes"]
    mine, theirs = _steps(own), _steps(res)
    for key, steps in theirs.items():
        assert set(steps) == set(mine[key]) - {"ldr_capture"}  # the engine's data is of the map, not its capture
        for step, v in steps.items():
            assert v == pytest.approx(mine[key][step], rel=1e-4, abs=2e-6), (fmt, key, step)


def test_wrong_engine_conventions_show_in_their_ladder_steps(export, own, suite_toml, tmp_path):
    """glTF SH without the Condon-Shortley sign, and a LUT with its axes swapped: the sh_diffuse step of the
    diffuse oak and the lut_storage step of the steel move, by far more than the noise."""
    gl = json.loads((export / "gltf" / "ibl.gltf").read_text())
    light = gl["extensions"]["EXT_lights_image_based"]["lights"][0]
    c = np.array(light["irradianceCoefficients"])
    c[[1, 3, 5, 7]] *= -1  # the signs an exporter in RH01's basis forgets
    light["irradianceCoefficients"] = c.tolist()
    (tmp_path / "wrong.gltf").write_text(json.dumps(gl))
    from validation.engine import images
    lut = images.read_lut(export / "lut.exr")
    from validation.io.exr import write_exr_rgb
    write_exr_rgb(tmp_path / "lut_t.exr", np.concatenate([lut.transpose(1, 0, 2), np.zeros((16, 16, 1))], -1))
    res = _run(_suite(tmp_path, suite_toml, f'sh.coefficients = "{tmp_path / "wrong.gltf"}"\n',
                      f'lut.file = "{tmp_path / "lut_t.exr"}"\n'), tmp_path / "out")
    mine, theirs = _steps(own), _steps(res)
    for theta in (0.0, 70.0):
        assert abs(theirs[("oak", theta)]["sh_diffuse"] - mine[("oak", theta)]["sh_diffuse"]) > 0.05
        assert theirs[("steel", theta)]["dp_filtered"] == pytest.approx(mine[("steel", theta)]["dp_filtered"])
    # at theta 70, n.v = 0.34 lies on the LUT's diagonal (roughness 0.35), where a transposed LUT is right
    assert abs(theirs[("steel", 0.0)]["lut_storage"] - mine[("steel", 0.0)]["lut_storage"]) > 0.02
    html = (tmp_path / "out" / "report.html").read_text()
    assert "wrong.gltf" in html and "lut_t.exr" in html  # the report names the engine data it scored


@pytest.mark.parametrize("env_extra,settings_extra,needle", [
    ('sh.coefficients = "missing.txt"\n', "", "sh.coefficients: "),
    ('sh = { coefficients = "x.txt", format = "ue5" }\n', "", "sh.format = 'ue5': allowed: gltf, filament"),
    ('dp.levels = "nowhere"\n', "", "dp.levels: "),
    ("", 'lut.axes = "nov_rows"\n', "settings.lut.axes needs settings.lut.file"),
    ("", 'lut.file = "lut.exr"\nlut.axes = "diagonal"\n', "settings.lut.axes = 'diagonal'"),
])
def test_bad_engine_data_in_a_suite_is_one_line(suite_toml, tmp_path, capsys, env_extra, settings_extra, needle):
    suite = _suite(tmp_path, suite_toml, env_extra, settings_extra)
    assert main(["run", str(suite), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err, err
