"""A GT that disagrees with the exact reference is a result: flagged, warned about, marked in the report, exit 1.

The broken GT is made by a test hook: the light of the GT scene is moved 10 cm down (the real-time model and
the exact reference keep it where the suite has it), as a transform bug of the GT would.
"""
import dataclasses
import json

import pytest

from validation.cli import main
from validation.gt import scene as G

LIGHT = """
[[lights]]
name = "lamp"
type = "point"
position = [0.0, 0.3, 0.35]
intensity = [0.5, 0.5, 0.5]
"""


@pytest.fixture
def suite(tmp_path, suite_toml):
    p = tmp_path / "s.toml"
    p.write_text(suite_toml("interior", name="suspect", spp=256, gt_pixels=16, theta=(60, 85), phi=(0,),
                            top="ladder = false\nphysical = false", env_extra='lights = ["lamp"]', extra=LIGHT))
    return p


@pytest.fixture
def shifted_light(monkeypatch):
    real = G.light_dict

    def shifted(light):
        return real(dataclasses.replace(light, position=(light.position[0], light.position[1],
                                                         light.position[2] - 0.1)))
    monkeypatch.setattr(G, "light_dict", shifted)


def test_a_broken_gt_is_flagged_warned_about_and_exits_1(tmp_path, suite, shifted_light, capsys):
    out = tmp_path / "run"
    assert main(["run", str(suite), "--out", str(out), "--no-gt-cache", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "2 cases are GT-suspect" in err and "oak / interior theta=60 phi=0" in err
    assert "oak / interior theta=85 phi=0" in err and "--allow-suspect-gt" in err
    data = json.loads((out / "results.json").read_text())
    assert all(c["gt_suspect"] for c in data["cases"])
    assert all(abs(c["exact"]["z"]) > 3 and abs(c["exact"]["confirm"]["z"]) > 3 for c in data["cases"])
    assert data["gt_check"]["suspect"] == ["oak / interior theta=60 phi=0", "oak / interior theta=85 phi=0"]
    html = (out / "report.html").read_text()
    assert "2 GT-suspect cases</b>" in html and "GT-suspect @φ=0°" in html
    assert "repeating-linear-gradient" in html  # the cells are hatched grey, not coloured as shader error


def test_allow_suspect_gt_exits_0_and_still_flags(tmp_path, suite, shifted_light, capsys):
    out = tmp_path / "run"
    assert main(["run", str(suite), "--out", str(out), "--no-gt-cache", "--quiet", "--allow-suspect-gt"]) == 0
    assert "GT-suspect" in capsys.readouterr().err
    assert all(c["gt_suspect"] for c in json.loads((out / "results.json").read_text())["cases"])


def test_the_true_gt_is_not_suspect(tmp_path, suite, capsys):
    out = tmp_path / "run"
    assert main(["run", str(suite), "--out", str(out), "--no-gt-cache", "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert not any(c["gt_suspect"] for c in data["cases"]) and data["gt_check"]["suspect"] == []
    assert data["gt_check"]["cases"] == 2 and data["gt_check"]["max_abs_z"] < 4
    assert all(c["footprint"]["ok"] for c in data["cases"])
    assert "GT-suspect" not in capsys.readouterr().err


def test_footprint_check_says_when_a_light_varies_across_it(monkeypatch, tmp_path, suite, capsys):
    """A footprint large enough for the lamp to vary across it by more than a tenth of the GT noise is said so."""
    from validation.cases import angle
    monkeypatch.setattr(angle, "PATCH_HALF_SIZE", 0.05)
    out = tmp_path / "run"
    main(["run", str(suite), "--out", str(out), "--no-gt-cache", "--quiet", "--allow-suspect-gt"])
    data = json.loads((out / "results.json").read_text())
    assert not any(c["footprint"]["ok"] for c in data["cases"])
    assert len(data["gt_check"]["footprint_exceeded"]) == 2
    assert "a light's radiance varies across the GT's footprint" in capsys.readouterr().err
