"""The model error: the real-time material model's GT against Mitsuba's physically based BSDFs, beside
the approximation error and the total, and Schlick's Fresnel against the exact one at grazing views."""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from ..records.vocabulary import MODEL_ERROR_CAUSES
from .page import cell_color, esc, signed_pct, theta_headers

#: The Fresnel table's last column averages the model error of the cases from this view zenith on.
GRAZING_FROM_DEG = 80.0
#: The rows of the model error table: (key, label).
ERROR_ROWS = (("model", "model (vs physics)"), ("approx", "approximation (vs model)"), ("total", "total (vs physics)"))

INTRO = ("<p>The same case rendered with Mitsuba's physically based BSDFs (exact Fresnel): "
         "<code>roughplastic</code> for dielectrics (a GGX coating of index 1.5 over the base colour), "
         "<code>roughconductor</code> with measured optical constants for metals, a <code>blendbsdf</code> of both "
         "for 0 &lt; metallic &lt; 1 (<code>validation/gt/physical.py</code>). <b>Model error</b> = the real-time "
         "material model under exact lighting (its GT) against physics; <b>approximation error</b> = the real-time "
         "pipeline against the model's GT (the tables above); <b>total</b> = real-time against physics. "
         "Cell: mean over env maps and φ; below, the largest |z| of the model error and its dominant cause where "
         "the model defines one, computed from the model's own terms (<code>physical.causes</code>: the diffuse "
         "lobe without (1 − F), Schlick's Fresnel against the exact one at the mirror direction).</p>")


def _nan(v) -> float:
    return float("nan") if v is None else v


def _errors(cs) -> dict:
    """Per (material, theta): the model, approximation and total errors and |z| of the model error."""
    acc = defaultdict(lambda: defaultdict(list))
    for c in cs:
        d, p = acc[(c["material"], c["theta_deg"])], c["physical"]
        d["model"].append(_nan(p["model_error"]["rel"]))
        d["approx"].append(_nan(c["error"]["rel"]["luminance"]))
        d["total"].append(_nan(p["total_error"]["rel"]))
        d["z"].append(abs(_nan(p["model_error"]["z"])))
        for cause in MODEL_ERROR_CAUSES:
            d[cause].append(_nan((p.get("causes") or {}).get(cause)))
    return acc


def dominant_cause(d) -> str:
    """The model error's largest part that the model defines (``physical.causes``), in words: "mostly" when it
    explains at least half of the error, with the same sign; "" when the results hold no causes."""
    err = float(np.nanmean(d["model"])) if np.any(np.isfinite(d["model"])) else float("nan")
    parts = {c: float(np.nanmean(d[c])) for c in MODEL_ERROR_CAUSES if np.any(np.isfinite(d.get(c, [])))}
    if not parts or not np.isfinite(err):
        return ""
    cause, v = max(parts.items(), key=lambda kv: abs(kv[1]))
    if abs(v) >= 0.5 * abs(err) and v * err > 0:
        return f"mostly {MODEL_ERROR_CAUSES[cause]} ({signed_pct(v, digits=1)})"
    return f"no single defined cause (largest: {MODEL_ERROR_CAUSES[cause]}, {signed_pct(v, digits=1)})"


def _error_cell(d, key) -> str:
    if not d:
        return "<td>–</td>"
    v = float(np.nanmean(d[key])) if np.any(np.isfinite(d[key])) else float("nan")
    extra = (f"<br><span class='small'>max|z| {np.nanmax(d['z']):.1f}</span>"
             if key == "model" and np.any(np.isfinite(d["z"])) else "")
    cause = dominant_cause(d) if key == "model" else ""
    if cause:
        extra += f"<br><span class='small'>{esc(cause)}</span>"
    return f"<td style='background:{cell_color(v)}'>{signed_pct(v, digits=1)}{extra}</td>"


def _error_table(cs, pm, thetas) -> list:
    acc = _errors(cs)
    h = ["<table><tr><th class='l'>material</th><th class='l'>error</th>"]
    h += theta_headers(thetas)
    h.append("</tr>")
    for m in pm:
        for i, (key, label) in enumerate(ERROR_ROWS):
            h.append("<tr>" + (f"<td class='l' rowspan={len(ERROR_ROWS)}><b>{esc(m)}</b></td>" if i == 0 else "")
                     + f"<td class='l'>{label}</td>")
            h += [_error_cell(acc.get((m, t)), key) for t in thetas]
            h.append("</tr>")
    h.append("</table>")
    return h


def _fresnel_table(cs, pm) -> list:
    """Schlick / exact Fresnel luminance at the recorded grazing views, and the measured model error there.

    Results of schema version 1 hold no Fresnel rows: the table is then left out, with a line saying so.
    """
    if any("fresnel_grazing" not in c["physical"] for c in cs):
        return ["<p class='small'>Fresnel at grazing angles: not in these results (written before schema "
                "version 2); rerun the suite for the Schlick-against-exact table.</p>"]
    grazing = [r["theta_deg"] for r in cs[0]["physical"]["fresnel_grazing"]]
    h = ["<h3>Fresnel at grazing angles: Schlick against exact</h3>"
         "<p>Luminance of the Fresnel reflectance at the view angle of the model's F0 "
         "(Schlick 1994) and of the exact dielectric / conductor Fresnel of the physical counterpart, and the "
         f"measured model error of the cases at θ ≥ {GRAZING_FROM_DEG:g}°.</p>"
         "<table><tr><th class='l'>material</th>"]
    h += theta_headers(grazing, "<br>Schlick / exact")
    h.append(f"<th>model error, cases θ ≥ {GRAZING_FROM_DEG:g}°</th></tr>")
    for m in pm:
        rows = next(c for c in cs if c["material"] == m)["physical"]["fresnel_grazing"]
        h.append(f"<tr><td class='l'><b>{esc(m)}</b></td>")
        h += [f"<td>{r['schlick']:.3f} / {r['exact']:.3f}</td>" for r in rows]
        g = [c["physical"]["model_error"]["rel"] for c in cs if c["material"] == m
             and c["theta_deg"] >= GRAZING_FROM_DEG and c["physical"]["model_error"]["rel"] is not None]
        h.append(f"<td>{signed_pct(float(np.mean(g)), digits=1)} ({len(g)} cases)</td></tr>" if g
                 else "<td>–</td></tr>")
    h.append("</table>")
    return h


def physical_section(data, ctx) -> str | None:
    """Model error (model GT vs physical GT) beside the approximation error, and Fresnel at grazing."""
    cs = [c for c in data["cases"] if "physical" in c]
    if not cs:
        return None
    pm = list(dict.fromkeys(c["material"] for c in cs))
    missing = [m for m in ctx.mats if m not in pm]
    h = ["<h2>Model error: the material model against physics</h2>", INTRO]
    if missing:
        h.append(f"<p class='small'>No physical counterpart (a metal needs <code>physical.conductor</code>): "
                 f"{esc(', '.join(missing))}.</p>")
    h += _error_table(cs, pm, ctx.thetas)
    h += _fresnel_table(cs, pm)
    return "\n".join(h)
