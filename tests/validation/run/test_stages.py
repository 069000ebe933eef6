"""Each case runs only the stages its scene needs, and says so: a Lambertian suite builds no dual paraboloid
and no LUT, a metals-only suite computes no SH (the stage lists, the functions never called, the kernels)."""
import json

import pytest

from realtime_model import dp_resampling as _dpr
from realtime_model import pipeline as _pipe
from realtime_model import sh_irradiance as _sh
from validation.cli import main


def _never(name):
    def fail(*a, **k):
        raise AssertionError(f"{name} was called")
    return fail


def _run(tmp_path, suite_toml, name, materials, monkeypatch, forbid=()):
    suite = tmp_path / f"{name}.toml"
    suite.write_text(suite_toml("interior", name=name, materials=materials, theta=(0, 60),
                                top="physical = false"))
    with monkeypatch.context() as m:
        for mod, attr in forbid:
            m.setattr(mod, attr, _never(attr))
        assert main(["run", str(suite), "--out", str(tmp_path / name), "--quiet"]) == 0
    return json.loads((tmp_path / name / "results.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory, suite_toml):
    from conftest import OAK, PLASTER, STEEL
    mp = pytest.MonkeyPatch()
    tmp = tmp_path_factory.mktemp("stages")
    out = {"lambert": _run(tmp, suite_toml, "lambert", (PLASTER,), mp,
                           forbid=((_dpr, "apply_operator"), (_pipe, "build_lut"))),
           "metal": _run(tmp, suite_toml, "metal", (STEEL,), mp, forbid=((_sh, "sh_project"),)),
           "mixed": _run(tmp, suite_toml, "mixed", (OAK, STEEL, PLASTER), mp)}
    mp.undo()
    return out


def test_a_lambertian_suite_builds_no_dual_paraboloid_and_no_lut(runs):
    r = runs["lambert"]
    assert [e["stages"] for e in r["envmaps"]] == [["sh"]]
    assert set(r["stage_costs"]) == {"sh"}
    for c in r["cases"]:
        assert c["stages"]["model"][0] == "sh" and "dual_paraboloid" not in c["stages"]["model"]
        assert c["stages"]["gt_bsdf"] == "diffuse" and c["material_params"]["specular"] is False
        assert c["rt"]["specular"] == [0.0, 0.0, 0.0]
        steps = [s["step"] for s in c["ladder"]]
        assert steps[:3] == ["gt", "exact", "sh_diffuse"] and not {"dp_filtered", "split_sum", "lut_storage"} & set(steps)
        # the exact reference is the float64 diffuse quadrature alone, and Mitsuba's diffuse GT agrees with it
        assert c["exact"]["pairs"] == 0 and c["exact"]["specular"] == [0.0, 0.0, 0.0]
        assert abs(c["exact"]["z"]) < 5


def test_a_metals_only_suite_computes_no_sh(runs):
    r = runs["metal"]
    assert [e["stages"] for e in r["envmaps"]] == [["dual_paraboloid", "lut"]]
    assert "sh" not in r["stage_costs"]
    for c in r["cases"]:
        assert "sh" not in c["stages"]["model"] and c["stages"]["gt_bsdf"] == "decor_ggx"
        assert "sh_diffuse" not in [s["step"] for s in c["ladder"]]


def test_a_mixed_suite_runs_each_stage_where_it_is_needed(runs):
    r = runs["mixed"]
    assert [e["stages"] for e in r["envmaps"]] == [["sh", "dual_paraboloid", "lut"]]
    by = {c["material"]: c["stages"]["model"] for c in r["cases"]}
    assert "sh" not in by["steel"] and "dual_paraboloid" not in by["plaster"]
    assert {"sh", "dual_paraboloid", "lut"} <= set(by["oak"])


def test_the_kernels_of_a_scene_that_needs_less_are_fewer(runs):
    """The kernels its cases launched: a Lambertian or metals-only suite needs fewer than the mixed one."""
    n = {k: r["kernels"]["cases"]["distinct"] for k, r in runs.items()}
    assert n["lambert"] < n["mixed"] and n["metal"] < n["mixed"], n


def test_shading_a_stage_that_was_left_out_is_refused(equirect):
    pre = _pipe.precompute(equirect("studio"), stages=("sh",))
    assert pre.dp is None and pre.lut is None and pre.stages == ("sh",)
    lambert = _pipe.Material("plaster", (0.8, 0.8, 0.8), 1.0, 0.0, specular=False)
    t = _pipe.shade_plane_terms(pre, lambert, _pipe.view_direction(30.0, 0.0))
    assert float(t["specular"][0][0]) == 0.0 and float(t["diffuse"][0][0]) > 0.0
    with pytest.raises(ValueError, match="'dual_paraboloid' stage"):
        _pipe.shade_plane_terms(pre, _pipe.Material("oak", (0.45, 0.3, 0.18), 0.45, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="stages"):
        _pipe.precompute(equirect("studio"), stages=("normals",))
