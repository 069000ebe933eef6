"""The report's comparison of the specular techniques (``techniques`` of results.json): it reads the results only."""
from __future__ import annotations

import matplotlib.pyplot as plt

from .page import esc, figure_png, img

#: Colours of the techniques in the plot and the winner column.
COLOURS = {"fis_dp": "#1f77b4", "prefiltered": "#d62728", "tie": "#777777"}
LABELS = {"fis_dp": "filtered IS per pixel (fis_dp)", "prefiltered": "prefiltered chain (prefiltered)"}


def _plot(points, budget: float) -> str:
    """p95 error against frame cost, one line per technique, and the common budget (base64 PNG)."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for t in LABELS:
        ps = sorted((p for p in points if p["settings"]["specular.method"] == t), key=lambda p: p["frame_ms"])
        if ps:
            ax.plot([p["frame_ms"] for p in ps], [100 * p["p95_rel_error"] for p in ps], "o-", color=COLOURS[t],
                    label=LABELS[t])
            for p in ps:
                n = [v for k, v in p["settings"].items() if k != "specular.method"][0]
                ax.annotate(str(n), (p["frame_ms"], 100 * p["p95_rel_error"]), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.axvline(budget, color="0.4", ls="--", lw=1, label=f"budget both reach, {budget:.0f} ms")
    ax.set_xlabel("frame ms (precompute per frame + forward pass of 1 Mpx)", fontsize=8)
    ax.set_ylabel("p95 |relative error| (%), all cases", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return figure_png(fig, dpi=100)


def _cell(best) -> str:
    if best is None:
        return "<td colspan='3'>over the budget</td>"
    n = [v for k, v in best["settings"].items() if k != "specular.method"][0]
    return (f"<td>{100 * best['p95_rel_error']:.2f}%</td><td>{n}</td>"
            f"<td>{best['precompute_ms']:.0f} + {best['shade_ms_per_mpx']:.0f}</td>")


def techniques_section(data, ctx) -> str | None:
    """Per material x theta: each technique's error and cost at the common budget, and the winner."""
    t = data.get("techniques")
    if not t:
        return None
    lad = t["ladders"]
    rows = t["rows"]
    budget = rows[0]["budget_ms"] if rows else 0.0
    h = ["<h2 id='techniques'>Specular techniques at equal cost: filtered IS vs prefiltered split sum</h2>",
         "<p>Both techniques rerun on this report's GT, each at a ladder of its cost knob ("
         + "; ".join(f"<code>{esc(k)}</code>: <code>{esc(v['key'])}</code> = {', '.join(map(str, v['values']))}"
                     for k, v in lad.items())
         + "), every other knob as the suite sets it. Cost, measured in this run: precompute per frame + forward "
         f"pass of 1 Mpx. At the budget both reach, <b>{budget:.0f} ms</b>, each technique's least p95 |relative "
         "error| over the row's cases (every env map and φ); a tie where the two are within twice the row's GT "
         "relative standard error.</p>", img("techniques", _plot(t["points"], budget)),
         "<table><tr><th class='l'>material</th><th>θ</th><th>GT rel. s.e.</th>"
         + "".join(f"<th>{k}<br>p95</th><th>{k}<br>{esc(v['key'].split('.')[-1])}</th><th>{k}<br>pre + fwd ms</th>"
                   for k, v in lad.items())
         + "<th>winner</th></tr>"]
    for r in rows:
        w = r["winner"]
        h.append(f"<tr><td class='l'>{esc(r['material'])}</td><td>{r['theta_deg']:g}°</td>"
                 f"<td>{100 * r['gt_rel_stderr']:.2f}%</td>" + "".join(_cell(r.get(k)) for k in lad)
                 + f"<td style='color:{COLOURS.get(w, '#000')};font-weight:bold'>{esc(w)}</td></tr>")
    h.append("</table>")
    wins = {k: sum(1 for r in rows if r["winner"] == k) for k in (*lad, "tie")}
    h.append("<p class='small'>Wins: " + ", ".join(f"{esc(k)} {n}" for k, n in wins.items())
             + f" of {len(rows)} rows. Times are this machine's; compare them only within one report.</p>")
    return "\n".join(h)
