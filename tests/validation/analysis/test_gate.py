"""The regression gate (validation.analysis.gate): the false-alarm rate on synthetic noise, its power,
the GT-shared case, images, and missing, added or untestable cases."""
import math

import numpy as np
import pytest

from validation.analysis.gate import RT_FLOOR, GateRules, compare_runs, image_test
from validation.analysis.multiple_tests import z_for_p


def _case(material, theta, g, s, r, seed):
    rgb = [r, r, r]  # grey: the luminance is r
    return {"material": material, "envmap": "e", "theta_deg": theta, "phi_deg": 0.0,
            "gt": {"rgb": [g, g, g], "stderr": [s, s, s], "luminance": g, "stderr_luminance": s, "spp": 64, "seed": seed},
            "rt": {"rgb": rgb}, "error": {"rel": {"luminance": r / g - 1 if g > 0 else None}}}


def _run(cases, **kw):
    return {"suite": {"name": "t"}, "settings": {}, "gt_settings": {}, "versions": {}, "schema_version": 4,
            "cases": cases, **kw}


def _suites(rng, m, rel_noise, rt_scale=1.0, shift=None):
    """A baseline and a current run of m cases with independent GT noise; the model's value is the same
    (times ``rt_scale``) but for ``shift`` = (index, relative change of the real-time value)."""
    g_true = 1.0 + rng.random(m)
    r = g_true * (1 + 0.05 * rng.standard_normal(m))
    out = []
    for side in (0, 1):
        s = rel_noise * g_true
        g = g_true + s * rng.standard_normal(m)
        rr = r * (rt_scale if side else 1.0)
        if side and shift is not None:
            rr = rr.copy()
            rr[shift[0]] *= 1 + shift[1]
        out.append(_run([_case("m", float(i), float(g[i]), float(s[i]), float(rr[i]), 1000 * side + i)
                         for i in range(m)]))
    return out


def test_false_alarm_rate_over_1000_simulated_suites_is_at_most_alpha():
    """1,000 suites of 300 cases, independent GT renders, the model changed by far less than the noise
    (1e-5, above RT_FLOOR so that every verdict is open): a suite fails at most 2 % of the time at alpha 0.01."""
    rng = np.random.default_rng(2026)
    rules = GateRules(alpha=0.01, tolerance_pp=0.0)
    fails, any_change = 0, 0
    for _ in range(1000):
        b, c = _suites(rng, 300, 0.003, rt_scale=1 + 1e-5)
        rec = compare_runs(b, c, rules)
        fails += not rec["passed"]
        any_change += rec["counts"]["unchanged"] < 300
    assert fails / 1000 <= 0.02 and any_change / 1000 <= 0.02, (fails, any_change)


def test_a_real_change_is_seen_and_called_a_regression_only_when_it_is_worse():
    rng = np.random.default_rng(7)
    b, c = _suites(rng, 300, 0.002, shift=(5, 0.03))  # 3 % on one case, noise 0.2 % per run
    rec = compare_runs(b, c, GateRules())
    row = next(r for r in rec["rows"] if r["key"]["theta_deg"] == 5.0)
    assert row["verdict"] in ("regressed", "improved") and abs(row["test"]["z"]) > 8
    worse = abs(c["cases"][5]["error"]["rel"]["luminance"]) > abs(b["cases"][5]["error"]["rel"]["luminance"])
    assert (row["verdict"] == "regressed") == worse
    assert rec["passed"] == (not worse)
    assert sum(r["verdict"] != "unchanged" for r in rec["rows"]) == 1


def test_with_the_same_gt_render_every_change_above_the_tolerance_is_seen():
    """Shared GT records: its noise cancels, so a change of 1e-4 (far below the 0.3 % GT noise) regresses,
    one below RT_FLOOR does not count, and a model that did not move is never blamed."""
    base = _run([_case("m", 0.0, 1.0, 0.003, 1.02, 1)])
    for scale, want in ((1 + 1e-4, "regressed"), (1 - 1e-4, "improved"), (1 + 0.2 * RT_FLOOR, "unchanged")):
        cur = _run([_case("m", 0.0, 1.0, 0.003, 1.02 * scale, 1)])
        rec = compare_runs(base, cur, GateRules(tolerance_pp=0.005))
        assert rec["rows"][0]["verdict"] == want, (scale, rec["rows"][0])
        assert rec["rows"][0]["test"]["same_gt"]
    # a large GT move with the same real-time value: the GT changed, not the model
    cur = _run([_case("m", 0.0, 1.1, 0.003, 1.02, 2)])
    rec = compare_runs(base, cur, GateRules())
    assert rec["rows"][0]["verdict"] == "gt_changed" and rec["passed"]


def test_a_change_within_the_tolerance_is_reported_not_failed():
    base = _run([_case("m", 0.0, 1.0, 0.003, 1.02, 1)])
    cur = _run([_case("m", 0.0, 1.0, 0.003, 1.02 * (1 + 1e-4), 1)])
    rec = compare_runs(base, cur, GateRules(tolerance_pp=0.05, materials={}))
    assert rec["rows"][0]["verdict"] == "changed" and rec["passed"]
    rec = compare_runs(base, cur, GateRules(tolerance_pp=0.05, materials={"m": 0.001}))
    assert rec["rows"][0]["verdict"] == "regressed" and not rec["passed"]


def test_missing_cases_fail_and_added_cases_are_reported():
    a, b = _case("m", 0.0, 1.0, 0.003, 1.0, 1), _case("m", 10.0, 1.0, 0.003, 1.0, 2)
    rec = compare_runs(_run([a, b]), _run([a]), GateRules())
    assert rec["counts"]["missing"] == 1 and not rec["passed"]
    rec = compare_runs(_run([a]), _run([a, b]), GateRules())
    assert rec["counts"]["added"] == 1 and rec["passed"]


def test_the_minimum_detectable_change_is_the_first_holm_step_on_the_independent_noise():
    rng = np.random.default_rng(1)
    b, c = _suites(rng, 50, 0.002)
    rec = compare_runs(b, c, GateRules(tolerance_pp=0.01))
    z1 = z_for_p(0.01 / 50)
    for r in rec["rows"]:
        t = r["test"]
        assert t["mdc"] == pytest.approx(z1 * math.hypot(t["baseline"]["stderr"], t["current"]["stderr"]) + 1e-4, rel=1e-6)


def _image(rng, g, s, rt):
    return {"gt": g + s * rng.standard_normal(g.shape), "gt_stderr": np.broadcast_to(s, g.shape).copy(), "rt": rt}


def test_image_per_pixel_test():
    rng = np.random.default_rng(3)
    g = np.ones((24, 40, 3))
    s = np.full((24, 40, 3), 0.01)
    rt = g * 1.01
    base, cur = _image(rng, g, s, rt), _image(rng, g, s, rt.copy())
    t = image_test(base, cur)
    assert t["p"] > 0.01 and not t["same_gt"] and t["max_abs_z"] < 5
    bad = rt.copy()
    bad[:4, :8] *= 1.2  # 32 pixels (3.3 %) off by 20 %, at 1 % noise
    t = image_test(base, {**cur, "rt": bad})
    assert t["p"] < 1e-12 and t["rt_changed"]
    t = image_test(base, {**base, "rt": rt * (1 + 1e-4)})  # the same GT: a tiny change is seen
    assert t["same_gt"] and t["p"] < 1e-12


def test_images_in_the_family():
    rng = np.random.default_rng(4)
    g = np.ones((24, 40, 3))
    s = np.full((24, 40, 3), 0.01)
    rt = g * 1.01
    arrays = {"b": _image(rng, g, s, rt), "c": _image(rng, g, s, rt.copy())}
    bad = rt.copy()
    bad[:4, :8] *= 1.2
    arrays["bad"] = {**arrays["c"], "rt": bad}
    im = lambda k, mar: {"decor": "d", "envmap": "e", "view": "v", "metrics": {"mean_abs_rel": mar}, "files": {"k": k}}  # noqa: E731
    load = lambda rec: arrays[rec["files"]["k"]]  # noqa: E731
    a = _case("m", 0.0, 1.0, 0.003, 1.0, 1)
    rec = compare_runs(_run([a], images=[im("b", 0.01)]), _run([a], images=[im("c", 0.01)]), GateRules(), load, load)
    assert rec["counts"]["unchanged"] == 2 and rec["tests"] == 2
    rec = compare_runs(_run([a], images=[im("b", 0.01)]), _run([a], images=[im("bad", 0.017)]), GateRules(), load, load)
    row = next(r for r in rec["rows"] if r["kind"] == "image")
    assert row["verdict"] == "regressed" and row["test"]["failing_pixels"] >= 20 and not rec["passed"]
    rec = compare_runs(_run([a], images=[im("b", 0.01)]), _run([a], images=[im("c", 0.01)]), GateRules(), load,
                       lambda rec: None)
    assert next(r for r in rec["rows"] if r["kind"] == "image")["verdict"] == "missing"


def test_what_cannot_be_tested_fails_when_the_model_moved():
    """A GT luminance that is not positive leaves the error undefined: untested (failing) if the model's value
    moved, unchanged if it did not."""
    base = _run([_case("m", 0.0, 0.0, 0.003, 1.0, 1)])
    rec = compare_runs(base, _run([_case("m", 0.0, 0.0, 0.003, 0.5, 1)]), GateRules())
    assert rec["rows"][0]["verdict"] == "untested" and not rec["passed"] and "undefined" in rec["rows"][0]["reason"]
    rec = compare_runs(base, _run([_case("m", 0.0, 0.0, 0.003, 1.0, 1)]), GateRules())
    assert rec["rows"][0]["verdict"] == "unchanged" and rec["passed"]


def test_images_whose_model_produced_nan_or_whose_sizes_differ():
    rng = np.random.default_rng(5)
    g = np.ones((8, 8, 3))
    s = np.full((8, 8, 3), 0.01)
    base = _image(rng, g, s, g * 1.01)
    nan = g * 1.01
    nan[0, 0] = np.nan
    t = image_test(base, {**base, "rt": nan})
    assert t["p"] == 0.0 and not np.isfinite(t["current"]["mean_abs_rel"])
    t = image_test(base, {**base, "rt": np.ones((8, 7, 3))})
    assert t["untestable"].startswith("image sizes differ")


def test_duplicates_are_named():
    from validation.analysis.gate import duplicates
    a = _case("m", 0.0, 1.0, 0.003, 1.0, 1)
    assert duplicates(_run([a, dict(a)])) == ["case m / e / 0 / 0"]
    assert duplicates(_run([a])) == []
