"""Where the error comes from: the approximation ladder's marginal errors per material and view, its
error budget plot, and the error the LDR camera path adds."""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from ..analysis.ladder import ladder_summary
from ..records.vocabulary import LADDER_LABELS, LADDER_STEPS, SHADER_STEPS
from .page import cell_color, esc, figure_png, img, panel_grid, pct, signed_pct, theta_headers

#: The steps after GT, in the order they add their approximations.
LADDER_ORDER = tuple(s for s in LADDER_STEPS if s != "gt")
#: Bar colours of the shader's steps in the error budget plot.
STEP_COLORS = {"exact": "0.7", "sh_diffuse": "tab:green", "dp_filtered": "tab:orange", "split_sum": "tab:red",
               "prefiltered_storage": "tab:brown", "lut_storage": "tab:purple"}


def _intro(cases) -> list:
    return ["<h2>Where the error comes from: the approximation ladder</h2>",
            "<p>Each step adds one approximation, from GT through an exact reference (MIS Monte Carlo from the "
            "equirect map + exact diffuse + exact punctual lights) to the full real-time model; a step's "
            "<i>marginal</i> error is the change of the relative luminance error it causes. How the exact "
            "reference agrees with GT is in <a href='#gt-check'>Is the GT right?</a> below.</p>",
            "<p class='small'>Cell: mean marginal error over env maps and φ, and in brackets its share of the summed "
            "|marginal| errors of the shader's approximations (the exact step and the LDR capture excluded; the "
            "capture has its own table below).</p>"]


def _step_cell(d: dict, st: str) -> str:
    if st not in d:
        return "<td>–</td>"
    tot = sum(v[1] for k, v in d.items() if k in SHADER_STEPS) or float("nan")
    share = f" ({100 * d[st][1] / tot:.0f}%)" if st in SHADER_STEPS else ""
    return f"<td style='background:{cell_color(d[st][0])}'>{signed_pct(d[st][0], digits=1)}{share}</td>"


def _table(lad, mats, thetas) -> list:
    h = ["<table><tr><th class='l'>material</th><th class='l'>step</th>"]
    h += theta_headers(thetas)
    h.append("</tr>")
    for m in mats:
        steps = [st for st in LADDER_ORDER if any(st in lad.get((m, t), {}) for t in thetas)]
        for i, st in enumerate(steps):
            h.append("<tr>" + (f"<td class='l' rowspan={len(steps)}><b>{esc(m)}</b></td>" if i == 0 else "")
                     + f"<td class='l'>{LADDER_LABELS[st]}</td>")
            h += [_step_cell(lad.get((m, t), {}), st) for t in thetas]
            h.append("</tr>")
    h.append("</table>")
    return h


def _plot(lad, mats, thetas) -> str:
    """Stacked mean |marginal| of the shader's steps per view zenith, one panel per material (base64 PNG)."""
    fig, axes = panel_grid(len(mats), 4.6, 3.2)
    x = np.arange(len(thetas))
    for k, (ax, m) in enumerate(zip(axes, mats)):
        bottom = np.zeros(len(thetas))
        for st in SHADER_STEPS:
            v = np.array([100 * lad.get((m, t), {}).get(st, (0.0, 0.0))[1] for t in thetas])
            if np.any(v):
                ax.bar(x, v, bottom=bottom, color=STEP_COLORS[st], label=LADDER_LABELS[st], width=0.7)
                bottom += v
        ax.set_xticks(x, [f"{t:g}" for t in thetas])
        ax.set_xlabel("view zenith θ_o (deg)")
        ax.set_ylabel("mean |marginal error| (%)")
        ax.set_title(m, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        if k == 0:
            ax.legend(fontsize=7)
    fig.suptitle("Error budget per shader approximation (mean |marginal| over env maps and φ)", fontsize=11)
    fig.tight_layout()
    return figure_png(fig)


def ladder_section(data, ctx) -> str | None:
    """The ladder's marginal errors per material, step and view zenith, their budget plot and the LDR table."""
    lad = ladder_summary(data["cases"])
    if not lad:
        return None
    h = _intro(data["cases"]) + _table(lad, ctx.mats, ctx.thetas)
    h.append(img("ladder", _plot(lad, ctx.mats, ctx.thetas)))
    h += _ldr_table(data, ctx.mats)
    return "\n".join(h)


def _ldr_intro(ld: dict) -> list:
    return ["<h3>LDR capture: the error of lighting from the 360° camera instead of the HDR map</h3>",
            f"<p>The map is exposed (key metering to middle grey, {ld.get('exposure_ev', 0):+g} EV), clipped, "
            f"sRGB-encoded and quantised to {ld.get('bits', 8)} bits, then boosted back with the inverse tone "
            f"mapping <code>{esc(str(ld.get('itmo')))}</code> (α = {ld.get('boost')}, n = {ld.get('exponent')}, "
            f"β = {ld.get('base')}); the same shader lights the decor with it. Cell: mean marginal error of the "
            f"<code>ldr_capture</code> step over θ and φ, and its range.</p>"]


def _ldr_cell(v) -> str:
    if not v:
        return "<td>–</td>"
    mean = float(np.mean(v))
    return (f"<td style='background:{cell_color(mean)}'>{signed_pct(mean, digits=1)}"
            f"<br><span class='small'>{signed_pct(min(v), digits=1)} … {signed_pct(max(v), digits=1)}</span></td>")


def _ldr_table(data, mats) -> list:
    """The error the LDR camera path adds, per env map x material (mean over theta and phi)."""
    acc = defaultdict(list)
    for c in data["cases"]:
        v = (c["error"].get("marginal") or {}).get("ldr_capture")
        if v is not None:
            acc[(c["envmap"], c["material"])].append(v)
    if not acc:
        return []
    info = {em["name"]: em.get("ldr_capture") or {} for em in data["envmaps"]}
    h = _ldr_intro(data["settings"].get("ldr", {}))
    h.append("<table><tr><th class='l'>env map</th><th>exposure k</th><th>clipped (of 4π)</th><th>power kept</th>")
    h += [f"<th>{esc(m)}</th>" for m in mats]
    h.append("</tr>")
    for e in dict.fromkeys(e for e, _ in acc):
        st = info.get(e, {})
        h.append(f"<tr><td class='l'><code>{esc(e)}</code></td><td>{st.get('exposure', float('nan')):.3g}</td>"
                 f"<td>{pct(st.get('clipped_fraction'))}</td><td>{pct(st.get('power_kept'))}</td>")
        h += [_ldr_cell(acc.get((e, m))) for m in mats]
        h.append("</tr>")
    h.append("</table>")
    return h
