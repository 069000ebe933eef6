"""``--only``: a part of a suite as a product of its filtered axes; conditions none meets are one line."""
import json
import re
from pathlib import Path

import pytest

from validation.cli import main
from validation.config import load_suite
from validation.config.only import filter_suite, parse_only
from validation.io.errors import InputError

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def quick():
    return load_suite(ROOT / "scenes/suites/quick.toml")


def test_a_part_of_the_quick_suite(quick):
    s = filter_suite(quick, parse_only(["material=oak*|walnut*,theta<=60", "envmap=interior*"]))
    assert [m.name for m in s.materials] == ["oak_matte_lacquer", "oak_satin_lacquer", "walnut_highgloss_lacquer"]
    assert [e.name for e in s.envmaps] == ["interior", "interior_flashlight"]
    assert s.theta_deg == (0.0, 30.0, 60.0) and s.phi_deg == quick.phi_deg
    assert len(s.cases()) == 3 * 2 * 3 * 4 and s.images is None  # a material condition leaves the images out
    assert filter_suite(quick, ()) is quick


def test_envmap_decor_and_view_filter_the_images(quick):
    s = filter_suite(quick, parse_only(["envmap=interior,view=grazing_*,decor=wood_knot"]))
    assert len(s.cases()) == 5 * 1 * 5 * 4
    assert [getattr(d, "name", d) for d in s.images.decors] == ["wood_knot"]
    assert s.images.views == ("grazing_80", "grazing_85")
    assert filter_suite(quick, parse_only(["envmap=courtyard"])).images is None  # its images are of interior


@pytest.mark.parametrize("only,needle", [
    (["material=gold*"], "material=gold*: matches none of the suite's materials (oak_matte_lacquer"),
    (["theta>85"], "theta>85: matches none"),
    (["colour=red"], "expected KEY=PATTERN"),
    (["theta<=sixty"], "theta needs a number"),
    (["material<=oak"], "material takes = and a name pattern"),
    (["view=nope"], "view=nope: matches none of the suite's views"),
])
def test_bad_filters_are_one_line(quick, only, needle):
    with pytest.raises(InputError, match=re.escape(needle)):
        filter_suite(quick, parse_only(only))


def test_run_only_runs_the_part(tmp_path, suite_toml, capsys):
    from conftest import OAK, STEEL
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(materials=(OAK, STEEL), theta=(0, 30, 60), top="ladder = false"))
    assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet", "--only", "material=steel,theta>=30"]) == 0
    got = json.loads((tmp_path / "o" / "results.json").read_text())["cases"]
    assert [(c["material"], c["theta_deg"]) for c in got] == [("steel", 30.0), ("steel", 60.0)]
    assert main(["run", str(suite), "--out", str(tmp_path / "p"), "--only", "material=gold"]) == 2
    assert "--only material=gold: matches none" in capsys.readouterr().err
