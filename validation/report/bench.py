"""The bench page: ``bench.json`` of ``decorval bench`` as HTML (it reads the bench's results only)."""
from __future__ import annotations

from pathlib import Path

from ..records.bench import SEED_SIZES, SEED_FORWARD_4K_MS, SEED_TABLE_1, STAGES


def _plot_growth(data) -> str:
    import base64
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    keys = list(data["sizes"])
    xs = [data["sizes"][k]["texels"] for k in keys]
    for s in STAGES:
        axes[0].plot(xs, [data["sizes"][k]["stages"][s]["median_ms"] for k in keys], "o-", ms=4,
                     label=f"{s} (k={data['growth'][s]:.2f})")
    axes[0].plot(xs, [data["sizes"][k]["floor"]["median_ms"] for k in keys], "k:", label="streaming floor")
    axes[0].plot(xs, [data["sizes"][k]["numpy"]["total"]["median_ms"] for k in keys], "k--", label="numpy total")
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlabel("env map texels")
    axes[0].set_ylabel("ms (median)")
    axes[0].legend(fontsize=6)
    axes[0].grid(alpha=0.3, which="both")
    fw = data["forward"]["ms_per_mpx"]
    ns = [int(n) for n in fw]
    axes[1].plot(ns, [fw[str(n)]["median_ms"] for n in ns], "o-")
    axes[1].set_xscale("log")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("filtered samples per pixel")
    axes[1].set_ylabel("ms per million pixels")
    axes[1].set_title(f"forward pass (k={data['growth']['forward vs samples']:.2f})", fontsize=9)
    axes[1].grid(alpha=0.3, which="both")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def build_bench_report(data: dict, out_path) -> Path:
    import html
    out_path = Path(out_path)
    h = ["<!doctype html><html><head><meta charset='utf-8'><title>decorval bench</title><style>"
         "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px}table{border-collapse:collapse}"
         "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f4f4f4}td.l,th.l{text-align:left}"
         ".small{color:#666;font-size:0.85em}</style></head><body>",
         f"<h1>decorval bench: {html.escape(data['backend'])} on {html.escape(data['device'])}</h1>",
         f"<p class='small'>{data['threads']} threads; median of {data['repeats']} calls after one warm-up call "
         f"(whose extra time, mostly JIT compilation, is the 'jit' column); versions "
         f"{html.escape(str(data['versions']))}."
         + (" GPU (cuda): not measured on this machine." if data["backend"] != "cuda" else "") + "</p>",
         "<h2>Precompute per live frame, beside the seed's Table 1</h2><table><tr><th class='l'>stage</th>"]
    keys = list(data["sizes"])
    for k in keys:
        h.append(f"<th>{k}<br>ours (min–max)</th><th>jit</th>")
    for k in SEED_SIZES:
        h.append(f"<th>{k}<br>seed</th>")
    h.append("</tr>")
    for s in STAGES:
        h.append(f"<tr><td class='l'>{s}</td>")
        for k in keys:
            t = data["sizes"][k]["stages"][s]
            h.append(f"<td>{t['median_ms']:.2f} ({t['min_ms']:.2f}–{t['max_ms']:.2f})</td><td>{t['jit_ms']:.0f}</td>")
        h += [f"<td>{v:g}</td>" for v in SEED_TABLE_1[s]]
        h.append("</tr>")
    h.append("</table><h2>Against the baselines (same input, same machine)</h2><table><tr><th class='l'>size</th>"
             "<th>streaming floor ms</th><th>total / floor</th><th>numpy total ms</th><th>numpy / ours</th></tr>")
    for k in keys:
        d = data["sizes"][k]
        h.append(f"<tr><td class='l'>{k}</td><td>{d['floor']['median_ms']:.2f}</td>"
                 f"<td>{d['ratios']['total_over_floor']:.1f}×</td><td>{d['numpy']['total']['median_ms']:.0f}</td>"
                 f"<td>{d['ratios']['numpy_over_total']:.1f}×</td></tr>")
    h.append("</table><p class='small'>Targets (CPU, 2048×1024): total within 3× the floor, and at least 20× faster "
             "than numpy. The floor is the faster of two full reads of the map ("
             + "; ".join(f"{html.escape(k)}: " + ", ".join(f"{m} {v:.2f} ms" for m, v in
                                                         data["sizes"][k]["floor"].get("methods", {}).items())
                         for k in keys) + ").</p>")
    tr = data.get("supersample_trade")
    if tr:
        h.append(f"<h2>What the dual paraboloid's supersampling costs, and buys</h2><p>Precompute total on the "
                 f"{tr['size']} bench map at each <code>dp.supersample</code> (lookups per texel side of level 0; "
                 f"default {tr['default']}), beside each level's RMS difference from a {tr['reference_supersample']}²-"
                 f"lookup build of the captured map <code>{html.escape(str(tr['map']))}</code>, relative to the "
                 f"level's mean.</p><table><tr><th>dp.supersample</th><th>total ms</th><th>total / floor</th>"
                 f"<th>level 0</th><th>level 2</th><th>level 4</th></tr>")
        fl = data["sizes"].get(tr["size"], {}).get("floor", {}).get("median_ms")
        for sub, row in tr["rows"].items():
            t = row["total"]["median_ms"]
            e = row.get("level_rms_error", {})
            h.append(f"<tr><td>{sub}</td><td>{t:.2f}</td><td>{(t / fl if fl else float('nan')):.1f}×</td>"
                     + "".join(f"<td>{100 * e[k]:.1f}%</td>" if k in e else "<td>–</td>" for k in ("0", "2", "4"))
                     + "</tr>")
        h.append("</table>")
    fw = data["forward"]["ms_per_mpx"]
    h.append(f"<h2>Forward shading pass</h2><p>ms per million shaded pixels ({data['forward']['size']} map): "
             + ", ".join(f"{n} samples: {fw[n]['median_ms']:.0f}" for n in fw)
             + f". The seed: {SEED_FORWARD_4K_MS} ms for a 4K frame (8.3 Mpx) on its GPU.</p>")
    sl = data.get("super_linear") or []
    h.append(f"<h2>Cost growth</h2><p>Fitted exponents k of time ∝ size<sup>k</sup>: "
             + ", ".join(f"{html.escape(s)} {v:.2f}" for s, v in data["growth"].items())
             + (f". <b>Super-linear: {html.escape(', '.join(sl))}</b>" if sl else ". Nothing super-linear.") + "</p>")
    h.append(f"<img alt='growth' src='data:image/png;base64,{_plot_growth(data)}'>")
    h.append("</body></html>")
    out_path.write_text("\n".join(h))
    return out_path
