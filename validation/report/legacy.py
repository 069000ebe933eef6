"""The HTML accuracy report, always rebuilt from ``results.json`` (never edited by hand).

Contents: a summary, per environment map a table material x theta (mean
relative luminance error over phi, the worst phi, and the GT noise beside
it), plots of error versus theta per material with the GT noise band,
thumbnails of the environment maps, and the settings and versions used.
"""
from __future__ import annotations

import base64
import html
import io
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

from realtime_model.tone_mapping import luminance  # noqa: E402

from ..analysis.scoring import Z_RESOLVED  # noqa: E402

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1200px;color:#222}
h1{font-size:1.6em} h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}
td,th{border:1px solid #ccc;padding:4px 8px;text-align:right;vertical-align:top}
th{background:#f4f4f4} td.l,th.l{text-align:left}
.small{color:#666;font-size:0.85em} .thumbs img{margin:4px;border:1px solid #ccc}
.thumbs figure{display:inline-block;margin:0 8px 8px 0;text-align:center}
"""


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _cell_color(rel: float) -> str:
    a = min(abs(rel) / 0.10, 1.0) if math.isfinite(rel) else 0.0
    # green (0) -> yellow (5%) -> red (>=10%)
    r, g = (int(120 + 135 * min(2 * a, 1)), int(220 - 150 * max(2 * a - 1, 0)))
    return f"rgb({r},{g},120)"


def _f(x, pct=True, digits=2):
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{100 * x:+.{digits}f}%" if pct else f"{x:.{digits}f}"


def thumbnail_png(path, width: int = 256) -> str | None:
    """A tone-mapped (Reinhard, sRGB) thumbnail of an EXR env map, as base64 PNG; None if unreadable."""
    from ..io.exr import read_exr_rgb
    try:
        rgb = read_exr_rgb(path).astype(np.float64)
    except ValueError:
        return None
    H, W, _ = rgb.shape
    f = max(W // width, 1)
    rgb = rgb[: H - H % f, : W - W % f].reshape(H // f, f, W // f, f, 3).mean(axis=(1, 3))
    key = np.exp(np.mean(np.log(luminance(rgb) + 1e-4)))
    x = rgb * (0.18 / key)
    x = x / (1.0 + x)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(np.clip(x, 0, 1), 1 / 2.4) - 0.055)
    fig = plt.figure(figsize=(x.shape[1] / 100, x.shape[0] / 100), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.imshow(np.clip(x, 0, 1))
    ax.axis("off")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _group(cases):
    g = defaultdict(list)
    for c in cases:
        g[(c["envmap"], c["material"], c["theta_deg"])].append(c)
    return g


def _rel(c):
    v = c["error"]["rel"]["luminance"]
    return float("nan") if v is None else v


def _noise(c):
    v = c["error"]["gt_rel_stderr"]
    return float("nan") if v is None else v


def _pct(x, digits=1):
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}%"


def summarize(data: dict) -> dict:
    """Per (envmap, material, theta): mean rel error over phi, worst phi, mean GT noise, max |z|."""
    out = {}
    for key, cs in _group(data["cases"]).items():
        rels = np.array([_rel(c) for c in cs])
        worst = int(np.nanargmax(np.abs(rels))) if np.any(np.isfinite(rels)) else 0
        zs = np.array([c["error"]["z"] if c["error"]["z"] is not None else np.nan for c in cs])
        sh = np.array([c["error"].get("sh_diffuse_rel") if c["error"].get("sh_diffuse_rel") is not None
                       else np.nan for c in cs])
        out[key] = {"mean": float(np.nanmean(rels)) if np.any(np.isfinite(rels)) else float("nan"),
                    "worst": float(rels[worst]), "worst_phi": cs[worst]["phi_deg"],
                    "noise": float(np.nanmean([_noise(c) for c in cs])),
                    "max_abs_z": float(np.nanmax(np.abs(zs))) if np.any(np.isfinite(zs)) else float("nan"),
                    "sh": float(np.nanmean(sh)) if np.any(np.isfinite(sh)) else float("nan"),
                    "code": max((c["error"]["display"]["code_diff"] for c in cs if "display" in c["error"]),
                                default=float("nan")),
                    "code_se": float(np.mean([c["error"]["display"]["gt_stderr_code"] for c in cs
                                              if "display" in c["error"]] or [float("nan")])),
                    "n": len(cs)}
    return out


def _error_plot(data, summary, envs, mats, thetas) -> str:
    n = len(mats)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.4 * rows), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, m in enumerate(mats):
        ax = axes[k // cols][k % cols]
        for j, e in enumerate(envs):
            th = [t for t in thetas if (e, m, t) in summary]
            if not th:
                continue
            mean = [100 * summary[(e, m, t)]["mean"] for t in th]
            ax.plot(th, mean, "-o", color=colors[j % len(colors)], label=e, ms=4)
            pts = [(c["theta_deg"], 100 * _rel(c)) for c in data["cases"] if c["envmap"] == e and c["material"] == m]
            if pts:
                ax.plot(*zip(*pts), ".", color=colors[j % len(colors)], alpha=0.35, ms=5)
        th_n = [t for t in thetas if any((e, m, t) in summary for e in envs)]
        if th_n:
            nz = [200 * max(summary[(e, m, t)]["noise"] for e in envs if (e, m, t) in summary) for t in th_n]
            ax.fill_between(th_n, [-z for z in nz], nz, color="0.6", alpha=0.3, lw=0, label="±2σ GT noise")
        ax.axhline(0, color="k", lw=0.6)
        for ref in (-5, 5):
            ax.axhline(ref, color="0.5", lw=0.5, ls=":")
        ax.set_yscale("symlog", linthresh=10.0)  # linear within ±10 %, logarithmic beyond
        lo, hi = ax.get_ylim()
        ticks = [t for t in (-1000, -300, -100, -30, -10, -5, 0, 5, 10, 30, 100, 300, 1000) if lo <= t <= hi]
        ax.set_yticks(ticks)
        ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:+g}" if v else "0"))
        ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_title(m, fontsize=10)
        ax.set_xlabel("view zenith θ_o (deg)")
        ax.set_ylabel("luminance error (%)")
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle("Real-time vs GT: relative luminance error vs view angle\n(line: mean over φ, dots: each φ; "
                 "axis linear within ±10 %, logarithmic beyond; dotted: ±5 %)", fontsize=11)
    fig.tight_layout()
    return _png(fig)


def _abs_plot(data, mats) -> str:
    """GT vs RT luminance per case, log-log, one colour per material."""
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, m in enumerate(mats):
        cs = [c for c in data["cases"] if c["material"] == m]
        gt = np.array([c["gt"]["luminance"] for c in cs])
        rt = np.array([luminance(c["rt"]["rgb"]) for c in cs])
        se = np.array([c["gt"]["stderr_luminance"] for c in cs])
        ax.errorbar(gt, rt, xerr=2 * se, fmt="o", ms=3, color=colors[k % len(colors)], label=m, alpha=0.8)
    lo = min(c["gt"]["luminance"] for c in data["cases"]) * 0.8
    hi = max(c["gt"]["luminance"] for c in data["cases"]) * 1.25
    if lo > 0:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.6)
    ax.set_xlabel("GT luminance (±2σ)")
    ax.set_ylabel("real-time luminance")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _png(fig)


LADDER_ORDER = ("exact", "sh_diffuse", "dp_filtered", "split_sum", "lut_storage", "ldr_capture")
#: Steps that are approximations of the shader (their shares add up to 100 %); ldr_capture is the camera's.
SHADER_STEPS = ("sh_diffuse", "dp_filtered", "split_sum", "lut_storage")
LADDER_LABEL = {"exact": "exact vs GT (noise)", "sh_diffuse": "SH irradiance", "dp_filtered": "filtered IS (DP mips)",
                "split_sum": "split sum (n = v = R)", "lut_storage": "LUT storage",
                "ldr_capture": "LDR capture + inverse TM"}


def max_abs_z_of_noise(n: int, level: float = 0.95) -> float:
    """The |z| that the largest of ``n`` independent standard normal |z| stays below with probability ``level``."""
    from statistics import NormalDist
    p = 1.0 - level ** (1.0 / max(n, 1))
    return NormalDist().inv_cdf(1.0 - p / 2.0)


def ladder_summary(data: dict) -> dict:
    """Per (material, theta): for each ladder step, mean signed marginal error and mean |marginal| (over env, phi)."""
    acc = defaultdict(lambda: defaultdict(list))
    for c in data["cases"]:
        for step, v in (c["error"].get("marginal") or {}).items():
            acc[(c["material"], c["theta_deg"])][step].append(v)
    return {k: {st: (float(np.mean(v)), float(np.mean(np.abs(v)))) for st, v in d.items()} for k, d in acc.items()}


def _ladder_html(data, mats, thetas) -> list:
    lad = ladder_summary(data)
    if not lad:
        return []
    ex = [(c, s) for c in data["cases"] for s in c.get("ladder", ()) if s["step"] == "exact" and s.get("z") is not None]
    zs = [s["z"] for _, s in ex]
    n3 = sum(abs(z) > Z_RESOLVED for z in zs)
    confirm = ""
    if n3:
        rows = "; ".join(f"{html.escape(c['material'])} / {html.escape(c['envmap'])} θ={c['theta_deg']:g}° "
                         f"φ={c['phi_deg']:g}°: z = {s['z']:+.2f}, independent GT z = "
                         + (f"{s['confirm']['z']:+.2f}" if "confirm" in s else "n/a")
                         for c, s in ex if abs(s["z"]) > Z_RESOLVED)
        confirm = (f" Noise alone puts {0.0027 * len(zs):.1f} of {len(zs)} cases beyond |z| = 3 on average, and the "
                   f"largest |z| below {max_abs_z_of_noise(len(zs)):.2f} with 95 % probability. Cases beyond 3, "
                   f"re-rendered with an independent GT seed (a bias would persist): {rows}.")
    h = ["<h2>Where the error comes from: the approximation ladder</h2>",
         f"<p>Each step adds one approximation, from GT through an exact reference (MIS Monte Carlo from the "
         f"equirect map + exact diffuse) to the full real-time model; a step's <i>marginal</i> error is the change of "
         f"the relative luminance error it causes. The exact step agrees with GT: max |z| = {max(np.abs(zs)):.2f} "
         f"over {len(zs)} cases, {n3} with |z| &gt; 3 (z = difference / combined standard error).{confirm}</p>",
         "<p class='small'>Cell: mean marginal error over env maps and φ, and in brackets its share of the summed "
         "|marginal| errors of the shader's approximations (the exact step and the LDR capture excluded; the capture "
         "has its own table below).</p>",
         "<table><tr><th class='l'>material</th><th class='l'>step</th>"]
    h += [f"<th>θ={t:g}°</th>" for t in thetas]
    h.append("</tr>")
    for m in mats:
        steps = [st for st in LADDER_ORDER if any(st in lad.get((m, t), {}) for t in thetas)]
        for i, st in enumerate(steps):
            h.append("<tr>" + (f"<td class='l' rowspan={len(steps)}><b>{html.escape(m)}</b></td>" if i == 0 else "")
                     + f"<td class='l'>{LADDER_LABEL[st]}</td>")
            for t in thetas:
                d = lad.get((m, t), {})
                if st not in d:
                    h.append("<td>–</td>")
                    continue
                tot = sum(v[1] for k, v in d.items() if k in SHADER_STEPS) or float("nan")
                share = f" ({100 * d[st][1] / tot:.0f}%)" if st in SHADER_STEPS else ""
                h.append(f"<td style='background:{_cell_color(d[st][0])}'>{_f(d[st][0], digits=1)}{share}</td>")
            h.append("</tr>")
    h.append("</table>")
    h.append(f"<img alt='ladder' src='data:image/png;base64,{_ladder_plot(lad, mats, thetas)}'>")
    h += _ldr_html(data, mats)
    return h


def _ldr_html(data, mats) -> list:
    """The error the LDR camera path adds, per env map x material (mean over theta and phi)."""
    acc = defaultdict(list)
    for c in data["cases"]:
        v = (c["error"].get("marginal") or {}).get("ldr_capture")
        if v is not None:
            acc[(c["envmap"], c["material"])].append(v)
    if not acc:
        return []
    ld = data["settings"].get("ldr", {})
    envs = list(dict.fromkeys(e for e, _ in acc))
    info = {em["name"]: em.get("ldr_capture") or {} for em in data["envmaps"]}
    h = ["<h3>LDR capture: the error of lighting from the 360° camera instead of the HDR map</h3>",
         f"<p>The map is exposed (key metering to middle grey, {ld.get('exposure_ev', 0):+g} EV), clipped, "
         f"sRGB-encoded and quantised to {ld.get('bits', 8)} bits, then boosted back with the inverse tone mapping "
         f"<code>{html.escape(str(ld.get('itmo')))}</code> (α = {ld.get('boost')}, n = {ld.get('exponent')}, "
         f"β = {ld.get('base')}); the same shader lights the decor with it. Cell: mean marginal error of the "
         f"<code>ldr_capture</code> step over θ and φ, and its range.</p>",
         "<table><tr><th class='l'>env map</th><th>exposure k</th><th>clipped (of 4π)</th>"
         "<th>power kept</th>"]
    h += [f"<th>{html.escape(m)}</th>" for m in mats]
    h.append("</tr>")
    for e in envs:
        st = info.get(e, {})
        h.append(f"<tr><td class='l'><code>{html.escape(e)}</code></td><td>{st.get('exposure', float('nan')):.3g}</td>"
                 f"<td>{_pct(st.get('clipped_fraction'))}</td><td>{_pct(st.get('power_kept'))}</td>")
        for m in mats:
            v = acc.get((e, m))
            if not v:
                h.append("<td>–</td>")
                continue
            mean = float(np.mean(v))
            h.append(f"<td style='background:{_cell_color(mean)}'>{_f(mean, digits=1)}"
                     f"<br><span class='small'>{_f(min(v), digits=1)} … {_f(max(v), digits=1)}</span></td>")
        h.append("</tr>")
    h.append("</table>")
    return h


def _ladder_plot(lad, mats, thetas) -> str:
    n = len(mats)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.2 * rows), squeeze=False)
    colors = dict(zip(LADDER_ORDER, ("0.7", "tab:green", "tab:orange", "tab:red", "tab:purple")))
    x = np.arange(len(thetas))
    for k, m in enumerate(mats):
        ax = axes[k // cols][k % cols]
        bottom = np.zeros(len(thetas))
        for st in SHADER_STEPS:
            v = np.array([100 * lad.get((m, t), {}).get(st, (0.0, 0.0))[1] for t in thetas])
            if np.any(v):
                ax.bar(x, v, bottom=bottom, color=colors[st], label=LADDER_LABEL[st], width=0.7)
                bottom += v
        ax.set_xticks(x, [f"{t:g}" for t in thetas])
        ax.set_xlabel("view zenith θ_o (deg)")
        ax.set_ylabel("mean |marginal error| (%)")
        ax.set_title(m, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.suptitle("Error budget per shader approximation (mean |marginal| over env maps and φ)", fontsize=11)
    fig.tight_layout()
    return _png(fig)


GRAZING_THETAS = (80.0, 85.0, 89.0, 89.9)


def _physical_html(data, mats, thetas) -> list:
    """Model error (model GT vs physical GT) beside the approximation error, and Fresnel at grazing."""
    cs = [c for c in data["cases"] if "physical" in c]
    if not cs:
        return []
    acc = defaultdict(lambda: defaultdict(list))
    for c in cs:
        d = acc[(c["material"], c["theta_deg"])]
        nan = float("nan")
        d["model"].append(c["physical"]["model_error"]["rel"] if c["physical"]["model_error"]["rel"] is not None else nan)
        d["approx"].append(c["error"]["rel"]["luminance"] if c["error"]["rel"]["luminance"] is not None else nan)
        d["total"].append(c["physical"]["total_error"]["rel"] if c["physical"]["total_error"]["rel"] is not None else nan)
        z = c["physical"]["model_error"]["z"]
        d["z"].append(abs(z) if z is not None else float("nan"))
    pm = list(dict.fromkeys(c["material"] for c in cs))
    missing = [m for m in mats if m not in pm]
    h = ["<h2>Model error: the material model against physics</h2>",
         "<p>The same case rendered with Mitsuba's physically based BSDFs (exact Fresnel): "
         "<code>roughplastic</code> for dielectrics (a GGX coating of index 1.5 over the base colour), "
         "<code>roughconductor</code> with measured optical constants for metals, a <code>blendbsdf</code> of both "
         "for 0 &lt; metallic &lt; 1 (<code>validation/physical.py</code>). <b>Model error</b> = the real-time "
         "material model under exact lighting (its GT) against physics; <b>approximation error</b> = the real-time "
         "pipeline against the model's GT (the tables above); <b>total</b> = real-time against physics. "
         "Cell: mean over env maps and φ; below, the largest |z| of the model error.</p>"]
    if missing:
        h.append(f"<p class='small'>No physical counterpart (a metal needs <code>physical.conductor</code>): "
                 f"{html.escape(', '.join(missing))}.</p>")
    h.append("<table><tr><th class='l'>material</th><th class='l'>error</th>")
    h += [f"<th>θ={t:g}°</th>" for t in thetas]
    h.append("</tr>")
    for m in pm:
        for i, (key, label) in enumerate((("model", "model (vs physics)"), ("approx", "approximation (vs model)"),
                                          ("total", "total (vs physics)"))):
            h.append("<tr>" + (f"<td class='l' rowspan=3><b>{html.escape(m)}</b></td>" if i == 0 else "")
                     + f"<td class='l'>{label}</td>")
            for t in thetas:
                d = acc.get((m, t))
                if not d:
                    h.append("<td>–</td>")
                    continue
                v = float(np.nanmean(d[key])) if np.any(np.isfinite(d[key])) else float("nan")
                extra = (f"<br><span class='small'>max|z| {np.nanmax(d['z']):.1f}</span>"
                         if key == "model" and np.any(np.isfinite(d["z"])) else "")
                h.append(f"<td style='background:{_cell_color(v)}'>{_f(v, digits=1)}{extra}</td>")
            h.append("</tr>")
    h.append("</table>")
    # the Fresnel grazing cases
    h.append("<h3>Fresnel at grazing angles: Schlick against exact</h3>"
             "<p>Luminance of the Fresnel reflectance at the view angle of the model's F0 "
             "(Schlick 1994) and of the exact dielectric / conductor Fresnel of the physical counterpart, and the "
             "measured model error of the cases at θ ≥ 80°.</p><table><tr><th class='l'>material</th>")
    h += [f"<th>θ={t:g}°<br>Schlick / exact</th>" for t in GRAZING_THETAS]
    h.append("<th>model error, cases θ ≥ 80°</th></tr>")
    for m in pm:
        c0 = next(c for c in cs if c["material"] == m)
        rows = c0["physical"]["fresnel_grazing"]
        h.append(f"<tr><td class='l'><b>{html.escape(m)}</b></td>")
        h += [f"<td>{r['schlick']:.3f} / {r['exact']:.3f}</td>" for r in rows]
        g = [c["physical"]["model_error"]["rel"] for c in cs if c["material"] == m and c["theta_deg"] >= 80.0]
        h.append(f"<td>{_f(float(np.mean(g)), digits=1) + ' (' + str(len(g)) + ' cases)' if g else '–'}</td></tr>")
    h.append("</table>")
    return h


def _images_html(data, base: Path) -> list:
    """Image cases: metrics beside their noise floor, and GT, real-time and error side by side."""
    ims = data.get("images")
    if not ims:
        return []
    from ..io.exr import read_exr_rgb
    from ..cases.image import display_png, error_png
    h = ["<h2>Images: what the person at the table sees</h2>",
         "<p>The decor covers the table's display; the eye is tracked and the camera is Kooima's off-axis "
         "projection through the display (the seed's figure-6 views and grazing ones). GT and real-time shader "
         "render the same pixels with the same sensor, film, box filter and samples (<code>decor_rt</code> "
         "integrator). Per image: the signed mean and mean |relative luminance error|, its 95th percentile, "
         "the relMSE in excess of the GT noise's, ΔE<sub>ITP</sub> (BT.2124, at 203 cd/m² for exposed 1.0) and "
         "HDR-FLIP; in brackets the same metric between two independent GT renders (the noise floor). "
         "<b>Model error</b>: the model's GT image against the physical counterpart (Mitsuba's <code>principled</code> "
         "dielectric blended by the metallic map with <code>roughconductor</code> of the decor's measured metal, in "
         "<code>normalmap</code>; same seed, so their noise largely cancels).</p>",
         "<table><tr><th class='l'>decor</th><th class='l'>env</th><th class='l'>view</th><th>mean rel</th>"
         "<th>mean |rel|</th><th>p95 |rel|</th><th>relMSE excess</th><th>ΔE<sub>ITP</sub> mean</th>"
         "<th>HDR-FLIP</th><th>GT σ/px</th><th>model error: mean rel, ΔE<sub>ITP</sub></th></tr>"]
    for r in ims:
        mt, nf = r["metrics"], r.get("noise_floor", {})

        def nfv(k, pct=True):
            if k not in nf:
                return ""
            return f" <span class='small'>({100 * nf[k]:.1f}%)</span>" if pct else \
                f" <span class='small'>({nf[k]:.3g})</span>"
        h.append(f"<tr><td class='l'>{html.escape(r['decor'])}</td><td class='l'>{html.escape(r['envmap'])}</td>"
                 f"<td class='l'>{html.escape(r['view'])}</td>"
                 f"<td style='background:{_cell_color(mt['mean_rel'])}'>{_f(mt['mean_rel'], digits=1)}</td>"
                 f"<td>{100 * mt['mean_abs_rel']:.1f}%{nfv('mean_abs_rel')}</td>"
                 f"<td>{100 * mt['p95_abs_rel']:.1f}%{nfv('p95_abs_rel')}</td>"
                 f"<td>{mt['rel_mse_excess']:.4f}</td>"
                 f"<td>{mt['delta_E_ITP_mean']:.2f}{nfv('delta_E_ITP_mean', False)}</td>"
                 f"<td>{mt['flip_hdr_mean']:.3f}{nfv('flip_hdr_mean', False)}</td>"
                 f"<td>{100 * mt['gt_rel_stderr_median']:.1f}%</td>"
                 + (f"<td style='background:{_cell_color(r['physical']['model_error']['mean_rel'])}'>"
                    f"{_f(r['physical']['model_error']['mean_rel'], digits=1)}, "
                    f"{r['physical']['model_error']['delta_E_ITP_mean']:.2f}</td>" if r.get("physical") else "<td>–</td>")
                 + "</tr>")
    h.append("</table>")
    nz = data.get("images_noise")
    if nz:
        h.append("<p>GT noise of the images: median per-pixel relative standard error "
                 f"{100 * nz['worst_median_rel_stderr']:.1f}% in the worst image at {nz['spp']} spp; target "
                 f"{100 * nz['target']:g}% " + ("met." if nz["met"] else
                 f"<b>not met</b>: {nz['spp_needed']} spp would reach it.") + "</p>")
    h.append("<p class='small'>Thumbnails: GT, real-time (Reinhard, the env map's key exposure) and the "
             "signed relative error (blue −25 % … white 0 … red +25 %).</p><div class='thumbs'>")
    for r in ims:
        try:
            gt = read_exr_rgb(base / r["files"]["gt"])
            rt = read_exr_rgb(base / r["files"]["rt"])
        except Exception:  # an image file was moved away: the table above still stands
            h.append(f"<figure>(images of {html.escape(r['decor'])} / {html.escape(r['view'])} not found)</figure>")
            continue
        k = r["exposure"]
        imgs = "".join(f"<img alt='{t}' width='{3 * r['width']}' style='image-rendering:pixelated' "
                       f"src='data:image/png;base64,{base64.b64encode(png).decode()}'>"
                       for t, png in (("gt", display_png(gt, k)), ("rt", display_png(rt, k)),
                                      ("error", error_png(gt, rt))))
        h.append(f"<figure>{imgs}<figcaption><code>{html.escape(r['decor'])}</code> / "
                 f"<code>{html.escape(r['envmap'])}</code> / <code>{html.escape(r['view'])}</code></figcaption></figure>")
    h.append("</div>")
    return h


def _stability_html(data) -> list:
    st = data.get("stability")
    if not st:
        return []
    bad = [c for c in st if not c["ok"]]
    h = ["<h2>Stability at the extremes</h2>",
         f"<p>{len(st) - len(bad)} of {len(st)} checks hold (<code>validation/stability.py</code>: the shader's "
         "outputs finite over roughness 0 … 1, view zenith 0 … 89.9°, metallic and base colour 0 and 1, normals "
         "tilted below the view, under black, constant, hot-pixel, 1e5-sun, float16-limit, 1e37 and 8×4 maps; "
         "furnace identities; LUT bounds and its float64 reference; the lod at pdf 0 and ∞; the "
         "dual-paraboloid seam).</p>",
         "<table><tr><th class='l'>check</th><th>value</th><th>bound</th><th class='l'>detail</th></tr>"]
    for c in st:
        colour = "#dfd" if c["ok"] else "#fbb"
        h.append(f"<tr style='background:{colour}'><td class='l'>{html.escape(c['name'])}</td><td>{c['value']:.3g}</td>"
                 f"<td>{c['bound']:.3g}</td><td class='l'>{html.escape(c['detail'])}</td></tr>")
    h.append("</table>")
    return h


def _gt_noise_html(data) -> list:
    g = data.get("gt_noise")
    if not g:
        return []
    chk = g["check"]
    h = ["<h2>Ground-truth noise</h2>"]
    if chk["cases_below"]:
        more = (f" Raising <code>spp</code> to {chk['spp_needed']} would resolve those above "
                f"{100 * chk['min_error_to_resolve']:g}%." if chk.get("spp_needed") else "")
        h.append(f"<p><b>Warning:</b> {chk['cases_below']} of {chk['cases']} errors are smaller than "
                 f"{chk['factor']:g}× their GT standard error, so the GT cannot measure them well; errors above "
                 f"≈{100 * (chk.get('resolved_above') or 0):.2f}% are resolved.{more}</p>")
    else:
        h.append(f"<p>Every error is at least {chk['factor']:g}× the GT standard error.</p>")
    if g.get("study"):
        fig, ax = plt.subplots(figsize=(5.4, 3.8))
        for st in g["study"]:
            ax.plot(st["spp"], [100 * v for v in st["rel_stderr"]], "o-", ms=4,
                    label=f"{st['material']} (slope {st['exponent']:.2f})")
        s0 = g["study"][0]
        ref = [100 * s0["rel_stderr"][-1] * (x / s0["spp"][-1]) ** -0.5 for x in s0["spp"]]
        ax.plot(s0["spp"], ref, "k:", lw=1, label="∝ spp^-1/2")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("GT samples per pixel")
        ax.set_ylabel("GT relative standard error (%)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        fig.tight_layout()
        h.append("<p class='small'>One case per material re-rendered at fractions of the suite's spp: the GT noise "
                 "falls as spp<sup>−1/2</sup>, so 4× the samples halve it.</p>")
        h.append(f"<img alt='gt noise' src='data:image/png;base64,{_png(fig)}'>")
    return h


def build_report(data: dict, out_path) -> Path:
    """Write the HTML report for ``data`` (a results dict) to ``out_path``."""
    out_path = Path(out_path)
    cases = data["cases"]
    envs = list(dict.fromkeys(c["envmap"] for c in cases))
    mats = list(dict.fromkeys(c["material"] for c in cases))
    thetas = sorted({c["theta_deg"] for c in cases})
    phis = sorted({c["phi_deg"] for c in cases})
    summary = summarize(data)
    esc = html.escape
    h = [f"<!doctype html><html><head><meta charset='utf-8'><title>decorval: {esc(data['suite']['name'])}</title>"
         f"<style>{_CSS}</style></head><body>"]
    h.append(f"<h1>decorval accuracy report: suite <code>{esc(data['suite']['name'])}</code></h1>")
    n_res = sum(1 for c in cases if c["error"]["z"] is not None and abs(c["error"]["z"]) > Z_RESOLVED)
    rels = np.array([_rel(c) for c in cases])
    h.append(f"<p>{len(cases)} cases ({len(mats)} materials × {len(envs)} env maps × {len(thetas)} θ × {len(phis)} φ), "
             f"GT {data['suite']['spp']} spp × {data['suite']['gt_pixels']}² pixels. "
             f"Median |relative luminance error| {100 * np.nanmedian(np.abs(rels)):.2f}%, "
             f"max {100 * np.nanmax(np.abs(rels)):.2f}%. {n_res} of {len(cases)} errors are resolved by the GT "
             f"(|z| &gt; {Z_RESOLVED:g}, z = error / GT standard error); the rest are within GT noise.</p>")
    if data.get("finished") is None:
        h.append("<p><b>This run did not finish; the report shows the cases done so far.</b></p>")
    h.append("<p class='small'>Relative error = (real-time − GT) / GT of Rec.709 luminance. "
             "Each cell: mean over φ; below it the worst φ and, as ±σ, the GT relative standard error "
             "(mean over φ), the largest |z| and the part of the mean error due to the SH diffuse term "
             "(against the exact irradiance of the plane; the rest is the specular split sum), and the largest "
             "display-referred difference over φ in 8-bit sRGB code values after the same tone mapping of GT and "
             "real-time values (below 0.5 an 8-bit display shows the same colour; settings <code>display.*</code>). "
             "Colour: |mean error| from green (0%) to red (≥10%).</p>")
    for e in envs:
        h.append(f"<h2>Env map <code>{esc(e)}</code>: error by material and view zenith θ</h2><table><tr><th class='l'>material</th>")
        h += [f"<th>θ={t:g}°</th>" for t in thetas]
        h.append("</tr>")
        for m in mats:
            mp = next(c["material_params"] for c in cases if c["material"] == m)
            h.append(f"<tr><td class='l'><b>{esc(m)}</b><br><span class='small'>c={mp['base_color']}, "
                     f"r={mp['roughness']:g}, m={mp['metallic']:g}</span></td>")
            for t in thetas:
                s = summary.get((e, m, t))
                if s is None:
                    h.append("<td>–</td>")
                    continue
                h.append(f"<td style='background:{_cell_color(s['mean'])}'><b>{_f(s['mean'])}</b>"
                         f"<br><span class='small'>worst {_f(s['worst'])} @φ={s['worst_phi']:g}°"
                         f"<br>±{100 * s['noise']:.2f}% GT σ, max|z|={s['max_abs_z']:.1f}"
                         f"<br>SH diffuse part {_f(s['sh'], digits=1)}"
                         + (f"<br>display Δ ≤ {s['code']:.1f} codes (GT σ {s['code_se']:.2f})"
                            if math.isfinite(s["code"]) else "") + "</span></td>")
            h.append("</tr>")
        h.append("</table>")
    h += _ladder_html(data, mats, thetas)
    h += _physical_html(data, mats, thetas)
    h.append("<h2>Error versus view angle</h2>")
    h.append(f"<img alt='error vs theta' src='data:image/png;base64,{_error_plot(data, summary, envs, mats, thetas)}'>")
    h.append("<h2>Real-time versus GT luminance</h2>")
    h.append(f"<img alt='rt vs gt' src='data:image/png;base64,{_abs_plot(data, mats)}'>")
    h += _images_html(data, out_path.parent)
    h += _pareto_html(data)
    h += _gt_noise_html(data)
    h += _stability_html(data)
    h.append("<h2>Environment maps</h2><div class='thumbs'>")
    for em in data["envmaps"]:
        png = thumbnail_png(em["file"])
        img = f"<img alt='{esc(em['name'])}' src='data:image/png;base64,{png}'>" if png else "(file not found)"
        pre = ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in em.get("precompute_seconds", {}).items())
        h.append(f"<figure>{img}<figcaption><code>{esc(em['name'])}</code> {em['width']}×{em['height']}, "
                 f"rotation {em['rotation_deg']:g}°<br><span class='small'>precompute: {pre}</span></figcaption></figure>")
    h.append("</div>")
    h.append("<h2>Settings</h2><table><tr><th class='l' colspan=2>real-time model</th></tr>")
    h += [f"<tr><td class='l'>{esc(k)}</td><td class='l'>{esc(str(v))}</td></tr>" for k, v in data["settings"].items()]
    h.append("<tr><th class='l' colspan=2>ground truth</th></tr>")
    h += [f"<tr><td class='l'>{esc(k)}</td><td class='l'>{esc(str(v))}</td></tr>" for k, v in data["gt_settings"].items()]
    h.append(f"<tr><td class='l'>spp</td><td class='l'>{data['suite']['spp']}</td></tr>")
    h.append("<tr><th class='l' colspan=2>versions</th></tr>")
    h += [f"<tr><td class='l'>{esc(k)}</td><td class='l'>{esc(str(v))}</td></tr>" for k, v in data["versions"].items()]
    gt_s = sum(c["gt"]["seconds"] for c in cases)
    rt_s = sum(c["rt"]["seconds"] for c in cases)
    h.append(f"</table><p class='small'>Suite file {esc(data['suite']['file'])}; started {esc(str(data['started']))}, "
             f"finished {esc(str(data['finished']))}. GT render time {gt_s:.1f} s in all, real-time shading "
             f"{1000 * rt_s:.0f} ms in all (one view per call; informative only, not a benchmark).</p>")
    h.append("</body></html>")
    out_path.write_text("\n".join(h))
    return out_path


def _pareto_html(data) -> list:
    p = data.get("pareto")
    if not p:
        return []
    return ["<h2>Speed–accuracy trade (Pareto)</h2>",
            "<p class='small'>The real-time model rerun on this report's GT for every combination of "
            + "; ".join(f"<code>{html.escape(k)}</code> ∈ {html.escape(str(v))}" for k, v in p["vary"])
            + ". Cost measured in this run: precompute per env map + shading one megapixel.</p>"] + _sweep_body(p)


def _sweep_body(data, chosen=None) -> list:
    from ..analysis.pareto import pareto_front
    esc = html.escape
    pts = data["points"]
    front = set(pareto_front(pts))
    keys = [k for k, _ in data["vary"]]
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    first = keys[0] if keys else None
    vals = (sorted({p["settings"].get(first) for p in pts},
                   key=lambda v: (0, v, "") if isinstance(v, (int, float)) else (1, 0, str(v)))
            if first else [None])
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, v in enumerate(vals):
        sel = [p for p in pts if not first or p["settings"].get(first) == v]
        ax.plot([p["frame_ms"] for p in sel], [100 * p["p95_rel_error"] for p in sel], "o", ms=6,
                color=colors[j % len(colors)], label=f"{first} = {v}" if first else "settings")
    fr = [pts[i] for i in sorted(front, key=lambda i: pts[i]["frame_ms"])]
    ax.plot([p["frame_ms"] for p in fr], [100 * p["p95_rel_error"] for p in fr], "k--", lw=1, label="Pareto front")
    for p in pts:
        lab = ", ".join(f"{k.split('.')[-1]}={p['settings'][k]}" for k in keys[1:])
        if lab:
            ax.annotate(lab, (p["frame_ms"], 100 * p["p95_rel_error"]), fontsize=6, xytext=(3, 3),
                        textcoords="offset points")
    if chosen is not None:
        ax.plot([chosen["frame_ms"]], [100 * chosen["p95_rel_error"]], "*", ms=16, color="gold", mec="k",
                label="tuned choice")
    ax.axhline(100 * data["gt_mean_rel_stderr"], color="0.5", ls=":", label="mean GT noise (1σ)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("measured frame cost: precompute per env map + shading 1 Mpx (ms, 2 CPU cores)")
    ax.set_ylabel("p95 |relative luminance error| over cases (%)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    h = [f"<img alt='pareto' src='data:image/png;base64,{_png(fig)}'>",
         "<table><tr>" + "".join(f"<th>{esc(k)}</th>" for k in keys)
         + "<th>mean |rel|</th><th>p95 |rel|</th><th>max |rel|</th><th>precompute ms</th>"
           "<th>shade ms / Mpx</th><th>frame ms</th><th>LUT ms (once)</th><th>Pareto</th></tr>"]
    for i in sorted(range(len(pts)), key=lambda i: pts[i]["frame_ms"]):
        p = pts[i]
        h.append("<tr>" + "".join(f"<td>{esc(str(p['settings'][k]))}</td>" for k in keys)
                 + f"<td>{100 * p['mean_rel_error']:.2f}%</td><td>{100 * p['p95_rel_error']:.2f}%</td>"
                 f"<td>{100 * p['max_rel_error']:.2f}%</td><td>{p['precompute_ms']:.0f}</td>"
                 f"<td>{p['shade_ms_per_mpx']:.0f}</td><td>{p['frame_ms']:.0f}</td><td>{p['lut_ms']:.0f}</td>"
                 f"<td>{'●' if i in front else ''}</td></tr>")
    h.append("</table>")
    h.append("<p class='small'>Times are measured in this run on this machine; compare them only within one "
             "report.</p>")
    return h


def build_sweep_report(data: dict, out_path, chosen: dict | None = None) -> Path:
    """HTML for a sweep: Pareto plot of error versus measured cost, and the table of every setting."""
    esc = html.escape
    out_path = Path(out_path)
    h = [f"<!doctype html><html><head><meta charset='utf-8'><title>decorval sweep: {esc(data['suite']['name'])}"
         f"</title><style>{_CSS}</style></head><body>",
         f"<h1>Speed–accuracy sweep: suite <code>{esc(data['suite']['name'])}</code></h1>",
         f"<p>{len(data['cases'])} cases, GT {data['suite']['spp']} spp (mean GT relative standard error "
         f"{100 * data['gt_mean_rel_stderr']:.3f}%), {len(data['points'])} settings: "
         + "; ".join(f"<code>{esc(k)}</code> ∈ {esc(str(v))}" for k, v in data["vary"]) + ".</p>"]
    h += _sweep_body(data, chosen)
    h.append("<p class='small'>Versions: " + ", ".join(f"{esc(k)} {esc(str(v))}" for k, v in data["versions"].items())
             + ".</p></body></html>")
    out_path.write_text("\n".join(h))
    return out_path
