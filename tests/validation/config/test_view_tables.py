"""``[[views]]``: an image view by its eye position and, optionally, a light; the named views stay presets."""
import json

import pytest

from validation.cli import main
from validation.config import load_suite

VIEWS = '''[[lights]]
name = "torch"
type = "spot"
position = [0.3, -0.2, 0.4]
target = [0.0, 0.0, 0.0]
intensity = [3.0, 3.0, 3.0]
cutoff_angle = 25.0

[[views]]
name = "seated_left"
eye = [-0.4, -0.5, 0.45]
light = "torch"

[[views]]
name = "low"
eye = [0.0, -0.69, 0.05]
'''
IMAGES = ('[images]\ndecors = ["tile_grout"]\nenvmaps = ["studio"]\nviews = ["seated_left", "low", "grazing_80"]\n'
          "width = 16\nspp = 8\n")


def test_views_by_eye_and_light_run_beside_the_presets(tmp_path, suite_toml):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(top="ladder = false", extra=VIEWS + IMAGES))
    s = load_suite(suite)
    assert [v.name for v in s.images.custom_views] == ["seated_left", "low"]
    assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    images = {i["view"]: i for i in json.loads((tmp_path / "o" / "results.json").read_text())["images"]}
    assert set(images) == {"seated_left", "low", "grazing_80"}
    assert images["seated_left"]["eye"] == [-0.4, -0.5, 0.45] and images["seated_left"]["light"]["cutoff_angle"] == 25.0
    assert images["low"]["light"] is None and images["low"]["eye"][2] == 0.05


@pytest.mark.parametrize("views,needle", [
    ('[[views]]\nname = "grazing_80"\neye = [0, -0.5, 0.5]\n', "name = 'grazing_80': a view of that name exists"),
    ('[[views]]\nname = "v"\neye = [0, -0.5, -0.1]\n', "the eye looks at the table from above it"),
    ('[[views]]\nname = "v"\neye = [0, -0.5, 0.5]\nlight = "sun"\n', "light = 'sun': the name of one of [[lights]]"),
    ('[[views]]\nname = "v"\n', "eye: required key missing"),
    ('[[lights]]\nname = "bulb"\ntype = "point"\nposition = [0, 0, 1]\nintensity = [1, 1, 1]\n'
     '[[views]]\nname = "v"\neye = [0, -0.5, 0.5]\nlight = "bulb"\n', "a view's light is a spot light"),
])
def test_bad_views_are_one_line(tmp_path, suite_toml, capsys, views, needle):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(extra=views))
    assert main(["run", str(suite), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err, err
