"""Is the GT right? The exact reference against GT over the run, the GT-suspect cases, and the GT's
footprint on the table with what the lights do across it."""
from __future__ import annotations

import numpy as np

from ..analysis.gt_check import exact_check, gt_check_summary
from ..analysis.multiple_tests import two_sided_p
from ..analysis.noise import max_abs_z_of_noise
from ..analysis.scoring import Z_RESOLVED
from .page import esc


def _exact_checks(cases) -> list:
    """(case, its check of the GT: :func:`validation.analysis.gt_check.exact_check`) for every case with a z."""
    return [(c, ch) for c in cases for ch in (exact_check(c),) if ch is not None and ch["z"] is not None]


def confirm_text(ex) -> str:
    """What noise alone explains of the exact reference's |z| > 3, and the independent second checks of those
    cases; ``ex`` as :func:`_exact_checks` gives it."""
    zs = [ch["z"] for _, ch in ex]
    if not any(abs(z) > Z_RESOLVED for z in zs):
        return ""
    rows = "; ".join(f"{esc(c['material'])} / {esc(c['envmap'])} θ={c['theta_deg']:g}° "
                     f"φ={c['phi_deg']:g}°: z = {ch['z']:+.2f}, independent check z = "
                     + (f"{ch['confirm_z']:+.2f}" if ch["confirm_z"] is not None else "n/a")
                     + (" <b>(GT-suspect)</b>" if c.get("gt_suspect") else "")
                     for c, ch in ex if abs(ch["z"]) > Z_RESOLVED)
    factors = {round(c["exact"]["confirm"]["spp"] / c["gt"]["spp"]) for c, ch in ex
               if ch["confirm_z"] is not None and c.get("exact", {}).get("confirm", {}).get("spp") and c["gt"].get("spp")}
    more = f"{factors.pop()}× the GT samples" if len(factors) == 1 else "more GT samples"
    z3 = f"{Z_RESOLVED:g}"
    return (f" Noise alone puts {two_sided_p(Z_RESOLVED) * len(zs):.1f} of {len(zs)} cases beyond |z| = {z3} on "
            f"average, and the largest |z| below {max_abs_z_of_noise(len(zs)):.2f} with 95 % probability. Cases "
            f"beyond {z3}, checked again with new GT and Monte Carlo seeds and {more} (a bias would persist): {rows}.")


def exact_z_text(cases) -> str:
    """One sentence on how the exact reference agrees with GT over ``cases`` (empty when none has one)."""
    ex = _exact_checks(cases)
    zs = [ch["z"] for _, ch in ex]
    if not zs:
        return ""
    n3 = sum(abs(z) > Z_RESOLVED for z in zs)
    return (f"The exact reference against GT: mean z {np.mean(zs):+.2f}, spread (standard deviation) "
            f"{np.std(zs, ddof=1) if len(zs) > 1 else 0.0:.2f}, max |z| = {max(np.abs(zs)):.2f} over {len(zs)} "
            f"cases, {n3} with |z| &gt; {Z_RESOLVED:g} (z = difference / combined standard error).{confirm_text(ex)}")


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
