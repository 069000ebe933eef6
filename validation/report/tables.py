"""Results as CSV tables, one row per case or per sweep point, for spreadsheets and CI scripts (``--csv``).

Built from the results alone, like every page here. ``cases.csv``: the case's key, its GT and real-time
luminance, the relative error with its z and GT noise, the display difference in 8-bit codes, the
suspect flag and the ladder's marginal parts. ``sweep.csv``: each point's settings (one column per
varied knob), its error statistics and measured costs.
"""
from __future__ import annotations

import csv
import io

from realtime_model.tone_mapping import REC709_Y as Y

from ..records.vocabulary import LADDER_CAUSES

CASE_COLUMNS = ("material", "envmap", "theta_deg", "phi_deg", "gt_luminance", "gt_stderr_luminance", "rt_luminance",
                "rel_error", "z", "gt_rel_stderr", "display_code_diff", "gt_suspect")
POINT_COLUMNS = ("mean_rel_error", "p95_rel_error", "max_rel_error", "display_code_diff", "precompute_ms",
                 "shade_ms_per_mpx", "frame_ms", "lut_ms")


def _text(rows: list, header: list) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(["" if v is None else v for v in r] for r in rows)
    return buf.getvalue()


def cases_csv(data: dict) -> str:
    """``cases.csv`` of a run's results: one row per angle case (columns :data:`CASE_COLUMNS`, then
    ``marginal_<step>`` for each ladder step the results hold)."""
    steps = [s for s in LADDER_CAUSES if any(s in c["error"].get("marginal", {}) for c in data["cases"])]
    rows = []
    for c in data["cases"]:
        e = c["error"]
        rt = c["rt"]["rgb"]
        rows.append([c["material"], c["envmap"], c["theta_deg"], c["phi_deg"], c["gt"]["luminance"],
                     c["gt"]["stderr_luminance"], Y[0] * rt[0] + Y[1] * rt[1] + Y[2] * rt[2],
                     e["rel"]["luminance"], e["z"], e["gt_rel_stderr"], e.get("display", {}).get("code_diff"),
                     bool(c.get("gt_suspect", False))] + [e.get("marginal", {}).get(s) for s in steps])
    return _text(rows, list(CASE_COLUMNS) + [f"marginal_{s}" for s in steps])


def sweep_csv(data: dict) -> str:
    """``sweep.csv`` of a sweep's ``sweep.json``: one row per point (its varied settings, then
    :data:`POINT_COLUMNS`)."""
    keys = [k for k, _ in data["vary"]]
    rows = [[p["settings"].get(k) for k in keys] + [p.get(m) for m in POINT_COLUMNS] for p in data["points"]]
    return _text(rows, keys + list(POINT_COLUMNS))
