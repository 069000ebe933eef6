"""Bad input gets one line (file, key, what is allowed) and exit status 2, before any rendering."""
import numpy as np
import OpenEXR
import pytest

from validation.cli import main
from validation.io.exr import write_exr_rgb



def _exr(path, channels: dict):
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                      {k: np.ascontiguousarray(v, np.float32) for k, v in channels.items()}) as f:
        f.write(str(path))
    return path


def _good_env(tmp_path, name="env.exr", rgb=None):
    p = tmp_path / name
    write_exr_rgb(p, np.full((16, 32, 3), 0.5, np.float32) if rgb is None else rgb)
    return p


@pytest.fixture
def good_suite(suite_toml):
    """``good_suite(env, edit=None, **kw)``: a valid small suite on env map ``env``, optionally with one edit."""
    def make(env, edit=None, **kw):
        text = suite_toml(env, env_name="room", spp=8, gt_pixels=4, theta=(0, 60),
                          top="ladder = false\nphysical = false", **kw)
        return text.replace(*edit) if edit else text
    return make


def _run(tmp_path, capsys, text):
    suite = tmp_path / "s.toml"
    suite.write_text(text)
    rc = main(["run", str(suite), "--out", str(tmp_path / "out"), "--quiet", "--no-gt-cache"])
    err = capsys.readouterr().err.strip()
    return rc, err, suite


def _assert_one_line(rc, err, *needles):
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("decorval: error: "), err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def _env_cases(tmp_path):
    a = np.full((16, 32), 0.5, np.float32)
    nan = np.full((16, 32, 3), 0.5, np.float32)
    nan[3, 7, 1] = np.nan
    nan[9, 2, 0] = np.inf
    neg = np.full((16, 32, 3), 0.5, np.float32)
    neg[5, 6, 2] = -1.0
    (tmp_path / "empty.exr").write_bytes(b"")
    (tmp_path / "text.exr").write_text("not an image")
    good = _good_env(tmp_path, "full.exr").read_bytes()
    (tmp_path / "cut.exr").write_bytes(good[: len(good) // 2])
    return {
        "missing": (tmp_path / "nowhere.exr", "no such file"),
        "empty": (tmp_path / "empty.exr", "empty file"),
        "not_exr": (tmp_path / "text.exr", "not an OpenEXR file"),
        "truncated": (tmp_path / "cut.exr", "truncated or damaged"),
        "Y_only": (_exr(tmp_path / "y.exr", {"Y": a}), "expected R, G, B"),
        "RGBA": (_exr(tmp_path / "rgba.exr", {"R": a, "G": a, "B": a, "A": np.linspace(0, 1, a.size, dtype=np.float32)
                                                                  .reshape(a.shape)}), "its alpha channel varies (0 to 1)"),
        "renamed": (_exr(tmp_path / "xyz.exr", {"X": a, "Y": a, "Z": a}), "expected R, G, B"),
        "not_2_to_1": (_good_env(tmp_path, "square.exr", np.ones((16, 16, 3), np.float32)), "twice as wide"),
        "tiny": (_good_env(tmp_path, "tiny.exr", np.ones((2, 4, 3), np.float32)), "at least 8x4"),
        "nan_inf": (_good_env(tmp_path, "nan.exr", nan), "2 pixels are NaN, infinite or negative beyond compression noise (first at row 3, column 7"),
        "negative": (_good_env(tmp_path, "neg.exr", neg), "1 pixels are NaN, infinite or negative beyond compression noise (first at row 5, column 6"),
    }


@pytest.mark.parametrize("which", ["missing", "empty", "not_exr", "truncated", "Y_only", "RGBA", "renamed",
                                   "not_2_to_1", "tiny", "nan_inf", "negative"])
def test_bad_env_maps(tmp_path, capsys, good_suite, which):
    path, needle = _env_cases(tmp_path)[which]
    rc, err, suite = _run(tmp_path, capsys, good_suite(str(path)))
    _assert_one_line(rc, err, str(suite), "envmaps[0].file", needle)
    # the sh command says the same about the file
    assert main(["sh", str(path)]) == 2
    _assert_one_line(2, capsys.readouterr().err.strip(), str(path.name))


def test_bad_pixels_are_clamped_only_behind_the_flag(tmp_path, capsys, good_suite):
    path, _ = _env_cases(tmp_path)["nan_inf"]
    rc, err, _ = _run(tmp_path, capsys, good_suite(str(path), env_extra="clamp_bad_pixels = true"))
    assert rc == 0, err
    assert main(["sh", str(path), "--json", "--clamp-bad-pixels"]) == 0


@pytest.mark.parametrize("edit,needles", [
    (("roughness = 0.45", "roughness = 1.5"), ["materials[0].roughness", "1.5"]),
    (("roughness = 0.45", "roughness = -0.1"), ["materials[0].roughness", "-0.1"]),
    (("spp = 8", "spp = 8\ncolour = 1"), ["colour", "unknown key"]),
    (('name = "t"\n', ""), ["name: required key missing"]),
    (("theta_deg = [0, 60]", "theta_deg = []"), ["sweep.theta_deg", "non-empty"]),
    (("spp = 8", "spp = [8"), ["not valid TOML", "line"]),
    (("metallic = 0.0", "metallic = 0.0\nphysical = { conductor = \"Unobtainium\" }"), ["materials[0].physical.conductor"]),
    # a top-level table given as another value (the engine-LUT keys of [settings] were read before it was checked)
    *[(("spp = 8", f"spp = 8\n{key} = {v}"), [f"{key}: expected a table [{key}]"])
      for key in ("settings", "images", "gate") for v in ("[]", "1", '"x"')],
])
def test_bad_suites(tmp_path, capsys, good_suite, edit, needles):
    rc, err, suite = _run(tmp_path, capsys, good_suite(str(_good_env(tmp_path)), edit))
    _assert_one_line(rc, err, str(suite), *needles)


def test_decor_maps_of_different_sizes(tmp_path, capsys, good_suite):
    from PIL import Image
    d = tmp_path / "decor"
    d.mkdir()
    Image.fromarray(np.full((8, 8, 3), 128, np.uint8)).save(d / "base_color.png")
    Image.fromarray(np.full((4, 8), 128, np.uint8)).save(d / "roughness.png")
    text = good_suite(str(_good_env(tmp_path))) + f"""
[[decors]]
name = "mine"
maps = "{d}"
metallic = 0.0
[images]
decors = ["mine"]
envmaps = ["room"]
views = ["grazing_80"]
width = 8
spp = 4
"""
    rc, err, suite = _run(tmp_path, capsys, text)
    _assert_one_line(rc, err, "decors[0].maps", "different sizes")


def _map_with(rows: dict, h=8, w=16):
    a = np.zeros((h, w, 3), np.float32)
    for r, v in rows.items():
        a[r] = v
    return a


@pytest.mark.parametrize("what,rgb", [
    ("black", _map_with({})),
    ("only below the horizon", _map_with({6: 5.0, 7: 5.0})),
    ("only the pole row", _map_with({0: 1000.0})),
    ("denormal", _map_with({r: 1e-40 for r in range(8)})),
])
def test_a_map_that_lights_nothing_is_refused_before_rendering(tmp_path, capsys, good_suite, what, rgb):
    """Every GT of such a map is 0 (Mitsuba samples a texel by L sin theta: the pole row never), so no relative
    error is defined: refused when the suite is read, unless a light of the map reaches the patch."""
    env = _good_env(tmp_path, rgb=rgb)
    _assert_one_line(*_run(tmp_path, capsys, good_suite(env))[:2], "black above the horizon", "envmaps[0].file")


def test_a_black_map_with_a_light_on_the_patch_runs(tmp_path, capsys, good_suite):
    env = _good_env(tmp_path, rgb=_map_with({}))
    light = '[[lights]]\nname = "bulb"\ntype = "point"\nposition = [0.2, 0.0, 0.5]\nintensity = [1.0, 1.0, 1.0]\n'
    text = good_suite(env, env_extra='lights = ["bulb"]', extra=light)
    rc, err, _ = _run(tmp_path, capsys, text)
    assert rc == 0, err


@pytest.mark.parametrize("edit,needle", [
    (("theta_deg = [0, 60]", "theta_deg = [60, 60.0]"), "60 appears twice"),
    (("phi_deg = [0]", "phi_deg = [0.0, -0.0]"), "0 appears twice"),
    (("spp = 8", "spp = 100000000"), "spp = 100000000: must be in [2, 16777216]"),
    (("gt_pixels = 4", "gt_pixels = 4\nname2 = 1"), "name2: unknown key"),
    (('name = "room"', 'name = "ro\\u0000om"'), "control characters"),
    (("theta_deg = [0, 60]", "theta_deg = [0, 89.95]"), "must be in [0, 89.9]"),
])
def test_values_beyond_the_schema_bounds(tmp_path, capsys, good_suite, edit, needle):
    env = _good_env(tmp_path)
    _assert_one_line(*_run(tmp_path, capsys, good_suite(env, edit))[:2], needle)
