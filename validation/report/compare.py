"""The gate's diff page, ``compare.html``: from the record of :func:`validation.analysis.gate.compare_runs` only.

Top to bottom: the verdict and its counts; what changed besides the numbers (settings, versions, the
suite file); the cases and images that changed, the worst first, with both values, their noise, z
against Holm's level and the ladder step whose marginal error moved most; the minimum detectable
change per material and theta (what the gate can and cannot see); the closest calls among the
unchanged cases.
"""
from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from ..analysis.gate import VERDICTS
from ..io.files import atomic_write
from ..records.vocabulary import LADDER_LABELS
from .page import esc, html_page, num, signed_pct

#: Row background of each verdict.
VERDICT_STYLE = {"missing": "background:#f4c7c3", "regressed": "background:#f4c7c3", "changed": "background:#fff3cd",
                 "gt_changed": "background:#e8e8f4", "improved": "background:#d4edda", "added": "background:#eef",
                 "unchanged": ""}
#: How many of the closest unchanged calls are listed.
CLOSEST = 10


def image_loader(results_dir):
    """A function of an image record returning its arrays (``gt``, ``rt``, ``gt_stderr``) from ``results_dir``,
    or a one-line reason when a file is missing or unreadable. A file outside ``results_dir`` or a GT that is
    not finite is bad input (:class:`~validation.io.errors.InputError`)."""
    from ..io.errors import InputError, shown
    from ..io.exr import read_exr_rgb
    from ..io.files import inside
    root = Path(results_dir)

    def load(image: dict):
        files = image.get("files") or {}
        out = {}
        for k in ("gt", "rt", "gt_stderr"):
            if k not in files:
                return f"no {k} file in the record"
            p = inside(root, files[k])
            if p is None:
                raise InputError(f"{root}: image file {shown(files[k])}: not a file inside the run's directory")
            try:
                out[k] = read_exr_rgb(p)
            except InputError as exc:
                return str(exc)
            if k != "rt" and not np.all(np.isfinite(out[k])):
                raise InputError(f"{p}: {int(np.count_nonzero(~np.isfinite(out[k])))} NaN or infinite values: "
                                 f"not a GT the gate can read")
        return out
    return load


def _sort_key(row):
    """Worst first: by verdict, then a regression by how much its |error| grew, anything else by |z|."""
    t = row.get("test") or {}
    z = t.get("z") if row["kind"] == "case" else (t.get("max_abs_z") or 0.0)
    grew = t.get("worsening") or 0.0
    return (VERDICTS.index(row["verdict"]), -grew if row["verdict"] == "regressed" else -abs(z or 0.0))


def _p(p: float) -> str:
    return "< 1e-300" if p == 0 else f"{p:.2g}"


def _case_row(r: dict) -> str:
    t = r.get("test") or {}
    style = VERDICT_STYLE[r["verdict"]]
    if t.get("difference") is None:
        return f"<tr style='{style}'><td class=l>{esc(r['verdict'])}</td><td class=l>{esc(r['label'])}</td>" + \
            "<td colspan=7 class=l>" + esc(r.get("reason", "not in both runs")) + "</td></tr>"
    b, c = t["baseline"], t["current"]
    lad = t.get("ladder")
    lad_txt = f"{esc(LADDER_LABELS.get(lad['step'], lad['step']))} {signed_pct(lad['shift'], 3)}" if lad else "none"
    return (f"<tr style='{style}'><td class=l>{esc(r['verdict'])}</td><td class=l>{esc(r['label'])}</td>"
            f"<td>{signed_pct(b['rel_error'], 3)} ± {100 * b['stderr']:.3f}%</td>"
            f"<td>{signed_pct(c['rel_error'], 3)} ± {100 * c['stderr']:.3f}%</td>"
            f"<td>{signed_pct(t['difference'], 3)}</td><td>{t['z']:+.2f}</td>"
            f"<td>{_p(t['p'])} / {t['level']:.2g}</td><td>{signed_pct(t['worsening'], 3)}</td>"
            f"<td class=l>{lad_txt}{'' if t['same_gt'] else ' <span class=small>(new GT)</span>'}</td></tr>")


def _image_row(r: dict) -> str:
    t = r.get("test") or {}
    style = VERDICT_STYLE[r["verdict"]]
    if "failing_pixels" not in t:
        return (f"<tr style='{style}'><td class=l>{esc(r['verdict'])}</td><td class=l>{esc(r['label'])}</td>"
                f"<td colspan=5 class=l>{esc(r.get('reason', 'not in both runs'))}</td></tr>")
    return (f"<tr style='{style}'><td class=l>{esc(r['verdict'])}</td><td class=l>{esc(r['label'])}</td>"
            f"<td>{100 * t['baseline']['mean_abs_rel']:.3f}%</td><td>{100 * t['current']['mean_abs_rel']:.3f}%</td>"
            f"<td>{t['failing_pixels']} / {t['pixels']} ({100 * t['failing_fraction']:.2f}%)</td>"
            f"<td>{num(t['max_abs_z'])}</td><td>{_p(t['p'])} / {t['level']:.2g}</td></tr>")


CASE_HEAD = ("<tr><th class=l>verdict</th><th class=l>case</th><th>baseline error ± GT noise</th>"
             "<th>current error ± GT noise</th><th>difference</th><th>z</th><th>p / Holm level</th>"
             "<th>|error| change</th><th class=l>ladder step moved most</th></tr>")
IMAGE_HEAD = ("<tr><th class=l>verdict</th><th class=l>image</th><th>baseline mean |rel|</th>"
              "<th>current mean |rel|</th><th>failing pixels</th><th>largest pixel |z|</th>"
              "<th>p / Holm level</th></tr>")


def mdc_table(rows: list) -> str:
    """Minimum detectable change per material and theta: the median and largest over env maps and phi."""
    g = defaultdict(list)
    for r in rows:
        t = r.get("test") or {}
        if r["kind"] == "case" and t.get("mdc") is not None:
            g[(r["key"]["material"], r["key"]["theta_deg"])].append(t["mdc"])
    if not g:
        return ""
    mats = sorted({m for m, _ in g})
    thetas = sorted({th for _, th in g})
    head = "<tr><th class=l>material</th>" + "".join(f"<th>θ={th:g}°</th>" for th in thetas) + "</tr>"
    body = []
    for m in mats:
        cells = []
        for th in thetas:
            v = g.get((m, th))
            cells.append("<td>n/a</td>" if not v else f"<td>{100 * float(np.median(v)):.3f}% "
                         f"<span class=small>(≤ {100 * max(v):.3f}%)</span></td>")
        body.append(f"<tr><td class=l>{esc(m)}</td>{''.join(cells)}</tr>")
    return ("<h2 id=mdc>What the gate can see</h2><p>The smallest change of a case's relative error that the gate "
            "calls a regression when the two runs have independent GT renders at the suite's samples: the strictest "
            "Holm level's z times the noise of the difference, plus the tolerance (median over env maps and φ, the "
            "largest in brackets). When both runs share the GT renders (the same seeds and samples, or the GT "
            "cache), their noise cancels and the gate sees every change above the tolerance.</p>"
            f"<table>{head}{''.join(body)}</table>")


def compare_page(record: dict) -> str:
    """The HTML of ``compare.html`` (module docstring)."""
    n = record["counts"]
    rules = record["rules"]
    verdict = "passed" if record["passed"] else "FAILED"
    b, c = record.get("baseline", {}), record.get("current", {})
    z = record["max_abs_z"]
    per_material = ", ".join(f"{k} {v:g}" for k, v in rules["materials"].items())
    head = [f"<h1>decorval gate: {esc(c.get('suite', ''))}: {verdict}</h1>",
            f"<p style='{VERDICT_STYLE['regressed'] if not record['passed'] else VERDICT_STYLE['improved']};"
            f"padding:6px 10px'><b>{n['regressed']} regressed, {n['missing']} missing</b>; {n['improved']} improved, "
            f"{n['changed']} changed within the tolerance, {n['gt_changed']} changed with the GT only (same real-time "
            f"value), {n['unchanged']} unchanged, {n['added']} added.</p>",
            f"<p class=small>Baseline {esc(b.get('path', ''))} (finished {esc(str(b.get('finished')))}); current "
            f"{esc(c.get('path', ''))} (finished {esc(str(c.get('finished')))}). {record['tests']} tests, "
            f"Holm-corrected to a false-alarm rate of {rules['alpha']:g} for the whole suite (strictest |z| "
            f"{num(record['z_first_level'])}); tolerance {rules['tolerance_pp']:g} percentage points of |relative "
            f"error|{' (per material: ' + esc(per_material) + ')' if per_material else ''}"
            f"; an image counts when more than {100 * rules['pixel_fraction']:g}% of its pixels fail. Largest |z| of "
            f"an angle case: {num(z)}.</p>"]
    notes = record.get("notes", [])
    if notes:
        rows = "".join(f"<tr><td class=l>{esc(x['what'])}</td><td class=l>{esc(x['key'])}</td>"
                       f"<td class=l style='word-break:break-all'>{esc(repr(x['baseline']))}</td>"
                       f"<td class=l style='word-break:break-all'>{esc(repr(x['current']))}</td></tr>" for x in notes)
        head.append("<h2>Changed besides the numbers</h2><table><tr><th class=l>what</th><th class=l>key</th>"
                    f"<th class=l>baseline</th><th class=l>current</th></tr>{rows}</table>")
    cases = sorted([r for r in record["rows"] if r["kind"] == "case"], key=_sort_key)
    images = sorted([r for r in record["rows"] if r["kind"] == "image"], key=_sort_key)
    moved = [r for r in cases if r["verdict"] != "unchanged"]
    sections = head
    sections.append("<h2>Angle cases that changed</h2>" + (
        f"<table>{CASE_HEAD}{''.join(_case_row(r) for r in moved)}</table>" if moved else "<p>None.</p>"))
    if images:
        sections.append(f"<h2>Image cases</h2><table>{IMAGE_HEAD}{''.join(_image_row(r) for r in images)}</table>")
    sections.append(mdc_table(record["rows"]))
    close = [r for r in cases if r["verdict"] == "unchanged" and (r.get("test") or {}).get("z") is not None]
    close = sorted(close, key=lambda r: -abs(r["test"]["z"]))[:CLOSEST]
    if close:
        sections.append("<h2>Closest calls among the unchanged</h2><p class=small>The largest |z| of the cases the "
                        "gate kept: noise alone should leave them below the strictest level.</p>"
                        f"<table>{CASE_HEAD}{''.join(_case_row(r) for r in close)}</table>")
    return html_page(f"decorval gate: {c.get('suite', '')}: {verdict}", sections)


def gate_banner(data: dict, results_dir) -> str | None:
    """The run report's line on its gate: the verdict and a link to ``compare.html``, when ``compare.json``
    beside the results is the gate of this very run (the same finish time), else None."""
    from ..io.files import read_input
    from ..records.compare import compare_error
    p = Path(results_dir) / "compare.json"
    if not p.exists():
        return None
    try:
        record = json.loads(read_input(p, "gate record", 1 << 28))
    except (OSError, ValueError, RecursionError):  # (InputError is a ValueError)
        return None
    if not isinstance(record, dict) or compare_error(record) is not None:
        return None
    if record.get("kind") != "compare" or record["current"].get("finished") != data.get("finished"):
        return None
    n = record["counts"]
    style = VERDICT_STYLE["improved" if record["passed"] else "regressed"]
    return (f"<p style='{style};padding:6px 10px'>Regression gate against <code>{esc(record['baseline']['path'])}"
            f"</code>: <b>{'passed' if record['passed'] else 'FAILED'}</b>, {n['regressed']} regressed, {n['missing']} "
            f"missing, {n['improved']} improved, {n['changed']} changed within the tolerance. "
            f"<a href='compare.html'>The diff</a>.</p>")


def build_compare_report(record: dict, path) -> Path:
    """Write ``compare.html`` of a gate record; returns its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, compare_page(record).encode("utf-8", errors="replace"))
    return path
