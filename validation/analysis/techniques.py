"""The specular techniques side by side on one run's GT: accuracy per material x view zenith at equal cost.

Each technique (``specular.method``) is run at a short ladder of its cost knob (:data:`TECHNIQUE_LADDERS`:
``fis_dp`` at several filtered samples per pixel, ``prefiltered`` at several prefilter samples per texel),
every other knob as the suite sets it; each point has its accuracy over the cases and its measured cost
(precompute per frame + forward pass of 1 Mpx, ``frame_ms``; :mod:`validation.run.sweep`).

Per material and view zenith (the cases of every env map and azimuth), :func:`compare` takes

- each point's error: the 95th percentile of the cases' |relative luminance error| (the suite's summary
  statistic), with ``mean_rel_error`` beside it;
- the *budget*: the largest frame cost both techniques reach, ``min`` over the techniques of their dearest
  point's ``frame_ms``;
- each technique's best point within the budget, and the winner: the one with the smaller error, or
  ``tie`` when the two errors are within twice the group's GT relative standard error of each other
  (both are measured against the same noisy GT, which cannot order them more finely), or the only one
  that fits the budget.
"""
from __future__ import annotations

import numpy as np

#: Each technique's cost knob and the values its ladder runs.
TECHNIQUE_LADDERS = {"fis_dp": ("specular.samples", (8, 16, 32, 64, 128)),
                     "prefiltered": ("specular.prefilter_samples", (16, 32, 64, 128, 256))}
#: Two errors closer than this many GT relative standard errors are a tie.
TIE_STDERRS = 2.0


def technique_combos() -> list:
    """The settings overrides of every point (technique first, then its cost knob)."""
    return [{"specular.method": t, key: v} for t, (key, values) in TECHNIQUE_LADDERS.items() for v in values]


def _group_error(rel: np.ndarray) -> dict:
    a = np.abs(rel)
    return {"p95_rel_error": float(np.percentile(a, 95)), "mean_rel_error": float(a.mean())}


def compare(points: list, cases: list) -> list:
    """One row per (material, theta) of ``cases`` (results.json case records, in the points' case order):
    each technique's best point within the common budget and the winner (module docstring)."""
    groups: dict = {}
    for i, c in enumerate(cases):
        groups.setdefault((c["material"], c["theta_deg"]), []).append(i)
    by_t: dict = {}
    for p in points:
        by_t.setdefault(p["settings"]["specular.method"], []).append(p)
    budget = min(max(p["frame_ms"] for p in ps) for ps in by_t.values())
    rows = []
    for (material, theta), idx in groups.items():
        sigma = float(np.mean([cases[i]["gt"]["stderr_luminance"] / cases[i]["gt"]["luminance"] for i in idx
                               if cases[i]["gt"]["luminance"] > 0] or [0.0]))
        row = {"material": material, "theta_deg": theta, "budget_ms": budget, "gt_rel_stderr": sigma}
        for t, ps in by_t.items():
            fit = [p for p in ps if p["frame_ms"] <= budget]
            best = None
            for p in fit:
                e = _group_error(np.array([p["rel_error"][i] for i in idx]))
                if best is None or e["p95_rel_error"] < best["p95_rel_error"]:
                    best = {**e, "settings": p["settings"], "frame_ms": p["frame_ms"],
                            "precompute_ms": p["precompute_ms"], "shade_ms_per_mpx": p["shade_ms_per_mpx"]}
            row[t] = best
        row["winner"] = winner(row, list(by_t), sigma)
        rows.append(row)
    return rows


def winner(row: dict, techniques: list, sigma: float) -> str:
    """The technique of ``row`` with the smaller error within the budget, ``tie``, or the only one that fits."""
    fit = [t for t in techniques if row.get(t) is not None]
    if len(fit) == 1:
        return fit[0]
    a, b = sorted(fit, key=lambda t: row[t]["p95_rel_error"])[:2]
    return "tie" if row[b]["p95_rel_error"] - row[a]["p95_rel_error"] <= TIE_STDERRS * sigma else a
