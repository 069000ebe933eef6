"""The accuracy of the angle cases: per env map a table material x view zenith, the error against the
view angle, and real-time against GT luminance."""
from __future__ import annotations

import math

import numpy as np
import matplotlib.pyplot as plt
import matplotlib.ticker

from realtime_model.tone_mapping import luminance

from ..analysis.scoring import Z_RESOLVED
from ..analysis.summary import rel_error
from .page import cell_color, esc, figure_png, img, panel_grid, scale_legend, signed_pct, theta_headers

#: What a cell of the accuracy tables holds.
CELL_LEGEND = (
    "<p class='small'>Relative error = (real-time − GT) / GT of Rec.709 luminance. "
    "Each cell: mean over φ; below it the worst φ and, as ±σ, the GT relative standard error "
    "(mean over φ), the largest |z| and the part of the mean error due to the SH diffuse term "
    "(against the exact irradiance of the plane; the rest is the specular split sum), and the largest "
    "display-referred difference over φ in 8-bit sRGB code values after the same tone mapping of GT and "
    "real-time values (below 0.5 an 8-bit display shows the same colour; settings <code>display.*</code>). "
    "Colour: |mean error| on a log scale, 0.1 %, 1 %, 10 % and 100 % equally spaced, orange where the "
    "real-time value is above the GT and purple below (colour-blind safe); grey: within "
    f"{Z_RESOLVED:g}σ of the GT noise (not resolved by the GT); "
    "grey and hatched: a cell with a GT-suspect case (GT and exact reference disagree beyond noise in two "
    "independent checks), whose error is not the shader's until the GT is fixed.</p>")
#: Background of a cell holding a GT-suspect case: neutral and hatched, never an error colour.
SUSPECT_STYLE = "background:repeating-linear-gradient(45deg,#d8d8d8 0 6px,#c4c4c4 6px 12px)"
#: Ticks of the error axis (percent), linear within ±10 % and logarithmic beyond.
ERROR_TICKS = (-1000, -300, -100, -30, -10, -5, 0, 5, 10, 30, 100, 300, 1000)


def _cell(s) -> str:
    if s is None:
        return "<td>–</td>"
    sus = s.get("suspect_phi") or []
    style = SUSPECT_STYLE if sus else f"background:{cell_color(s['mean'], s['noise'])}"
    flag = (f"<span class='suspect'>GT-suspect @φ={', '.join(f'{p:g}°' for p in sus)}</span><br>" if sus else "")
    return (f"<td style='{style}'>{flag}<b>{signed_pct(s['mean'])}</b>"
            f"<br><span class='small'>worst {signed_pct(s['worst'])} @φ={s['worst_phi']:g}°"
            f"<br>±{100 * s['noise']:.2f}% GT σ, max|z|={s['max_abs_z']:.1f}"
            f"<br>SH diffuse part {signed_pct(s['sh'], digits=1)}"
            + (f"<br>display Δ ≤ {s['code']:.1f} codes (GT σ {s['code_se']:.2f})"
               if math.isfinite(s["code"]) else "") + "</span></td>")


def env_tables(data, ctx) -> str | None:
    """Per env map: mean relative error per material and view zenith, with worst φ, noise and SH part."""
    if not data["cases"]:
        return None
    h = [CELL_LEGEND, scale_legend()]
    for e in ctx.envs:
        h.append(f"<h2>Env map <code>{esc(e)}</code>: error by material and view zenith θ</h2>"
                 "<table><tr><th class='l'>material</th>")
        h += theta_headers(ctx.thetas)
        h.append("</tr>")
        for m in ctx.mats:
            mp = next(c["material_params"] for c in data["cases"] if c["material"] == m)
            h.append(f"<tr><td class='l'><b>{esc(m)}</b><br><span class='small'>c={mp['base_color']}, "
                     f"r={mp['roughness']:g}, m={mp['metallic']:g}</span></td>")
            h += [_cell(ctx.summary.get((e, m, t))) for t in ctx.thetas]
            h.append("</tr>")
        h.append("</table>")
    return "\n".join(h)


def _error_panel(ax, data, ctx, m, colors) -> None:
    """One material's error against theta: mean per env map, each phi, and the GT noise band."""
    summary = ctx.summary
    for j, e in enumerate(ctx.envs):
        th = [t for t in ctx.thetas if (e, m, t) in summary]
        if not th:
            continue
        ax.plot(th, [100 * summary[(e, m, t)]["mean"] for t in th], "-o", color=colors[j % len(colors)],
                label=e, ms=4)
        pts = [(c["theta_deg"], 100 * rel_error(c)) for c in data["cases"] if c["envmap"] == e and c["material"] == m]
        if pts:
            ax.plot(*zip(*pts), ".", color=colors[j % len(colors)], alpha=0.35, ms=5)
    th_n = [t for t in ctx.thetas if any((e, m, t) in summary for e in ctx.envs)]
    if th_n:
        nz = [100 * Z_RESOLVED * max(summary[(e, m, t)]["noise"] for e in ctx.envs if (e, m, t) in summary) for t in th_n]
        ax.fill_between(th_n, [-z for z in nz], nz, color="0.6", alpha=0.3, lw=0, label=f"±{Z_RESOLVED:g}σ GT noise")
    ax.axhline(0, color="k", lw=0.6)
    for ref in (-5, 5):
        ax.axhline(ref, color="0.5", lw=0.5, ls=":")
    ax.set_yscale("symlog", linthresh=10.0)  # linear within ±10 %, logarithmic beyond
    lo, hi = ax.get_ylim()
    ax.set_yticks([t for t in ERROR_TICKS if lo <= t <= hi])
    ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:+g}" if v else "0"))
    ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_title(m, fontsize=10)
    ax.set_xlabel("view zenith θ_o (deg)")
    ax.set_ylabel("luminance error (%)")
    ax.grid(alpha=0.3)


def error_plot(data, ctx) -> str | None:
    """Relative luminance error against view zenith, one panel per material."""
    if not data["cases"]:
        return None
    fig, axes = panel_grid(len(ctx.mats), 4.6, 3.4)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (ax, m) in enumerate(zip(axes, ctx.mats)):
        _error_panel(ax, data, ctx, m, colors)
        if k == 0:
            ax.legend(fontsize=7)
    fig.suptitle("Real-time vs GT: relative luminance error vs view angle\n(line: mean over φ, dots: each φ; "
                 "axis linear within ±10 %, logarithmic beyond; dotted: ±5 %)", fontsize=11)
    fig.tight_layout()
    return "\n".join(["<h2>Error versus view angle</h2>", img("error vs theta", figure_png(fig))])


def absolute_plot(data, ctx) -> str | None:
    """GT against real-time luminance per case, log-log, one colour per material."""
    cases = data["cases"]
    if not cases:
        return None
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, m in enumerate(ctx.mats):
        cs = [c for c in cases if c["material"] == m]
        gt = np.array([c["gt"]["luminance"] for c in cs])
        rt = np.array([luminance(c["rt"]["rgb"]) for c in cs])
        se = np.array([c["gt"]["stderr_luminance"] for c in cs])
        ax.errorbar(gt, rt, xerr=Z_RESOLVED * se, fmt="o", ms=3, color=colors[k % len(colors)], label=m, alpha=0.8)
    lo = min(c["gt"]["luminance"] for c in cases) * 0.8
    hi = max(c["gt"]["luminance"] for c in cases) * 1.25
    if lo > 0:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.6)
    ax.set_xlabel(f"GT luminance (±{Z_RESOLVED:g}σ)")
    ax.set_ylabel("real-time luminance")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return "\n".join(["<h2>Real-time versus GT luminance</h2>", img("rt vs gt", figure_png(fig))])
