"""Is the GT right? The exact reference against GT over the run, the GT-suspect cases, and the GT's
footprint on the table with what the lights do across it."""
from __future__ import annotations

from ..analysis.gt_check import gt_check_summary
from .ladder import exact_z_text
from .page import esc


def suspect_banner(data) -> str | None:
    """A warning at the top of the page naming the GT-suspect cases, or None when there are none."""
    suspect = gt_check_summary(data["cases"])["suspect"]
    if not suspect:
        return None
    return (f"<p class='warn'><b>{len(suspect)} GT-suspect cases</b>: GT and the exact reference disagree "
            f"beyond noise in two independent checks, so their errors are not the shader's (hatched grey in "
            f"the tables below): {esc('; '.join(suspect))}.</p>")


def gt_check_section(data, ctx) -> str | None:
    """The GT's check against the exact reference and its footprint (None when the run has neither)."""
    chk = gt_check_summary(data["cases"])
    gs = data.get("gt_settings", {})
    if not chk["cases"] and "footprint_m" not in gs:
        return None
    h = ["<h2 id='gt-check'>Is the GT right? Exact reference against GT</h2>"]
    if chk["cases"]:
        h.append(f"<p>Every case with the ladder or <code>cross_check</code> has an exact reference at the patch "
                 f"centre: float64 quadrature of the diffuse term and of the punctual lights, MIS Monte Carlo of "
                 f"the specular term. {exact_z_text(data['cases'])}</p>")
        h.append(f"<p><b>{len(chk['suspect'])} GT-suspect cases</b>" + (" (named above)." if chk["suspect"] else ".")
                 + "</p>")
    else:
        h.append("<p>This run has no exact reference (ladder and <code>cross_check</code> off): its GT is "
                 "not checked.</p>")
    if "footprint_m" in gs:
        fp = [c["footprint"] for c in data["cases"] if c.get("footprint")]
        worst = max((f["light_spread"] for f in fp), default=None)
        h.append(f"<p>GT footprint: {esc(gs['camera'])}. " + (
            f"Across it the lights' radiance varies by at most {worst:.3g} (luminance, max − min) in the "
            f"{len(fp)} cases with lights; {len(chk['footprint_exceeded'])} exceed "
            f"{chk['footprint_tolerance']:g}× their GT standard error"
            + (f": {esc('; '.join(chk['footprint_exceeded']))}" if chk["footprint_exceeded"] else "") + "."
            if fp else "No case has punctual lights.") + "</p>")
    else:
        h.append("<p class='small'>The GT of this run (schema version before 3) imaged a strip of the table "
                 "1/cos θ long along the view: with lights at grazing views it is not the patch-centre value.</p>")
    return "\n".join(h)
