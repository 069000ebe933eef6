"""Summaries of a run's cases: accuracy over all of them, and per env map, material and view zenith."""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from .scoring import Z_RESOLVED


def accuracy(rel) -> dict:
    """Mean, 95th percentile and maximum of the absolute relative errors ``rel`` (None entries left out)."""
    a = np.abs([r for r in rel if r is not None] or [float("nan")])
    return {"mean_rel_error": float(a.mean()), "p95_rel_error": float(np.quantile(a, 0.95)),
            "max_rel_error": float(a.max())}


def summary_line(data: dict, seconds: float, status: int) -> str:
    """The one line a CI log greps at the end of a run: cases (and images), median and p95 |relative error|,
    how many errors the GT resolves (|z| > Z_RESOLVED), the wall time and the exit status."""
    cases = data["cases"]
    rel = np.abs([rel_error(c) for c in cases])
    rel = rel[np.isfinite(rel)]
    z = [c["error"]["z"] for c in cases]
    resolved = sum(1 for v in z if v is not None and abs(v) > Z_RESOLVED)
    m, s = divmod(int(round(seconds)), 60)
    parts = [f"{len(cases)} cases" + (f" and {len(data['images'])} images" if data.get("images") else "")]
    if len(rel):
        parts.append(f"|rel error| median {100 * np.median(rel):.2f}% p95 {100 * np.quantile(rel, 0.95):.2f}%")
    if cases:
        parts.append(f"resolved by the GT {resolved}/{len(cases)} ({100 * resolved / len(cases):.0f}%)")
    parts += [f"{m}m{s:02d}s", f"exit {status}"]
    return "decorval: summary: " + ", ".join(parts)


def _group(cases):
    g = defaultdict(list)
    for c in cases:
        g[(c["envmap"], c["material"], c["theta_deg"])].append(c)
    return g


def rel_error(c) -> float:
    """A case's relative luminance error, NaN where undefined."""
    v = c["error"]["rel"]["luminance"]
    return float("nan") if v is None else v


def gt_noise(c) -> float:
    """A case's GT relative standard error, NaN where undefined."""
    v = c["error"]["gt_rel_stderr"]
    return float("nan") if v is None else v


def by_env_material_theta(cases: list) -> dict:
    """Per (envmap, material, theta): mean rel error over phi, worst phi, mean GT noise, max |z|, SH part,
    largest display code difference, and the phi of the GT-suspect cases (``suspect_phi``)."""
    out = {}
    for key, cs in _group(cases).items():
        rels = np.array([rel_error(c) for c in cs])
        worst = int(np.nanargmax(np.abs(rels))) if np.any(np.isfinite(rels)) else 0
        zs = np.array([c["error"]["z"] if c["error"]["z"] is not None else np.nan for c in cs])
        sh = np.array([c["error"].get("sh_diffuse_rel") if c["error"].get("sh_diffuse_rel") is not None
                       else np.nan for c in cs])
        out[key] = {"mean": float(np.nanmean(rels)) if np.any(np.isfinite(rels)) else float("nan"),
                    "worst": float(rels[worst]), "worst_phi": cs[worst]["phi_deg"],
                    "noise": float(np.nanmean([gt_noise(c) for c in cs])),
                    "max_abs_z": float(np.nanmax(np.abs(zs))) if np.any(np.isfinite(zs)) else float("nan"),
                    "sh": float(np.nanmean(sh)) if np.any(np.isfinite(sh)) else float("nan"),
                    "code": max((c["error"]["display"]["code_diff"] for c in cs if "display" in c["error"]),
                                default=float("nan")),
                    "code_se": float(np.mean([c["error"]["display"]["gt_stderr_code"] for c in cs
                                              if "display" in c["error"]] or [float("nan")])),
                    "suspect_phi": [c["phi_deg"] for c in cs if c.get("gt_suspect")],
                    "n": len(cs)}
    return out
