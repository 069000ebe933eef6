r"""The regression gate: which cases of a run changed against a baseline, beyond noise and tolerance.

Each angle case of a run has a deterministic real-time value :math:`r` and a GT :math:`\hat g` with its
standard error :math:`\sigma`; its error is :math:`e = r/\hat g - 1` (the report's relative luminance
error) with standard error :math:`s = (r/\hat g)\,\sigma/\hat g`. For a case of both the baseline (1)
and the current run (2),

.. math:: \Delta = e_2 - e_1, \qquad
          z = \frac{\Delta}{\sqrt{s_1^2 + s_2^2 + \epsilon^2}}, \qquad p = \operatorname{erfc}(|z|/\sqrt2),

where :math:`\epsilon = ` :data:`RT_FLOOR` :math:`\cdot\,r/\hat g` is the reproducibility of a float32
real-time value in units of relative error. When
both runs used the same GT render (same seed, samples and GT settings: equal records), its noise is
common to both errors and cancels from :math:`\Delta` but for a second-order term, and
:math:`s_1^2 + s_2^2` is replaced by :math:`(\Delta\,\sigma/\hat g)^2`: any change of the model is then
seen, down to :data:`RT_FLOOR`.

Image cases are tested per pixel, as Mitsuba 3's render tests do: the difference of the per-pixel
luminance errors :math:`(r - \hat g)` of the two runs over its standard error (the GT standard-error
images of both runs, or only :data:`RT_FLOOR` when the GT images are the same render: equal to
:data:`SAME_RENDER_RTOL`), a p-value per pixel,
and for the image the Šidák-adjusted smallest one, :math:`p = 1 - (1 - p_{min})^N` over its
:math:`N` pixels. A pixel *fails* at the Šidák level of its image, :math:`1 - (1 - \alpha_i)^{1/N}`.

The family of all these tests (angle cases and images in both runs) is corrected by Holm's step-down
procedure (Holm 1979), so that the probability that any of them is called changed while none changed
is at most ``alpha`` (the whole suite's false-alarm rate). Then, for a *changed* test:

- if the real-time value is the same in both runs (within :data:`RT_FLOOR`), the model did not
  change: the error moved with the GT (``gt_changed``), which is reported and never a regression;
- an angle case is ``regressed`` when :math:`|e_2| - |e_1|` exceeds the tolerance, ``improved`` when
  :math:`|e_1| - |e_2|` does, else ``changed`` (real but within the tolerance);
- an image is ``regressed`` (or ``improved``) when more than ``pixel_fraction`` of its pixels fail
  and its mean absolute relative error grew (or shrank), else ``changed``.

Cases of the baseline missing from the run are ``missing`` and fail the gate like a regression;
new cases are ``added``. A case whose model value moved but that cannot be tested (an error that is
undefined, a GT luminance that is not positive, image arrays whose sizes differ) is ``untested``
and fails too: the gate does not pass what it cannot see.

The *minimum detectable change* of a case is the :math:`|\Delta|` the first Holm step (the strictest,
:math:`\alpha/m`) calls changed with independent GT renders, plus the tolerance: what the gate can see
at the suite's samples.

References
----------
- Holm, S. (1979). A simple sequentially rejective multiple test procedure. Scand. J. Statist. 6(2).
- Šidák, Z. (1967). Rectangular confidence regions for the means of multivariate normal distributions.
  JASA 62(318).
- Mitsuba 3, ``src/render/tests/test_renders.py`` (per-pixel Z-test, Šidák-corrected).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from realtime_model.tone_mapping import REC709_Y

from ..records.vocabulary import LADDER_STEPS
from .ladder import marginal
from .multiple_tests import holm, sidak_level, sidak_p, two_sided_p, z_for_p

#: Relative reproducibility of a float32 real-time value (a few ulps through the shading chain), in units
#: of relative error: changes below it are rounding, not the model.
RT_FLOOR = 1e-6
#: Two image GTs equal to this relative tolerance are one render (its film sums in another order).
SAME_RENDER_RTOL = 1e-6
#: Default false-alarm rate of the whole suite.
ALPHA = 0.01
#: Default practical tolerance, in percentage points of |relative error| (the report's unit).
TOLERANCE_PP = 0.005
#: Default largest fraction of an image's pixels that may fail before the image counts (Mitsuba: 0.25 %).
PIXEL_FRACTION = 0.0025
#: The verdicts, from worst to best; the first three fail the gate.
VERDICTS = ("missing", "untested", "regressed", "changed", "gt_changed", "improved", "added", "unchanged")
FAILING = ("missing", "untested", "regressed")


@dataclass(frozen=True)
class GateRules:
    """``alpha``, the default tolerance (percentage points), per-material tolerances and ``pixel_fraction``."""

    alpha: float = ALPHA
    tolerance_pp: float = TOLERANCE_PP
    materials: dict = field(default_factory=dict)  # material or decor name -> tolerance in pp
    pixel_fraction: float = PIXEL_FRACTION

    def tolerance(self, name: str) -> float:
        """The tolerance of a material (or decor), as a fraction (pp / 100)."""
        return float(self.materials.get(name, self.tolerance_pp)) / 100.0

    def to_json(self) -> dict:
        return {"alpha": self.alpha, "tolerance_pp": self.tolerance_pp, "materials": dict(self.materials),
                "pixel_fraction": self.pixel_fraction}


def rules_from(table: dict | None, alpha: float | None = None, tolerance_pp: float | None = None) -> GateRules:
    """The rules of a suite's ``[gate]`` table (as recorded in its results), overridden by the arguments."""
    t = dict(table or {})
    tol = tolerance_pp if tolerance_pp is not None else t.get("tolerance_pp", TOLERANCE_PP)
    return GateRules(alpha=float(alpha if alpha is not None else t.get("alpha", ALPHA)), tolerance_pp=float(tol),
                     materials=dict(t.get("materials", {})),
                     pixel_fraction=float(t.get("pixel_fraction", PIXEL_FRACTION)))


# --------------------------------------------------------------------------- angle cases

def case_key(case: dict) -> tuple:
    """What pairs an angle case across runs: material, env map, theta, phi."""
    return (case["material"], case["envmap"], float(case["theta_deg"]), float(case["phi_deg"]))


def image_key(image: dict) -> tuple:
    """What pairs an image case across runs: decor, env map, view."""
    return (image["decor"], image["envmap"], image["view"])


def _case_side(case: dict) -> dict:
    g, sg = float(case["gt"]["luminance"]), float(case["gt"]["stderr_luminance"])
    r = float(np.dot(case["rt"]["rgb"], REC709_Y)) if None not in case["rt"]["rgb"] else None
    e = case["error"]["rel"]["luminance"] if g > 0 else None
    s = abs(r / g) * sg / g if (r is not None and g > 0) else None
    return {"rel_error": e, "stderr": s, "rt_luminance": r, "gt_luminance": g, "gt_stderr_luminance": sg,
            "gt_seed": case["gt"].get("seed"), "gt_spp": case["gt"].get("spp")}


def same_gt(a: dict, b: dict) -> bool:
    """Whether two GT records are the same render (same seed and samples, equal values)."""
    keys = ("seed", "spp", "rgb", "stderr")
    return all(a.get(k) == b.get(k) for k in keys) and a.get("seed") is not None


def rt_changed(r1: float | None, r2: float | None) -> bool:
    """Whether a real-time value moved beyond :data:`RT_FLOOR` (relative)."""
    if r1 is None or r2 is None:
        return r1 != r2
    return abs(r2 - r1) > RT_FLOOR * max(abs(r1), abs(r2), 1e-30)


#: The ladder steps that are the model's (after the exact reference, whose marginal is GT noise).
MODEL_STEPS = LADDER_STEPS[2:]


def ladder_shift(base: dict, cur: dict) -> dict | None:
    """The model's ladder step whose marginal error moved most between the runs, ``{"step", "shift"}``; None
    without ladders or when none moved (by more than :data:`RT_FLOOR`)."""
    if not base.get("ladder") or not cur.get("ladder"):
        return None
    m1, m2 = marginal(base["ladder"]), marginal(cur["ladder"])
    shifts = {s: (m2[s] - m1[s]) for s in MODEL_STEPS if m1.get(s) is not None and m2.get(s) is not None}
    if not shifts:
        return None
    step = max(shifts, key=lambda s: abs(shifts[s]))
    return {"step": step, "shift": shifts[step]} if abs(shifts[step]) > RT_FLOOR else None


def case_test(base: dict, cur: dict) -> dict:
    """The difference of one case's errors, its standard error, z and p (module docstring)."""
    b, c = _case_side(base), _case_side(cur)
    shared = same_gt(base["gt"], cur["gt"])
    moved = rt_changed(b["rt_luminance"], c["rt_luminance"])
    out = {"baseline": b, "current": c, "same_gt": shared, "rt_changed": moved,
           "gt_z": None, "difference": None, "stderr": None, "stderr_independent": None, "z": None, "p": 1.0,
           "ladder": ladder_shift(base, cur)}
    sg = math.hypot(b["gt_stderr_luminance"], c["gt_stderr_luminance"])
    if not shared and sg > 0:
        out["gt_z"] = (c["gt_luminance"] - b["gt_luminance"]) / sg
    if b["rel_error"] is None or c["rel_error"] is None or b["stderr"] is None or c["stderr"] is None:
        out["untestable"] = "the relative error is undefined (a GT luminance that is not positive, or null)"
        return out
    d = c["rel_error"] - b["rel_error"]
    # the float32 floor of the model's value, in units of relative error: RT_FLOOR of r, over the GT
    floor = RT_FLOOR * max(abs(b["rt_luminance"]) / b["gt_luminance"], abs(c["rt_luminance"]) / c["gt_luminance"])
    indep = math.sqrt(b["stderr"] ** 2 + c["stderr"] ** 2 + floor ** 2)
    if shared:
        se = math.hypot(d * c["gt_stderr_luminance"] / c["gt_luminance"], floor)
    else:
        se = indep
    z = d / se
    out.update(difference=d, stderr=se, stderr_independent=indep, z=z, p=two_sided_p(z))
    return out


# --------------------------------------------------------------------------- images

_erfc = np.frompyfunc(math.erfc, 1, 1)


def _mean_abs_rel(y_rt, y_gt) -> float:
    return float(np.mean(np.abs(y_rt - y_gt) / np.maximum(np.abs(y_gt), 1e-12)))


def image_test(base_arrays: dict, cur_arrays: dict) -> dict:
    """Per-pixel test of an image case (module docstring) from the arrays ``gt``, ``rt`` and ``gt_stderr``
    (H x W x 3) of both runs: the flat per-pixel p-values, the image's Šidák-adjusted p, the largest |z| and
    each run's mean |relative error| (from these arrays). A real-time pixel that is not finite fails."""
    y = {side: {k: np.asarray(a[k], float)[..., :3] @ np.asarray(REC709_Y, float) for k in ("gt", "rt", "gt_stderr")}
         for side, a in (("b", base_arrays), ("c", cur_arrays))}
    n = int(y["c"]["gt"].size)
    shapes = {f"{side}.{k}": v.shape for side in y for k, v in y[side].items()}
    if len(set(shapes.values())) != 1:
        sizes = ", ".join(f"{'baseline' if s[0] == 'b' else 'current'} {s[2:]} {v[1]}x{v[0]}"
                          for s, v in shapes.items())
        return {"shape_changed": True, "same_gt": False, "pixels": n, "pixel_p": None, "p": 1.0, "max_abs_z": None,
                "rt_changed": True, "untestable": f"image sizes differ ({sizes})"}
    shared = all(np.allclose(base_arrays[k], cur_arrays[k], rtol=SAME_RENDER_RTOL, atol=0.0)
                 for k in ("gt", "gt_stderr"))
    d = (y["c"]["rt"] - y["c"]["gt"]) - (y["b"]["rt"] - y["b"]["gt"])
    with np.errstate(invalid="ignore", over="ignore"):
        floor = RT_FLOOR * np.maximum(np.abs(y["c"]["rt"]), np.abs(y["b"]["rt"]))
        var = floor ** 2 if shared else y["b"]["gt_stderr"] ** 2 + y["c"]["gt_stderr"] ** 2 + floor ** 2
        z = np.where(var > 0, d / np.sqrt(np.maximum(var, 1e-300)), np.where(d == 0, 0.0, np.inf))
    z = np.where(np.isfinite(y["c"]["rt"]), z, np.inf).ravel()  # a NaN or infinite pixel of the model fails
    z = np.where(np.isnan(z), np.inf, z)
    pixel_p = _erfc(np.abs(z) / math.sqrt(2.0)).astype(float)
    with np.errstate(invalid="ignore"):
        moved = bool(np.any(~(np.abs(y["c"]["rt"] - y["b"]["rt"]) <= floor)))
    return {"shape_changed": False, "same_gt": shared, "pixels": n, "pixel_p": pixel_p,
            "p": sidak_p(float(pixel_p.min()), n), "max_abs_z": float(np.abs(z).max()), "rt_changed": moved,
            "baseline": {"mean_abs_rel": _mean_abs_rel(y["b"]["rt"], y["b"]["gt"])},
            "current": {"mean_abs_rel": _mean_abs_rel(y["c"]["rt"], y["c"]["gt"])}}


def duplicates(results: dict) -> list:
    """Labels of the angle and image cases that appear more than once in a results dict."""
    seen, out = set(), []
    for kind, key in (("cases", case_key), ("images", image_key)):
        for c in results.get(kind, []):
            k = (kind, key(c))
            if k in seen:
                out.append(f"{kind[:-1]} {' / '.join(f'{v:g}' if isinstance(v, float) else str(v) for v in k[1])}")
            seen.add(k)
    return out


# --------------------------------------------------------------------------- a whole run

def _paired(base: list, cur: list, key):
    """``(key, baseline record or None, current record or None)`` of every key of either run, sorted."""
    b, c = {key(x): x for x in base}, {key(x): x for x in cur}
    return [(k, b.get(k), c.get(k)) for k in sorted(set(b) | set(c))]


def _row(kind: str, key: dict, label: str, tolerance: float, b, c) -> dict:
    """A row with its verdict when a side is missing (``missing`` / ``added``), else to be tested."""
    row = {"kind": kind, "key": key, "label": label, "tolerance": tolerance}
    if c is None or b is None:
        row.update(verdict="missing" if c is None else "added", test=None)
    return row


def _case_rows(base: dict, cur: dict, rules: GateRules) -> list:
    rows = []
    for k, b, c in _paired(base.get("cases", []), cur.get("cases", []), case_key):
        row = _row("case", {"material": k[0], "envmap": k[1], "theta_deg": k[2], "phi_deg": k[3]},
                   f"{k[0]} / {k[1]} theta={k[2]:g} phi={k[3]:g}", rules.tolerance(k[0]), b, c)
        if "verdict" not in row:
            row["test"] = case_test(b, c)
        rows.append(row)
    return rows


def _image_rows(base: dict, cur: dict, rules: GateRules, base_images, cur_images) -> list:
    rows = []
    for k, b, c in _paired(base.get("images", []), cur.get("images", []), image_key):
        row = _row("image", {"decor": k[0], "envmap": k[1], "view": k[2]}, f"image {k[0]} / {k[1]} / {k[2]}",
                   rules.tolerance(k[0]), b, c)
        if "verdict" not in row:
            arrays = (base_images(b), cur_images(c)) if base_images and cur_images else ("not read",) * 2
            bad = [f"{side}: {a}" for side, a in zip(("baseline", "current"), arrays) if not isinstance(a, dict)]
            if bad:
                row.update(verdict="missing", test=None, reason="image arrays not read (" + "; ".join(bad) + ")")
            else:
                row["test"] = image_test(*arrays)
        rows.append(row)
    return rows


def _mark_untestable(rows: list) -> None:
    """What cannot be tested fails where the model moved (``untested``) and is ``unchanged`` where it did not."""
    for r in rows:
        t = r.get("test")
        if t is not None and "verdict" not in r and t.get("untestable"):
            r["verdict"] = "untested" if t["rt_changed"] else "unchanged"
            r["reason"] = t.pop("untestable")
            t.pop("pixel_p", None)
            if r["kind"] == "image":
                t.setdefault("baseline", {"mean_abs_rel": None})
                t.setdefault("current", {"mean_abs_rel": None})


def _decide_case(r: dict, rejected: bool, z_first: float) -> None:
    t, tol = r["test"], r["tolerance"]
    if t.get("stderr_independent") is not None:
        t["mdc"] = z_first * t["stderr_independent"] + tol
    worse = abs(t["current"]["rel_error"]) - abs(t["baseline"]["rel_error"])
    t["worsening"] = worse
    if not rejected:
        r["verdict"] = "unchanged"
    elif not t["rt_changed"]:
        r["verdict"] = "gt_changed"
    else:
        r["verdict"] = "regressed" if worse > tol else "improved" if -worse > tol else "changed"


def _decide_image(r: dict, rejected: bool, level: float, pixel_fraction: float) -> None:
    t = r["test"]
    n = t["pixels"]
    failing = int(np.count_nonzero(t.pop("pixel_p") < sidak_level(level, n)))
    t["failing_pixels"], t["failing_fraction"] = failing, failing / n
    grew = t["current"]["mean_abs_rel"] - t["baseline"]["mean_abs_rel"]
    t["worsening"] = grew
    if not rejected:
        r["verdict"] = "unchanged"
    elif not t["rt_changed"]:
        r["verdict"] = "gt_changed"
    elif t["failing_fraction"] > pixel_fraction and grew != 0:
        r["verdict"] = "regressed" if not grew < 0 else "improved"  # NaN (a model that gave NaN): regressed
    else:
        r["verdict"] = "changed"


def compare_runs(base: dict, cur: dict, rules: GateRules, base_images=None, cur_images=None) -> dict:
    """The gate's record of a run against a baseline (both read by :func:`validation.records.results.read_results`).

    ``base_images`` and ``cur_images``: functions of an image record returning its arrays (``gt``, ``rt``,
    ``gt_stderr``), or a reason (a string) when they cannot be read: the image is then ``missing``."""
    rows = _case_rows(base, cur, rules) + _image_rows(base, cur, rules, base_images, cur_images)
    _mark_untestable(rows)
    tested = [r for r in rows if r.get("test") is not None and "verdict" not in r]
    rejected, level = holm([r["test"]["p"] for r in tested], rules.alpha) if tested else ([], [])
    m = len(tested)
    z_first = z_for_p(rules.alpha / m) if m else None
    for r, rej, lev in zip(tested, rejected, level):
        r["test"]["level"] = float(lev)
        if r["kind"] == "case":
            _decide_case(r, bool(rej), z_first)
        else:
            _decide_image(r, bool(rej), float(lev), rules.pixel_fraction)
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    zs = [abs(r["test"]["z"]) for r in tested if r["kind"] == "case"]
    izs = [r["test"]["max_abs_z"] for r in tested if r["kind"] == "image"]
    return {"rules": rules.to_json(), "tests": m, "z_first_level": z_first, "rows": rows, "counts": counts,
            "max_abs_z": max(zs) if zs else None, "max_abs_pixel_z": max(izs) if izs else None,
            "notes": run_notes(base, cur), "passed": not any(counts[v] for v in FAILING)}


def _flat(d, prefix=""):
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: d}


def _diff(a: dict, b: dict) -> list:
    fa, fb = _flat(a or {}), _flat(b or {})
    return [{"key": k, "baseline": fa.get(k), "current": fb.get(k)}
            for k in sorted(set(fa) | set(fb)) if fa.get(k) != fb.get(k)]


def run_notes(base: dict, cur: dict) -> list:
    """What differs between the runs but their numbers: settings, GT settings, versions, the suite and
    its file. Each ``{"what", "key", "baseline", "current"}``."""
    notes = []
    for what in ("settings", "gt_settings", "versions"):
        notes += [{"what": what, **d} for d in _diff(base.get(what), cur.get(what))]
    sb, sc = dict(base.get("suite", {})), dict(cur.get("suite", {}))
    for k in ("file", "gate"):
        sb.pop(k, None), sc.pop(k, None)
    notes += [{"what": "suite", **d} for d in _diff(sb, sc) if d["key"] != "sha256"]
    hb, hc = base.get("suite", {}).get("sha256"), cur.get("suite", {}).get("sha256")
    if hb != hc:
        notes.append({"what": "suite file", "key": "sha256", "baseline": hb, "current": hc})
    if base.get("schema_version") != cur.get("schema_version"):
        notes.append({"what": "results", "key": "schema_version", "baseline": base.get("schema_version"),
                      "current": cur.get("schema_version")})
    return notes
