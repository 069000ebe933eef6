"""The records of a run: typed records that round-trip, the JSON Schema of results.json, and reading results.

A run of the behaviour suite (``tests/fixtures/behaviour_suite.toml``: ladder with the LDR capture,
physical counterparts, a spot light, image cases, the Pareto sweep) must validate against
``validation/records/results.schema.json``; every case, env-map and image record must come back
unchanged through ``from_json``/``to_json``; :func:`validation.records.results.read_results` must
refuse a misspelt or wrong-typed key with one line naming the file and the JSON path, read version-1
and version-2 files and refuse any other version.
"""
import copy
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from validation.io.errors import InputError
from validation.records.angle import (CaseRecord, EnvmapRecord, ExactRecord, GTRecord, LadderStep,
                                      MaterialParams, RTRecord)
from validation.records.image import ImageRecord
from validation.records.results import ADDED_IN, SCHEMA_VERSION, read_results, results_schema, schema_error
from validation.records.vocabulary import LADDER_STEPS, ladder_steps_of

ROOT = Path(__file__).resolve().parents[3]


def _run(suite: Path, out: Path, *extra) -> dict:
    subprocess.run([sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet", *extra],
                   check=True, cwd=ROOT)
    return json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("records") / "run"
    _run(ROOT / "tests" / "fixtures" / "behaviour_suite.toml", out, "--no-gt-cache")
    return out


@pytest.fixture
def results(run_dir):
    """A fresh copy of the behaviour run's results, to edit."""
    return json.loads((run_dir / "results.json").read_text())


def _refused(tmp_path, data) -> str:
    """The one-line message with which read_results refuses ``data`` written to a file."""
    p = tmp_path / "results.json"
    p.write_text(json.dumps(data))
    with pytest.raises(InputError) as exc:
        read_results(p)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(f"{p}: ")
    return msg


def test_a_run_validates_against_the_schema(run_dir, results):
    assert results["schema_version"] == SCHEMA_VERSION == 5
    assert schema_error(results) is None
    assert read_results(run_dir / "results.json") == results
    # what the behaviour suite is there for is all in it
    c = results["cases"][0]
    assert {"physical", "ladder"} <= set(c) and "ldr_capture" in results["envmaps"][0]
    assert {"images", "images_noise", "summary", "gt_noise", "pareto"} <= set(results)


def test_the_committed_schema_file_is_the_current_versions(results):
    """A tool outside decorval validates against ``results.schema.json`` as committed, not through
    :func:`results_schema`: the file itself must describe (and accept) the version the code writes."""
    import jsonschema
    text = (ROOT / "validation" / "records" / "results.schema.json").read_text()
    committed = json.loads(text)
    assert committed == results_schema(SCHEMA_VERSION)
    assert f"schema version {SCHEMA_VERSION}" in committed["title"]
    jsonschema.Draft202012Validator(committed).validate(results)


def test_an_interrupted_run_validates(results):
    for k in ("summary", "gt_noise", "pareto", "images", "images_noise"):
        del results[k]
    results["finished"] = None
    results["cases"] = results["cases"][:2]
    results["resumed"] = {"cases": 2, "images": 0}
    assert schema_error(results) is None


def test_every_record_round_trips(run_dir, results):
    journal = [json.loads(line) for line in (run_dir / "cases.jsonl").read_text().splitlines()]
    assert journal == results["cases"]
    for cls, records in ((CaseRecord, results["cases"]), (EnvmapRecord, results["envmaps"]),
                         (ImageRecord, results["images"])):
        assert records
        for d in records:
            r = cls.from_json(d)
            assert r.to_json() == d and cls.from_json(r.to_json()) == r
            assert list(r.to_json()) == list(d)  # the same keys in the same order
    steps = [LadderStep.from_json(s) for c in results["cases"] for s in c["ladder"]]
    assert {s.step for s in steps} == set(ladder_steps_of("fis_dp"))


def test_to_json_hands_out_copies(results):
    r = CaseRecord.from_json(results["cases"][0])
    d = r.to_json()
    d["rt"]["settings"]["sh"]["order"] = 99
    d["error"]["rel"]["luminance"] = 99.0
    d["ladder"][0]["rgb"][0] = 99.0
    assert r.to_json() == results["cases"][0]


def test_the_schema_describes_the_typed_records():
    """Each typed record's fields are its $def's properties, and the schema knows the ladder's steps."""
    defs = results_schema()["$defs"]
    for cls, name in ((CaseRecord, "case"), (GTRecord, "gt"), (RTRecord, "rt"), (LadderStep, "ladder_step"),
                      (ExactRecord, "exact"), (MaterialParams, "material_params"), (EnvmapRecord, "envmap"),
                      (ImageRecord, "image")):
        fields = {f.name for f in dataclasses.fields(cls)}
        assert set(defs[name]["properties"]) == fields, name
        assert defs[name]["additionalProperties"] is False, name
        required = {f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING}
        assert required <= set(defs[name]["required"]), name
    assert defs["ladder_step_name"]["enum"] == list(LADDER_STEPS)


def test_an_unknown_ladder_step_is_refused():
    with pytest.raises(ValueError, match="allowed: gt, exact"):
        LadderStep("split_summ", (1.0, 1.0, 1.0), 0.0)


def test_a_misspelt_key_is_refused_with_its_path(tmp_path, results):
    results["cases"][1]["gt"]["lumnance"] = results["cases"][1]["gt"].pop("luminance")
    msg = _refused(tmp_path, results)
    assert "$.cases[1].gt: " in msg and "'lumnance' was unexpected" in msg
    results = json.loads(json.dumps(results))
    results["cases"][1]["gt"]["luminance"] = results["cases"][1]["gt"].pop("lumnance")
    results["sumary"] = results.pop("summary")
    assert "'sumary' was unexpected" in _refused(tmp_path, results)


def test_a_misspelt_ladder_step_is_refused(tmp_path, results):
    results["cases"][0]["ladder"][3]["step"] = "dp_filterd"
    assert "$.cases[0].ladder[3].step: 'dp_filterd' is not one of" in _refused(tmp_path, results)


@pytest.mark.parametrize("where, value, path", [
    (("images", 0, "width"), "16", "$.images[0].width"),
    (("cases", 2, "rt", "rgb"), [1.0, 2.0], "$.cases[2].rt.rgb"),
    (("cases", 0, "error", "z"), "large", "$.cases[0].error.z"),
    (("envmaps", 0, "thumbnail_png"), None, "$.envmaps[0].thumbnail_png"),
])
def test_a_wrong_typed_value_is_refused_with_its_path(tmp_path, results, where, value, path):
    d = results
    for k in where[:-1]:
        d = d[k]
    d[where[-1]] = value
    msg = _refused(tmp_path, results)
    assert f": {path}: " in msg and f"schema version {SCHEMA_VERSION}" in msg


def test_the_whole_table_is_not_printed(tmp_path, results):
    results["envmaps"] = results["envmaps"][0]  # with its thumbnail: tens of kB
    msg = _refused(tmp_path, results)
    assert "$.envmaps: " in msg and "is not of type 'array'" in msg and len(msg) < 400


def _as_version_2(data: dict) -> dict:
    """``data`` as schema version 2 wrote it: without the keys version 3 added, the exact reference's Monte
    Carlo data in the ladder's exact step."""
    v2 = copy.deepcopy(data)
    v2["schema_version"] = 2
    del v2["gt_check"], v2["suite"]["cross_check"], v2["gt_settings"]["footprint_m"], v2["gt_settings"]["camera"]
    for c in v2["cases"]:
        ex = c.pop("exact")
        del c["gt_suspect"], ex["rgb"], ex["specular"]
        c.pop("footprint", None)
        next(s for s in c["ladder"] if s["step"] == "exact").update(ex)
    return v2


def _as_version_1(data: dict) -> dict:
    """``data`` as schema version 1 wrote it: without the keys versions 2 and 3 added."""
    v1 = _as_version_2(data)
    v1["schema_version"] = 1
    for env in v1["envmaps"]:
        del env["thumbnail_png"]
    for im in v1["images"]:
        for k in ADDED_IN[2]["image_files"]:
            del im["files"][k]
    for c in v1["cases"]:
        del c.get("physical", {})["fresnel_grazing"]
    return v1


def test_a_version_1_file_is_read(tmp_path, results):
    v1 = _as_version_1(results)
    p = tmp_path / "v1.json"
    p.write_text(json.dumps(v1))
    assert read_results(p) == v1
    for c in v1["cases"]:
        assert CaseRecord.from_json(c).to_json() == {**c, "gt_suspect": False,
                                                     "material_params": {**c["material_params"], "specular": True}}
    for env in v1["envmaps"]:
        assert EnvmapRecord.from_json(env).to_json() == env
    # ... as version 1: the keys it lacks are required of version 2, a misspelt key is refused in both
    v1["schema_version"] = 2
    assert "$.envmaps[0]: 'thumbnail_png' is a required property" in _refused(tmp_path, v1)
    v1["schema_version"] = 1
    v1["cases"][0]["theta"] = v1["cases"][0].pop("theta_deg")
    assert "$.cases[0]" in _refused(tmp_path, v1)


@pytest.mark.parametrize("version", [7, 0, "2", None, True])
def test_other_versions_are_refused(tmp_path, results, version):
    results["schema_version"] = version
    msg = _refused(tmp_path, results)
    assert f"schema_version {version!r}" in msg and "1, 2, 3, 4 or 5" in msg


def test_not_results_at_all(tmp_path):
    for text, words in (("[1, 2]", "not a results file"), ("{", "not valid JSON"),
                        ('{"schema_version": 2, "kind": "sweep"}', "a sweep")):
        p = tmp_path / "x.json"
        p.write_text(text)
        with pytest.raises(InputError, match=words):
            read_results(p)


def test_report_of_an_invalid_file_exits_2_with_one_line(tmp_path, results, capsys):
    from validation.cli import main
    results["cases"][0]["rt"]["rgb"] = "bright"
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(results))
    assert main(["report", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(p) in err and "$.cases[0].rt.rgb" in err


@pytest.mark.nightly
def test_the_quick_suite_validates(tmp_path):
    """The shipped quick suite (several env maps, stability checks, ...; minutes) writes valid results."""
    data = _run(ROOT / "scenes" / "suites" / "quick.toml", tmp_path / "quick")
    assert schema_error(data) is None
    assert data["stability"] and len(data["envmaps"]) > 1
    for c in data["cases"]:
        assert CaseRecord.from_json(c).to_json() == c


def test_a_run_that_produced_nan_is_refused_as_such(tmp_path, results):
    """NaN and infinity are written as null (strict JSON) and listed under ``non_finite``: the one line says
    that the run produced them, not merely that a number is missing."""
    results["cases"][0]["gt"]["luminance"] = None
    results["non_finite"] = ["cases[0].gt.luminance"]
    msg = _refused(tmp_path, results)
    assert "produced 1 NaN or infinite values (first: cases[0].gt.luminance" in msg
    assert "$.cases[0].gt.luminance: None is not of type 'number'" in msg


def test_a_version_2_file_is_read():
    """``tests/fixtures/results_v2.json``, written before version 3 (the exact step's Monte Carlo data in the
    ladder, no ``gt_suspect``), is read as it is and its records round-trip; as version 3 it is refused."""
    p = ROOT / "tests" / "fixtures" / "results_v2.json"
    v2 = read_results(p)
    assert v2["schema_version"] == 2 and "gt_check" not in v2
    for c in v2["cases"]:
        assert CaseRecord.from_json(c).to_json() == {**c, "gt_suspect": False,
                                                     "material_params": {**c["material_params"], "specular": True}}
    from validation.analysis.gt_check import exact_check
    assert all(exact_check(c)["z"] is not None for c in v2["cases"])
    v2["schema_version"] = 3
    assert schema_error(v2) is not None


def test_mc_data_belong_to_the_exact_record(results):
    """Since version 3 the exact reference is the case's ``exact`` record; a ladder step holding Monte Carlo
    data, or a case without ``gt_suspect``, is refused."""
    c = results["cases"][0]
    assert "exact" in c and c["gt_suspect"] is False and "stderr" not in c["ladder"][1]
    bad = copy.deepcopy(results)
    bad["cases"][0]["ladder"][1].update(stderr=[0.0, 0.0, 0.0], pairs=1, z=0.0)
    assert schema_error(bad) is not None
    bad = copy.deepcopy(results)
    del bad["cases"][0]["gt_suspect"]
    assert "'gt_suspect' is a required property" in schema_error(bad)


def test_a_version_3_file_is_read(tmp_path, results):
    """Version 4 added the suite's ``sha256`` and ``gt_seed`` (and the optional ``gate``): a file without them
    reads as version 3 and is refused as version 4."""
    v3 = copy.deepcopy(results)
    for k in ("sha256", "gt_seed"):
        del v3["suite"][k]
    v3["schema_version"] = 3
    assert schema_error(v3, 3) is None
    p = tmp_path / "v3.json"
    p.write_text(json.dumps(v3))
    assert read_results(p)["suite"] == v3["suite"]
    v3["schema_version"] = 4
    assert "'sha256' is a required property" in _refused(tmp_path, v3)


def test_a_version_4_file_is_read(tmp_path, results):
    """Version 5 added the stages each case ran and each env map's precomputation built, the materials'
    ``specular`` and the kernel counts' ``unaligned``: a file without them reads as version 4 and is refused
    as version 5."""
    v4 = copy.deepcopy(results)
    for c in v4["cases"]:
        del c["stages"]
        del c["material_params"]["specular"]
    for e in v4["envmaps"]:
        del e["stages"]
    for v in v4.get("kernels", {}).values():
        del v["unaligned"]
    v4["schema_version"] = 4
    assert schema_error(v4, 4) is None
    p = tmp_path / "v4.json"
    p.write_text(json.dumps(v4))
    assert read_results(p)["cases"][0]["material"] == results["cases"][0]["material"]
    v4["schema_version"] = 5
    assert "is a required property" in _refused(tmp_path, v4)


def test_the_stages_each_case_ran(results):
    """Every case lists the model's stages it ran and its GT's BSDF; each env map the stages it precomputed."""
    for c in results["cases"]:
        st = c["stages"]
        assert st["gt_bsdf"] == ("decor_ggx" if c["material_params"]["specular"] else "diffuse")
        assert ("sh" in st["model"]) == (c["material_params"]["metallic"] < 1.0)
        assert ("dual_paraboloid" in st["model"]) == c["material_params"]["specular"]
    for e in results["envmaps"]:
        assert set(e["stages"]) <= {"sh", "dual_paraboloid", "lut"}
