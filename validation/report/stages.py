"""What each stage costs against the error it removes: per stage of the real-time model, the cases that
ran it, the marginal error of its ladder steps and its measured cost; the stages no case needed are named
as left out."""
from __future__ import annotations

import numpy as np

from ..records.vocabulary import LADDER_LABELS, STAGE_LABELS, STAGE_STEPS
from .page import esc, num, pct, signed_pct

_INTRO = ("<h2>What each stage costs, and the error it removes</h2>"
          "<p>A case runs only the stages its scene needs: no SH for a pure metal, no dual paraboloid or LUT "
          "for a Lambertian material (<code>specular = false</code>), no light code without lights, no LDR path "
          "without <code>ldr.capture</code>. Per stage: the cases that ran it, the error it adds over the exact "
          "reference (the summed marginal errors of its ladder steps: their mean and the 95th percentile of "
          "their |·| over those cases) and its measured cost: its precomputation per frame (the LUT's once per "
          "settings; the LDR capture is not timed) and its own part of the forward pass per million pixels. A stage whose error is small beside its cost is one "
          "to make cheaper; a stage no case ran costs nothing.</p>")


def _stage_errors(cases, stage: str) -> np.ndarray:
    """Per case that ran ``stage`` and has a ladder: the sum of its steps' marginal errors."""
    steps = STAGE_STEPS[stage]
    out = []
    for c in cases:
        marg = c["error"].get("marginal") or {}
        if stage in (c.get("stages") or {}).get("model", ()) and steps and any(s in marg for s in steps):
            out.append(sum(marg.get(s) or 0.0 for s in steps))
    return np.asarray(out, float)


def _row(stage: str, cases, costs: dict) -> str:
    ran = sum(1 for c in cases if stage in (c.get("stages") or {}).get("model", ()))
    if ran == 0:
        return (f"<tr><td class='l'>{STAGE_LABELS[stage]}</td><td>0 of {len(cases)}</td>"
                f"<td colspan=5 class='l'>not needed by this suite: left out</td></tr>")
    err = _stage_errors(cases, stage)
    steps = ", ".join(LADDER_LABELS[s] for s in STAGE_STEPS[stage]) or "(exact in the model)"
    mean = signed_pct(float(err.mean()), digits=1) if err.size else "–"
    p95 = pct(float(np.percentile(np.abs(err), 95))) if err.size else "–"
    cost = costs.get(stage) or {}
    per = " (once per settings)" if cost.get("per") == "settings" else ""
    label = STAGE_LABELS[stage]
    if cost.get("method") == "prefiltered":  # the stage's per-pixel part is the chain's lookup, its per-frame part
        label = "dual paraboloid + prefiltered chain"  # the prefilter too
        per = f" (prefilter {num(cost.get('prefilter_ms'))})"
    return (f"<tr><td class='l'>{label}</td><td>{ran} of {len(cases)}</td>"
            f"<td class='l'>{esc(steps)}</td><td>{mean}</td><td>{p95}</td>"
            f"<td>{num(cost.get('precompute_ms'))}{per}</td><td>{num(cost.get('shade_ms_per_mpx'))}</td></tr>")


def stages_section(data, ctx) -> str | None:
    """The stage table (module docstring), or None for results without stages (before schema version 5)."""
    cases = data["cases"]
    if not any("stages" in c for c in cases):
        return None
    costs = data.get("stage_costs") or {}
    h = [_INTRO, "<table><tr><th class='l'>stage</th><th>cases that ran it</th><th class='l'>its ladder steps</th>"
         "<th>mean error added</th><th>p95 |error| added</th><th>precompute (ms)</th>"
         "<th>forward (ms / Mpx)</th></tr>"]
    h += [_row(stage, cases, costs) for stage in STAGE_STEPS]
    h.append("</table>")
    bsdfs = sorted({(c.get("stages") or {}).get("gt_bsdf") for c in cases} - {None})
    h.append(f"<p class='small'>GT BSDFs of these cases: {', '.join(f'<code>{esc(b)}</code>' for b in bsdfs)} "
             f"(Mitsuba's <code>diffuse</code> for a Lambertian material: exact, and cheaper than the model's "
             f"<code>decor_ggx</code> plugin).</p>")
    return "\n".join(h)
