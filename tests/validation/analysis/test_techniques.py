"""The techniques side by side: the common budget, the best point within it, the winner and ties."""
import json

import pytest

from validation.analysis.techniques import TECHNIQUE_LADDERS, compare, technique_combos
from validation.records.results import schema_error


def _case(material, theta, y=1.0, se=0.001):
    return {"material": material, "theta_deg": theta, "gt": {"luminance": y, "stderr_luminance": se}}


def _point(method, n, frame_ms, rel, pre=None):
    key = TECHNIQUE_LADDERS[method][0]
    return {"settings": {"specular.method": method, key: n}, "frame_ms": frame_ms,
            "precompute_ms": frame_ms / 2 if pre is None else pre, "shade_ms_per_mpx": frame_ms / 2, "rel_error": rel}


def test_combos_cover_both_ladders():
    combos = technique_combos()
    assert {c["specular.method"] for c in combos} == set(TECHNIQUE_LADDERS)
    assert len(combos) == sum(len(v) for _, v in TECHNIQUE_LADDERS.values())


def test_the_budget_is_the_cheaper_ladders_top_and_points_over_it_are_not_chosen():
    cases = [_case("lacquer", 0.0), _case("lacquer", 0.0), _case("steel", 80.0), _case("steel", 80.0)]
    pts = [_point("fis_dp", 8, 10.0, [0.10, 0.10, 0.30, 0.30]), _point("fis_dp", 32, 40.0, [0.02, 0.02, 0.20, 0.20]),
           _point("prefiltered", 16, 20.0, [0.05, 0.05, 0.05, 0.05]),
           # cheaper top of the two ladders: 30 ms; the fis_dp point at 40 ms is over it
           _point("prefiltered", 64, 30.0, [0.04, 0.04, 0.01, 0.01])]
    rows = {(r["material"], r["theta_deg"]): r for r in compare(pts, cases)}
    lac, st = rows["lacquer", 0.0], rows["steel", 80.0]
    assert lac["budget_ms"] == 30.0
    assert lac["fis_dp"]["settings"]["specular.samples"] == 8 and lac["fis_dp"]["p95_rel_error"] == pytest.approx(0.10)
    assert lac["prefiltered"]["settings"]["specular.prefilter_samples"] == 64
    assert lac["winner"] == "prefiltered" and st["winner"] == "prefiltered"
    # without the budget the fis_dp point at 40 ms would win the lacquer row
    pts[3]["frame_ms"] = 50.0
    rows = {(r["material"], r["theta_deg"]): r for r in compare(pts, cases)}
    assert rows["lacquer", 0.0]["budget_ms"] == 40.0 and rows["lacquer", 0.0]["winner"] == "fis_dp"


def test_a_difference_within_the_gt_noise_is_a_tie():
    cases = [_case("m", 30.0, se=0.01)] * 3
    pts = [_point("fis_dp", 8, 10.0, [0.030, -0.03, 0.03]), _point("prefiltered", 16, 10.0, [0.045, 0.04, -0.045])]
    assert compare(pts, cases)[0]["winner"] == "tie"          # 1.5 % apart, GT noise 1 %: 2 sigma is 2 %
    pts[1]["rel_error"] = [0.08, 0.08, 0.08]
    assert compare(pts, cases)[0]["winner"] == "fis_dp"


def test_a_run_with_techniques_compares_them_on_its_gt(tmp_path, suite_toml):
    from conftest import OAK
    from validation.cli import main
    from validation.report.run_report import build_report
    p = tmp_path / "t.toml"
    p.write_text(suite_toml("courtyard", name="tech", spp=32, gt_pixels=8, materials=(OAK,), theta=(0, 75), phi=(0,),
                            top="ladder = false\ntechniques = true"))
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert schema_error(data) is None
    t = data["techniques"]
    assert len(t["points"]) == len(technique_combos()) and len(t["rows"]) == 2
    assert all(r["winner"] in ("fis_dp", "prefiltered", "tie") for r in t["rows"])
    html = build_report(data, tmp_path / "report.html").read_text()
    assert "Specular techniques at equal cost" in html and "winner" in html
