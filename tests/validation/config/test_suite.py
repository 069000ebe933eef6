"""Suite files: the shipped suites parse; every bad key gives one line naming file and key."""
from pathlib import Path

import pytest

from validation.config import SuiteError, load_suite

ROOT = Path(__file__).resolve().parents[3]
GOOD = """
name = "t"
spp = 16
[[envmaps]]
name = "studio"
file = "{env}"
rotation_deg = 10
[[materials]]
name = "oak"
base_color = [0.45, 0.30, 0.18]
roughness = 0.45
metallic = 0.0
[sweep]
theta_deg = [0, 60]
phi_deg = [0, 90]
"""


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text.replace("{env}", str(ROOT / "scenes/envmaps/studio.exr")))
    return p


@pytest.mark.parametrize("name", ["quick", "nightly"])
def test_shipped_suites_parse(name):
    s = load_suite(ROOT / "scenes" / "suites" / f"{name}.toml")
    assert s.name == name and s.cases()
    names = {m.name for m in s.materials}
    assert any(m.roughness <= 0.1 for m in s.materials)
    assert any(m.metallic == 1.0 for m in s.materials)
    assert len(names) >= 5


def test_good_suite(tmp_path):
    s = load_suite(_write(tmp_path, GOOD))
    assert len(s.cases()) == 4 and s.envmaps[0].rotation_deg == 10.0
    assert s.envmaps[0].file.is_absolute()


@pytest.mark.parametrize("edit,key", [
    (("roughness = 0.45", "roughness = 1.5"), "materials[0].roughness"),
    (("metallic = 0.0", "metallic = \"no\""), "materials[0].metallic"),
    (("base_color = [0.45, 0.30, 0.18]", "base_color = [0.45, 0.30]"), "materials[0].base_color"),
    (("theta_deg = [0, 60]", "theta_deg = [0, 90]"), "sweep.theta_deg"),
    (("spp = 16", "spp = 1"), "spp"),
    (("spp = 16", "spp = 16\nspp_typo = 3"), "spp_typo"),
    (("rotation_deg = 10", "rotation = 10"), "envmaps[0].rotation"),
    (('file = "{env}"', 'file = "nowhere.exr"'), "envmaps[0].file"),
    (('name = "t"', ''), "name"),
])
def test_bad_suites_give_one_line(tmp_path, edit, key):
    p = _write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(SuiteError) as exc:
        load_suite(p)
    msg = str(exc.value)
    assert "\n" not in msg and str(p) in msg and key in msg


def test_not_toml(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text("name = [")
    with pytest.raises(SuiteError, match="not valid TOML"):
        load_suite(p)


def test_settings_table(tmp_path):
    s = load_suite(_write(tmp_path, GOOD + "\n[settings]\nspecular.samples = 64\n[settings.dp]\nresolution = 128\n"))
    assert s.settings.specular.samples == 64 and s.settings.dp.resolution == 128
    with pytest.raises(SuiteError, match=r"settings\.specular\.bogus: unknown setting"):
        load_suite(_write(tmp_path, GOOD + "\n[settings]\nspecular.bogus = 1\n"))
    with pytest.raises(SuiteError, match=r"settings\.lut\.filter = 'cubic': allowed: bilinear, nearest"):
        load_suite(_write(tmp_path, GOOD + "\n[settings]\nlut.filter = 'cubic'\n"))
    with pytest.raises(SuiteError, match=r"settings\.dp\.resolution = 100: a power of two"):
        load_suite(_write(tmp_path, GOOD + "\n[settings]\ndp.resolution = 100\n"))


LIGHTS = """
[[lights]]
name = "torch"
type = "spot"
position = [0.4, -0.3, 0.6]
target = [0, 0, 0]
intensity = [6, 5, 4]
cutoff_angle = 25
"""


def test_lights_attach_to_envmaps(tmp_path):
    s = load_suite(_write(tmp_path, GOOD.replace("rotation_deg = 10", 'rotation_deg = 10\nlights = ["torch"]') + LIGHTS))
    (light,) = s.envmaps[0].lights
    assert light.cutoff_angle == 25.0 and light.beam_width is None and light.position == (0.4, -0.3, 0.6)


@pytest.mark.parametrize("edit,key", [
    (('type = "spot"', 'type = "laser"'), "lights[0].type"),
    (("position = [0.4, -0.3, 0.6]", "position = [0.4, -0.3, -0.6]"), "lights[0].position"),
    (("cutoff_angle = 25", "cutoff_angle = 95"), "lights[0].cutoff_angle"),
    (("intensity = [6, 5, 4]", "intensity = [6, 5]"), "lights[0].intensity"),
])
def test_bad_lights(tmp_path, edit, key):
    text = GOOD.replace("rotation_deg = 10", 'rotation_deg = 10\nlights = ["torch"]') + LIGHTS.replace(*edit)
    with pytest.raises(SuiteError, match=key.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        load_suite(_write(tmp_path, text))


def test_unknown_light_name(tmp_path):
    with pytest.raises(SuiteError, match=r"envmaps\[0\]\.lights"):
        load_suite(_write(tmp_path, GOOD.replace("rotation_deg = 10", 'rotation_deg = 10\nlights = ["nope"]')))


def test_physical_counterparts():
    s = load_suite(ROOT / "scenes" / "suites" / "quick.toml")
    assert s.physical
    assert s.physical_spec("oak_satin_lacquer").ior == 1.5 and not s.physical_spec("oak_satin_lacquer").has_conductor
    assert s.physical_spec("brushed_steel").conductor == "Cr"


def test_a_metal_without_conductor_has_no_counterpart(tmp_path):
    s = load_suite(_write(tmp_path, GOOD.replace("metallic = 0.0", "metallic = 1.0")))
    assert s.physical_spec("oak") is None
    s = load_suite(_write(tmp_path, GOOD.replace('name = "t"', 'name = "t"\nphysical = false')))
    assert s.physical_spec("oak") is None


@pytest.mark.parametrize("edit,key,msg", [
    (("metallic = 0.0", "metallic = 1.0\nphysical = { ior = 1.5 }"), "materials[0].physical", "needs conductor"),
    (("metallic = 0.0", 'metallic = 1.0\nphysical = { conductor = "Fe" }'), "materials[0].physical.conductor",
     "not a measured conductor"),
    (("metallic = 0.0", "metallic = 1.0\nphysical = { eta = [1, 1, 1] }"), "materials[0].physical", "go together"),
    (("metallic = 0.0", "metallic = 0.0\nphysical = { ior = 0.5 }"), "materials[0].physical.ior", ""),
    (("metallic = 0.0", "metallic = 0.0\nphysical = { coat = 1 }"), "materials[0].physical.coat", ""),
    (('name = "t"', 'name = "t"\nphysical = "yes"'), "physical", "true or false"),
])
def test_bad_physical(tmp_path, edit, key, msg):
    p = _write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(SuiteError) as exc:
        load_suite(p)
    text = str(exc.value)
    assert "\n" not in text and str(p) in text and key in text and msg in text


def test_decor_suite_parses():
    s = load_suite(ROOT / "scenes" / "suites" / "decor.toml")
    im = s.images
    assert len(im.decors) >= 4 and len(im.envmaps) >= 2 and len(im.views) >= 3
    from validation.cases.views import named_views
    views = named_views()
    lit = [v for v in im.views if views[v].light is not None]
    assert lit and len(lit) < len(im.views)  # with and without the flashlight


def test_names_a_suite_may_use_are_built():
    """Every procedural decor and named view a suite may name is one the cases layer builds."""
    from validation.cases.decor import procedural
    from validation.cases.views import named_views
    from validation.config.names import PROCEDURAL_DECORS, VIEW_NAMES
    from validation.io.maps import DecorMaps
    for name in PROCEDURAL_DECORS:
        maps = procedural(name, res=16)
        assert isinstance(maps, DecorMaps) and maps.shape == (16, 16), name
    assert tuple(named_views()) == VIEW_NAMES


@pytest.mark.parametrize("table", ["lights", "decors", "materials", "envmaps"])
def test_an_entry_of_an_array_of_tables_that_is_not_a_table(tmp_path, table):
    """``lights = [1, 2]`` or ``materials = ["oak"]``: one line naming the entry, not a crash."""
    head, _, rest = GOOD.partition("[[envmaps]]")
    envmaps, _, rest = ("[[envmaps]]" + rest).partition("[[materials]]")
    materials, _, sweep = ("[[materials]]" + rest).partition("[sweep]")
    tabs = {"envmaps": envmaps, "materials": materials}
    text = head + f"{table} = [1, 2]\n" + "".join(v for k, v in tabs.items() if k != table) + "[sweep]" + sweep
    with pytest.raises(SuiteError) as e:
        load_suite(_write(tmp_path, text))
    msg = str(e.value)
    assert "\n" not in msg and f"{table}[0] = 1: expected a table" in msg, msg


def test_gate_table_and_gt_seed(tmp_path):
    text = GOOD.replace("spp = 16", "spp = 16\ngt_seed = 7") + (
        "[gate]\nalpha = 0.05\ntolerance_pp = 0.01\npixel_fraction = 0.01\n[gate.materials]\noak = 0.2\n")
    s = load_suite(_write(tmp_path, text))
    assert s.gt_seed == 7 and s.gate == {"alpha": 0.05, "tolerance_pp": 0.01, "pixel_fraction": 0.01,
                                         "materials": {"oak": 0.2}}
    assert s.seed_key(1) == ("t", "gt_seed", 7, 1)
    assert load_suite(_write(tmp_path, GOOD)).seed_key(1) == ("t", 1)  # 0: the seeds of before gt_seed


@pytest.mark.parametrize("extra,key", [
    ("[gate]\nalpha = 0.0\n", "gate.alpha"), ("[gate]\nalpha = 1.0\n", "gate.alpha"),
    ("[gate]\ntolerance_pp = -0.1\n", "gate.tolerance_pp"), ("[gate]\npixel_fraction = 1\n", "gate.pixel_fraction"),
    ("[gate]\nbeta = 1\n", "gate.beta"), ("[gate.materials]\nwalnut = 0.1\n", "gate.materials.walnut"),
    ("[gate.materials]\noak = \"big\"\n", "gate.materials.oak"), ("gate = 3\n", "gate"),
])
def test_bad_gate_tables(tmp_path, extra, key):
    text = (extra + GOOD) if extra.startswith("gate =") else GOOD + extra
    with pytest.raises(SuiteError) as exc:
        load_suite(_write(tmp_path, text))
    msg = str(exc.value)
    assert "\n" not in msg and key in msg


@pytest.mark.parametrize("value", ["-1", "2147483648", "1.5", "true"])
def test_bad_gt_seed(tmp_path, value):
    with pytest.raises(SuiteError, match="gt_seed"):
        load_suite(_write(tmp_path, GOOD.replace("spp = 16", f"spp = 16\ngt_seed = {value}")))
