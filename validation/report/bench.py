"""The bench page: ``bench.json`` of ``decorval bench`` as HTML (it reads the bench's results only)."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from ..records.bench import SEED_SIZES, SEED_FORWARD_4K_MS, SEED_TABLE_1, STAGES
from .page import esc, figure_png, html_page, img, log_log_axes, num


def _plot_growth(data) -> str:
    """Median time of each stage against map size, and of the forward pass against samples (base64 PNG)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    keys = list(data["sizes"])
    xs = [data["sizes"][k]["texels"] for k in keys]
    for s in STAGES:
        axes[0].plot(xs, [data["sizes"][k]["stages"][s]["median_ms"] for k in keys], "o-", ms=4,
                     label=f"{s} (k={num(data['growth'][s])})")
    axes[0].plot(xs, [data["sizes"][k]["floor"]["median_ms"] for k in keys], "k:", label="streaming floor")
    axes[0].plot(xs, [data["sizes"][k]["numpy"]["total"]["median_ms"] for k in keys], "k--", label="numpy total")
    log_log_axes(axes[0], "env map texels", "ms (median)", legend_size=6)
    fw = data["forward"]["ms_per_mpx"]
    ns = [int(n) for n in fw]
    axes[1].plot(ns, [fw[str(n)]["median_ms"] for n in ns], "o-")
    log_log_axes(axes[1], "filtered samples per pixel", "ms per million pixels", legend_size=None)
    axes[1].set_title(f"forward pass (k={num(data['growth']['forward vs samples'])})", fontsize=9)
    fig.tight_layout()
    return figure_png(fig, dpi=100)


def _stages(data) -> str:
    """The precompute stages per size (median, range, JIT warm-up) beside the seed's Table 1."""
    keys = list(data["sizes"])
    h = ["<h2>Precompute per live frame, beside the seed's Table 1</h2><table><tr><th class='l'>stage</th>"]
    h += [f"<th>{k}<br>ours (min–max)</th><th>jit</th>" for k in keys]
    h += [f"<th>{k}<br>seed</th>" for k in SEED_SIZES]
    h.append("</tr>")
    for s in STAGES:
        h.append(f"<tr><td class='l'>{s}</td>")
        for k in keys:
            t = data["sizes"][k]["stages"][s]
            h.append(f"<td>{t['median_ms']:.2f} ({t['min_ms']:.2f}–{t['max_ms']:.2f})</td><td>{t['jit_ms']:.0f}</td>")
        h += [f"<td>{v:g}</td>" for v in SEED_TABLE_1[s]]
        h.append("</tr>")
    h.append("</table>")
    return "\n".join(h)


def _operator(data) -> str | None:
    """Level 0 by the precomputed resampling operator: its one-off build beside what a frame pays."""
    keys = [k for k in data["sizes"] if "dp_operator" in data["sizes"][k]]
    if not keys:
        return None
    h = ["<h2>Dual-paraboloid level 0: the resampling operator</h2><p>Built once per capture size and settings "
         "(kept in memory and in the GT cache's folder), then applied per frame; the lookup-by-lookup build is its "
         "reference.</p><table><tr><th class='l'>size</th><th>build ms (once)</th><th>entries per texel</th>"
         "<th>lookups per texel</th><th>per frame ms</th><th>by lookups ms</th></tr>"]
    for k in keys:
        st = data["sizes"][k]["stages"]
        op = data["sizes"][k]["dp_operator"]
        h.append(f"<tr><td class='l'>{k}</td><td>{op['build_ms']:.0f}</td><td>{op['entries_per_texel']:.1f}</td>"
                 f"<td>{op['lookups_per_texel']}</td><td>{st['dual-paraboloid']['median_ms']:.2f}</td>"
                 f"<td>{op['by_lookups']['median_ms']:.2f}</td></tr>")
    h.append("</table>")
    return "\n".join(h)


def _baselines(data) -> str:
    """The total against the streaming floor and against numpy, per size."""
    keys = list(data["sizes"])
    h = ["<h2>Against the baselines (same input, same machine)</h2><table><tr><th class='l'>size</th>"
         "<th>streaming floor ms</th><th>total / floor</th><th>numpy total ms</th><th>numpy / ours</th></tr>"]
    for k in keys:
        d = data["sizes"][k]
        r = d["ratios"]
        h.append(f"<tr><td class='l'>{k}</td><td>{d['floor']['median_ms']:.2f}</td>"
                 f"<td>{num(r['total_over_floor'], '.1f')}×</td><td>{d['numpy']['total']['median_ms']:.0f}</td>"
                 f"<td>{num(r['numpy_over_total'], '.1f')}×</td></tr>")
    methods = "; ".join(f"{esc(k)}: " + ", ".join(f"{m} {v:.2f} ms" for m, v in
                                                   data["sizes"][k]["floor"].get("methods", {}).items())
                        for k in keys)
    h.append("</table><p class='small'>Targets (CPU, 2048×1024): total within 3× the floor, and at least 20× faster "
             f"than numpy. The floor is the faster of two full reads of the map ({methods}).</p>")
    return "\n".join(h)


def _supersample_trade(data) -> str | None:
    """Precompute cost and accuracy of the dual paraboloid at each ``dp.supersample``, if measured."""
    tr = data.get("supersample_trade")
    if not tr:
        return None
    h = [f"<h2>What the dual paraboloid's supersampling costs, and buys</h2><p>Precompute total on the "
         f"{tr['size']} bench map at each <code>dp.supersample</code> (lookups per texel side of level 0; "
         f"default {tr['default']}), beside each level's RMS difference from a {tr['reference_supersample']}²-"
         f"lookup build of the captured map <code>{esc(str(tr['map']))}</code>, relative to the "
         f"level's mean.</p><table><tr><th>dp.supersample</th><th>total ms</th><th>total / floor</th>"
         f"<th>level 0</th><th>level 2</th><th>level 4</th></tr>"]
    fl = data["sizes"].get(tr["size"], {}).get("floor", {}).get("median_ms")
    for sub, row in tr["rows"].items():
        t = row["total"]["median_ms"]
        e = row.get("level_rms_error", {})
        h.append(f"<tr><td>{sub}</td><td>{t:.2f}</td><td>{num(t / fl if fl else None, '.1f')}×</td>"
                 + "".join(f"<td>{100 * e[k]:.1f}%</td>" if k in e else "<td>–</td>" for k in ("0", "2", "4"))
                 + "</tr>")
    h.append("</table>")
    return "\n".join(h)


def _techniques(data) -> str | None:
    """Each specular technique's per-frame precompute per size and its forward pass, side by side."""
    keys = [k for k in data["sizes"] if "techniques" in data["sizes"][k]]
    if not keys:
        return None
    names = list(data["sizes"][keys[0]]["techniques"])
    h = ["<h2>Specular techniques: per-frame precompute and forward pass</h2><p>"
         "<code>fis_dp</code>: filtered importance sampling of the dual paraboloid per pixel "
         f"({data['settings']['specular']['samples']} samples); <code>prefiltered</code>: the first sum prefiltered "
         f"once per frame ({data['settings']['specular']['prefilter_samples']} samples per texel, "
         f"{data['settings']['specular']['prefilter_levels']} levels), one lookup per pixel. Total = the pipeline's "
         "precompute (SH, dual paraboloid, and the prefilter); frame = total + the forward pass of 1 Mpx.</p>"
         "<table><tr><th class='l'>technique</th>"
         + "".join(f"<th>{k}<br>total ms</th><th>{k}<br>prefilter ms</th>" for k in keys)
         + "<th>forward ms / Mpx</th><th>frame ms (1 Mpx)</th></tr>"]
    for n in names:
        h.append(f"<tr><td class='l'>{esc(n)}</td>")
        fw = None
        for k in keys:
            row = data["sizes"][k]["techniques"][n]
            pf = row.get("prefilter")
            h.append(f"<td>{row['total']['median_ms']:.1f}</td><td>{pf['median_ms']:.1f}</td>" if pf else
                     f"<td>{row['total']['median_ms']:.1f}</td><td>–</td>")
            if "forward_ms_per_mpx" in row:
                fw = (row["forward_ms_per_mpx"]["median_ms"], row["total"]["median_ms"], k)
        h.append(f"<td>{fw[0]:.0f} ({fw[2]})</td><td>{fw[0] + fw[1]:.0f}</td>" if fw else "<td>–</td><td>–</td>")
        h.append("</tr>")
    h.append("</table>")
    return "\n".join(h)


def _forward_and_growth(data) -> str:
    """The forward pass per million pixels, the fitted growth exponents and their plot."""
    fw = data["forward"]["ms_per_mpx"]
    sl = data.get("super_linear") or []
    return "\n".join([
        f"<h2>Forward shading pass</h2><p>ms per million shaded pixels ({data['forward']['size']} map): "
        + ", ".join(f"{n} samples: {fw[n]['median_ms']:.0f}" for n in fw)
        + f". The seed: {SEED_FORWARD_4K_MS} ms for a 4K frame (8.3 Mpx) on its GPU.</p>",
        "<h2>Cost growth</h2><p>Fitted exponents k of time ∝ size<sup>k</sup>: "
        + ", ".join(f"{esc(s)} {num(v)}" for s, v in data["growth"].items())
        + (f". <b>Super-linear: {esc(', '.join(sl))}</b>" if sl else ". Nothing super-linear.") + "</p>",
        img("growth", _plot_growth(data))])


def build_bench_report(data: dict, out_path) -> Path:
    """Write the bench page of ``data`` (a ``bench.json`` dict) to ``out_path``; returns ``out_path``."""
    out_path = Path(out_path)
    head = [f"<h1>decorval bench: {esc(data['backend'])} on {esc(data['device'])}</h1>",
            f"<p class='small'>{data['threads']} threads; median of {data['repeats']} calls after one warm-up call "
            f"(whose extra time, mostly JIT compilation, is the 'jit' column); versions "
            f"{esc(str(data['versions']))}."
            + (" GPU (cuda): not measured on this machine." if data["backend"] != "cuda" else "") + "</p>"]
    sections = [_stages(data), _operator(data), _baselines(data), _supersample_trade(data), _techniques(data),
                _forward_and_growth(data)]
    out_path.write_text(html_page("decorval bench", head + [s for s in sections if s is not None]))
    return out_path
