"""Sweeps and tuning: parsing, the Pareto front, the choice, and that a plain run reproduces it."""
import csv
import json
from pathlib import Path

import pytest

from validation.cli import main
from validation.io.errors import InputError
from validation.analysis.pareto import pareto_front, tune
from validation.config.vary import parse_target, parse_vary

ROOT = Path(__file__).resolve().parents[3]
STEEL_056 = ("steel", (0.56, 0.57, 0.58), 0.35, 1.0)


@pytest.fixture
def mini(tmp_path, suite_toml):
    from conftest import OAK
    p = tmp_path / "mini.toml"
    p.write_text(suite_toml("courtyard", name="mini", spp=32, gt_pixels=8, materials=(OAK, STEEL_056), theta=(0, 60),
                            phi=(0, 180), top="ladder = false"))
    return p


def test_parse_vary_and_target():
    assert parse_vary(["specular.samples=4,8", "dp.border=true,false"]) == [
        ("specular.samples", [4, 8]), ("dp.border", [True, False])]
    assert parse_target("p95_rel_error<=0.02") == (("p95_rel_error", 0.02, ()),)
    assert parse_target("p95_rel_error<=0.05 and display_code_diff<=1 where material=*lacquer,theta<=60") == (
        ("p95_rel_error", 0.05, (("material", "=", "*lacquer"), ("theta", "<=", 60.0))),
        ("display_code_diff", 1.0, (("material", "=", "*lacquer"), ("theta", "<=", 60.0))))
    with pytest.raises(InputError, match="frame_ms is a cost of the whole suite"):
        parse_target("frame_ms<=10 where theta<=60")
    for bad in (["specular.samples"], ["specular.samples=a,b"], ["nope.x=1"], ["lut.size=8", "lut.size=16"]):
        with pytest.raises(InputError):
            parse_vary(bad)
    with pytest.raises(InputError, match="METRIC<=VALUE"):
        parse_target("p95 < 2")


def test_pareto_and_tune_choice():
    pts = [{"frame_ms": 10, "p95_rel_error": 0.5}, {"frame_ms": 20, "p95_rel_error": 0.1},
           {"frame_ms": 30, "p95_rel_error": 0.2}, {"frame_ms": 40, "p95_rel_error": 0.05}]
    assert pareto_front(pts) == [0, 1, 3]
    assert tune({"points": pts}, "p95_rel_error", 0.2) is pts[1]
    assert tune({"points": pts}, "p95_rel_error", 0.01) is None


def test_tune_then_run_reproduces_the_claimed_error(mini, tmp_path, capsys):
    out = tmp_path / "tune"
    rc = main(["tune", str(mini), "--vary", "specular.samples=4,64", "--vary", "specular.lod_bias=0,1",
               "--target", "p95_rel_error<=10", "--out", str(out), "--quiet", "--csv"])
    assert rc == 0
    chosen = json.loads(capsys.readouterr().out)
    sweep = json.loads((out / "sweep.json").read_text())
    assert len(sweep["points"]) == 4 and (out / "sweep.html").exists()
    rows = list(csv.DictReader((out / "sweep.csv").open()))  # the same points, one row each
    assert [float(r["p95_rel_error"]) for r in rows] == [p["p95_rel_error"] for p in sweep["points"]]
    assert [(int(r["specular.samples"]), float(r["specular.lod_bias"])) for r in rows] == \
        [(p["settings"]["specular.samples"], p["settings"]["specular.lod_bias"]) for p in sweep["points"]]
    assert chosen["frame_ms"] == min(p["frame_ms"] for p in sweep["points"] if p["p95_rel_error"] <= 10)
    sets = [a for kv in chosen["settings"].items() for a in ("--set", f"{kv[0]}={kv[1]}")]
    assert main(["run", str(mini), "--out", str(tmp_path / "run"), "--quiet", "--csv", *sets]) == 0
    data = json.loads((tmp_path / "run" / "results.json").read_text())
    summary = data["summary"]
    rows = list(csv.DictReader((tmp_path / "run" / "cases.csv").open()))
    assert [(r["material"], float(r["theta_deg"]), float(r["rel_error"])) for r in rows] == \
        [(c["material"], c["theta_deg"], c["error"]["rel"]["luminance"]) for c in data["cases"]]
    for k in ("mean_rel_error", "p95_rel_error", "max_rel_error"):
        assert summary[k] == pytest.approx(chosen[k], rel=1e-4, abs=1e-7)
    assert summary["frame_ms"] > 0


def test_tune_with_unreachable_target_exits_1(mini, tmp_path, capsys):
    rc = main(["tune", str(mini), "--vary", "specular.samples=4", "--target", "max_rel_error<=0.0000001",
               "--out", str(tmp_path / "t"), "--quiet"])
    assert rc == 1
    assert "no setting meets" in capsys.readouterr().err


def test_ldr_knobs_score_the_capture_and_knobs_that_change_nothing_are_refused(mini, tmp_path, capsys):
    """ldr.exposure_ev gave the same p95 for every value (the sweep scored only the HDR model): now each value
    scores the model lit by the map's LDR capture; display.*, ldr.capture and a stage no material needs are
    refused with one line."""
    out = tmp_path / "ev"
    assert main(["sweep", str(mini), "--vary", "ldr.exposure_ev=-4,0", "--out", str(out), "--quiet"]) == 0
    p95 = [p["p95_rel_error"] for p in json.loads((out / "sweep.json").read_text())["points"]]
    assert abs(p95[0] - p95[1]) > 1e-3, p95
    capsys.readouterr()
    for vary, needle in (("display.exposure_ev=-1,1", "display.exposure_ev: changes nothing a sweep scores"),
                         ("ldr.capture=true,false", "ldr.capture: changes nothing a sweep scores")):
        assert main(["sweep", str(mini), "--vary", vary, "--out", str(tmp_path / "x"), "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and "\n" not in err, err
    lambertian = tmp_path / "lam.toml"
    from conftest import PLASTER, _suite_toml
    lambertian.write_text(_suite_toml(materials=(PLASTER,), top="ladder = false"))
    assert main(["sweep", str(lambertian), "--vary", "specular.samples=8,32", "--out", str(tmp_path / "y"),
                 "--quiet"]) == 2
    assert "none has a specular lobe" in capsys.readouterr().err


def test_timing_noise_does_not_split_equal_errors_on_the_front():
    """Two points of the same error whose timings overlap are ties: both stay on the front, each naming the
    other; a point clearly cheaper and no worse dominates; an overlapping one with a lower error too."""
    from validation.analysis.pareto import mark_front, pareto_front
    pts = [{"frame_ms": 10.0, "frame_ms_range": [9.0, 11.5], "p95_rel_error": 0.05},
           {"frame_ms": 11.0, "frame_ms_range": [10.0, 12.0], "p95_rel_error": 0.05},   # a tie with 0
           {"frame_ms": 20.0, "frame_ms_range": [19.0, 21.0], "p95_rel_error": 0.05},   # clearly dearer, no better
           {"frame_ms": 20.5, "frame_ms_range": [19.5, 22.0], "p95_rel_error": 0.01},   # dearer and better: front
           {"frame_ms": 21.0, "frame_ms_range": [20.0, 23.0], "p95_rel_error": 0.02}]   # overlaps 3, worse error
    assert pareto_front(pts) == [0, 1, 3]
    mark_front(pts)
    assert [p["pareto"] for p in pts] == [True, True, False, True, False]
    assert pts[0]["ties"] == [1] and pts[1]["ties"] == [0] and pts[3]["ties"] == []
    # without ranges (older sweep.json files) the value alone decides, as before
    assert pareto_front([{"frame_ms": 1.0, "p95_rel_error": 0.1}, {"frame_ms": 2.0, "p95_rel_error": 0.1}]) == [0]


def test_sweep_json_marks_the_front_and_each_points_timing_spread(mini, tmp_path):
    out = tmp_path / "s"
    assert main(["sweep", str(mini), "--vary", "specular.samples=4,16,64", "--out", str(out), "--quiet"]) == 0
    pts = json.loads((out / "sweep.json").read_text())["points"]
    for p in pts:
        lo, hi = p["frame_ms_range"]
        assert lo <= p["frame_ms"] <= hi and isinstance(p["pareto"], bool) and isinstance(p["ties"], list)
    assert any(p["pareto"] for p in pts)


def test_tune_with_several_conditions_scoped_to_cases(mini, tmp_path, capsys):
    """--target took one pooled metric with <= only: now several, joined by 'and', over the cases a 'where'
    scope names, with a display-referred one (8-bit code difference)."""
    out = tmp_path / "t"
    rc = main(["tune", str(mini), "--vary", "specular.samples=4,64", "--out", str(out), "--quiet",
               "--target", "max_rel_error<=10 and display_code_diff<=255 where material=oak,theta<=30"])
    assert rc == 0
    chosen = json.loads(capsys.readouterr().out)
    sweep = json.loads((out / "sweep.json").read_text())
    idx = [i for i, c in enumerate(sweep["cases"]) if c["material"] == "oak" and c["theta_deg"] <= 30]
    assert [t["cases"] for t in chosen["target"]] == [len(idx), len(idx)] == [2, 2]
    p = next(p for p in sweep["points"] if p["settings"] == chosen["settings"])
    assert chosen["target"][0]["value"] == pytest.approx(max(abs(p["rel_error"][i]) for i in idx))
    assert chosen["target"][1]["value"] == pytest.approx(max(p["code_diff"][i] for i in idx))
    assert p["display_code_diff"] == max(p["code_diff"]) and 0 <= p["display_code_diff"] <= 255
    assert main(["tune", str(mini), "--vary", "specular.samples=4", "--out", str(tmp_path / "u"), "--quiet",
                 "--target", "p95_rel_error<=1 where material=gold"]) == 2
    assert "matches none of the sweep's cases" in capsys.readouterr().err


def test_a_sweep_and_tune_choose_between_the_specular_techniques(mini, tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["sweep", str(mini), "--vary", "specular.method=fis_dp,prefiltered", "--out", str(out), "--quiet"]) == 0
    pts = json.loads((out / "sweep.json").read_text())["points"]
    assert [p["settings"]["specular.method"] for p in pts] == ["fis_dp", "prefiltered"]
    assert pts[0]["rel_error"] != pts[1]["rel_error"]  # another first sum: other values
    assert main(["tune", str(mini), "--vary", "specular.method=fis_dp,prefiltered", "--target", "p95_rel_error<=10",
                 "--out", str(tmp_path / "t"), "--quiet"]) == 0
    assert "specular.method" in capsys.readouterr().out
