"""``decorval compare`` and ``decorval baseline accept`` end to end: the gate passes a rerun, catches each of
ten injected bugs of the real-time model, writes JUnit XML a CI reads, and refuses bad baselines in one line."""
import copy
import json
import shutil
from pathlib import Path

import pytest

from injected import INJECTIONS
from validation.cli import main
from validation.records.compare import compare_error

ROOT = Path(__file__).resolve().parents[3]

GATE_SUITE = """name = "gate"
spp = 64
gt_pixels = 8
ladder = false
cross_check = false
physical = false

[settings]
dp.resolution = 64
lut.size = 32
lut.samples = 256

[[envmaps]]
name = "interior"
file = "{root}/scenes/envmaps/interior.exr"
lights = ["flashlight"]

[[lights]]
name = "flashlight"
type = "spot"
position = [0.4, -0.3, 0.6]
target = [0.0, 0.0, 0.0]
intensity = [6.0, 5.5, 4.5]
cutoff_angle = 25.0

[[materials]]
name = "oak"
base_color = [0.45, 0.30, 0.18]
roughness = 0.45
metallic = 0.0

[[materials]]
name = "steel"
base_color = [0.688, 0.649, 0.687]
roughness = 0.35
metallic = 1.0

[images]
decors = ["wood_knot"]
envmaps = ["interior"]
views = ["top_light_down"]
width = 16
spp = 16

[sweep]
theta_deg = [0, 60, 85]
phi_deg = [0, 90]
"""


@pytest.fixture(scope="module")
def gate_runs(tmp_path_factory):
    """The suite, its GT cache, a finished run and that run accepted as the baseline."""
    root = tmp_path_factory.mktemp("gate")
    suite = root / "gate.toml"
    suite.write_text(GATE_SUITE.format(root=ROOT))
    cache = root / "gtcache"
    run = root / "base_run"
    assert main(["run", str(suite), "--out", str(run), "--quiet", "--gt-cache", str(cache)]) == 0
    assert main(["baseline", "accept", str(run), "--root", str(root / "baselines")]) == 0
    return {"suite": suite, "cache": cache, "run": run, "baseline": root / "baselines" / "gate", "root": root}


def _run(g, out, *extra):
    return main(["run", str(g["suite"]), "--out", str(out), "--quiet", "--gt-cache", str(g["cache"]),
                 "--baseline", str(g["baseline"]), *extra])


def test_the_baseline_holds_what_the_gate_reads(gate_runs):
    b = gate_runs["baseline"]
    names = sorted(p.name for p in (b / "images").iterdir())
    assert names == sorted(f"wood_knot__interior__top_light_down_{k}.exr" for k in ("gt", "rt", "gt_stderr"))
    meta = json.loads((b / "baseline.json").read_text())
    assert meta["suite"] == "gate" and meta["schema_version"] == 5
    import gzip
    kept = json.loads(gzip.decompress((b / "results.json.gz").read_bytes()))
    assert kept == json.loads((gate_runs["run"] / "results.json").read_text())


def test_a_rerun_passes_and_its_junit_is_read_by_junitparser(gate_runs, tmp_path, capsys):
    from junitparser import JUnitXml
    out = tmp_path / "rerun"
    assert _run(gate_runs, out, "--junit", str(tmp_path / "gate.xml"), "--json", str(tmp_path / "gate.json")) == 0
    err = capsys.readouterr().err
    assert "0 regressed, 0 missing" in err and "13 unchanged" in err
    rec = json.loads((tmp_path / "gate.json").read_text())
    assert compare_error(rec) is None
    assert rec["passed"] and rec["tests"] == 13 and all(r["test"]["same_gt"] for r in rec["rows"] if r["kind"] == "case")
    xml = JUnitXml.fromfile(str(tmp_path / "gate.xml"))
    suites = list(xml) if hasattr(xml, "__iter__") else [xml]
    cases = [c for s in suites for c in s]
    assert len(cases) == 13 and all(c.is_passed for c in cases)
    # the diff page, linked from the run's report
    page = (out / "compare.html").read_text()
    assert "What the gate can see" in page and "θ=85°" in page  # the minimum detectable change per material, theta
    assert "compare.html" in (out / "report.html").read_text()


def test_independent_gt_renders_pass(gate_runs, tmp_path):
    out = tmp_path / "seed7"
    assert _run(gate_runs, out, "--gt-seed", "7", "--json", str(tmp_path / "g.json")) == 0
    rec = json.loads((tmp_path / "g.json").read_text())
    cases = [r for r in rec["rows"] if r["kind"] == "case"]
    assert not any(r["test"]["same_gt"] for r in cases)
    assert rec["counts"]["unchanged"] + rec["counts"]["gt_changed"] == 13 and rec["counts"]["gt_changed"] == 0
    assert any(n["key"] == "gt_seed" for n in rec["notes"])


@pytest.mark.parametrize("name", sorted(INJECTIONS))
def test_an_injected_bug_is_caught(gate_runs, tmp_path, monkeypatch, name, capsys):
    INJECTIONS[name](monkeypatch)
    out = tmp_path / name
    assert _run(gate_runs, out, "--junit", str(tmp_path / "gate.xml"), "--json", str(tmp_path / "g.json")) == 1
    rec = json.loads((tmp_path / "g.json").read_text())
    assert compare_error(rec) is None
    assert rec["counts"]["regressed"] >= 1 and rec["counts"]["missing"] == 0
    from junitparser import JUnitXml
    xml = JUnitXml.fromfile(str(tmp_path / "gate.xml"))
    failures = [c for s in xml for c in s if not c.is_passed and not c.is_skipped]
    assert len(failures) == rec["counts"]["regressed"]
    assert "regressed: " in capsys.readouterr().err


def test_a_missing_case_fails(gate_runs, tmp_path):
    cur = tmp_path / "cur"
    shutil.copytree(gate_runs["run"], cur)
    data = json.loads((cur / "results.json").read_text())
    data["cases"] = data["cases"][1:]
    (cur / "results.json").write_text(json.dumps(data))
    assert main(["compare", str(gate_runs["baseline"]), str(cur)]) == 1


def _one_line(capsys):
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_bad_baselines_exit_2_with_one_line(gate_runs, tmp_path, capsys):
    run = gate_runs["run"]
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema_version": 4, "cases": [')
    assert main(["compare", str(bad), str(run)]) == 2
    assert "not valid JSON" in _one_line(capsys)
    foreign = json.loads((run / "results.json").read_text())
    foreign["suite"]["name"] = "other"
    p = tmp_path / "foreign.json"
    p.write_text(json.dumps(foreign))
    assert main(["compare", str(p), str(run)]) == 2
    assert "a baseline of suite 'other'" in _one_line(capsys)
    future = copy.deepcopy(foreign)
    future["schema_version"] = 9
    p.write_text(json.dumps(future))
    assert main(["compare", str(p), str(run)]) == 2
    assert "schema_version 9" in _one_line(capsys)
    gz = tmp_path / "bad.json.gz"
    gz.write_bytes(b"\x1f\x8b not really")
    assert main(["compare", str(gz), str(run)]) == 2
    assert "not valid gzipped JSON" in _one_line(capsys)
    assert main(["compare", str(tmp_path / "nowhere"), str(run)]) == 2
    assert "no such results file" in _one_line(capsys)
    assert main(["run", str(gate_runs["suite"]), "--out", str(tmp_path / "x"), "--baseline", str(bad)]) == 2
    assert "not valid JSON" in _one_line(capsys) and not (tmp_path / "x" / "results.json").exists()


def test_an_older_baseline_is_read(gate_runs, tmp_path, capsys):
    """A version 3 baseline (no suite hash, no gt_seed) is compared, and the note says what it lacks."""
    v3 = json.loads((gate_runs["run"] / "results.json").read_text())
    for k in ("sha256", "gt_seed"):
        del v3["suite"][k]
    v3["schema_version"] = 3
    b = tmp_path / "v3"
    shutil.copytree(gate_runs["baseline"], b)
    (b / "results.json.gz").unlink()
    (b / "results.json").write_text(json.dumps(v3))
    assert main(["compare", str(b), str(gate_runs["run"]), "--html", str(tmp_path / "c.html")]) == 0
    err = capsys.readouterr().err
    assert "schema_version: 3 -> 5" in err and "suite file sha256" in err


def test_hostile_results_and_outputs_exit_2_with_one_line(gate_runs, tmp_path, capsys):
    run = gate_runs["run"]
    text = (run / "results.json").read_text()
    data = json.loads(text)
    nan = tmp_path / "nan.json"
    nan.write_text(text.replace(str(data["cases"][0]["gt"]["luminance"]), "NaN", 1))
    assert main(["compare", str(gate_runs["baseline"]), str(nan)]) == 2
    assert "NaN is not a JSON number" in _one_line(capsys)
    dup = copy.deepcopy(data)
    dup["cases"].insert(0, dup["cases"][1])
    p = tmp_path / "dup" / "results.json"
    p.parent.mkdir()
    p.write_text(json.dumps(dup))
    assert main(["compare", str(gate_runs["baseline"]), str(p)]) == 2
    assert "appears more than once" in _one_line(capsys)
    cur = tmp_path / "cur"
    shutil.copytree(run, cur)
    assert main(["compare", str(gate_runs["baseline"]), str(cur), "--html", str(cur / "results.json")]) == 2
    assert "may not be one of its inputs" in _one_line(capsys)
    (tmp_path / "adir").mkdir()
    assert main(["compare", str(gate_runs["baseline"]), str(cur), "--junit", str(tmp_path / "adir")]) == 2
    assert "cannot write it" in _one_line(capsys)
    assert main(["compare", str(gate_runs["baseline"]), str(cur), "--tolerance", "inf"]) == 2
    assert "argument --tolerance: 'inf': expected a number in [0, 100]" in _one_line(capsys)


def test_control_characters_in_names_keep_the_junit_well_formed(gate_runs, tmp_path):
    import xml.etree.ElementTree as ET
    cur = tmp_path / "cur"
    shutil.copytree(gate_runs["run"], cur)
    data = json.loads((cur / "results.json").read_text())
    data["cases"][0]["material"] = "oak\x01\x1b<&>\"]]>\ud800"
    (cur / "results.json").write_text(json.dumps(data))
    (cur / "report.html").unlink()  # the gate's own outputs only
    assert main(["compare", str(gate_runs["baseline"]), str(cur), "--junit", str(tmp_path / "g.xml")]) == 1  # missing
    ET.parse(tmp_path / "g.xml")
