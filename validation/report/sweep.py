"""Speed against accuracy: the Pareto plot of error versus measured cost and the table of every setting,
as a section of the run report (``pareto`` in the suite) and as the page of ``decorval sweep``/``tune``."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from ..analysis.pareto import pareto_front
from .page import esc, figure_png, html_page, img, log_log_axes


def _vary_text(vary) -> str:
    return "; ".join(f"<code>{esc(k)}</code> ∈ {esc(str(v))}" for k, v in vary)


def _sort_key(v):
    """Numbers first, in order, then the rest by their text."""
    return (0, v, "") if isinstance(v, (int, float)) else (1, 0, str(v))


def point_labels(data, front) -> list:
    """``(index, text)`` of the points the plot labels: the front's only (in cost order), with the settings
    beyond the first varied key (the colour); the table below the plot names every point. Labelling every
    point made the labels of a dense sweep overlap."""
    keys = [k for k, _ in data["vary"]][1:]
    if not keys:
        return []
    pts = data["points"]
    return [(i, ", ".join(f"{k.split('.')[-1]}={pts[i]['settings'][k]}" for k in keys))
            for i in sorted(front, key=lambda i: pts[i]["frame_ms"])]


def _plot(data, front, chosen) -> str:
    """p95 error against frame cost of every point, coloured by the first varied key (base64 PNG)."""
    pts, keys = data["points"], [k for k, _ in data["vary"]]
    first = keys[0] if keys else None
    vals = sorted({p["settings"].get(first) for p in pts}, key=_sort_key) if first else [None]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    for j, v in enumerate(vals):
        sel = [p for p in pts if not first or p["settings"].get(first) == v]
        ax.plot([p["frame_ms"] for p in sel], [100 * p["p95_rel_error"] for p in sel], "o", ms=6,
                color=colors[j % len(colors)], label=f"{first} = {v}" if first else "settings")
    fr = [pts[i] for i in sorted(front, key=lambda i: pts[i]["frame_ms"])]
    ax.plot([p["frame_ms"] for p in fr], [100 * p["p95_rel_error"] for p in fr], "k--", lw=1, label="Pareto front")
    for n, (i, lab) in enumerate(point_labels(data, front)):  # alternately above and below: no overlaps
        ax.annotate(lab, (pts[i]["frame_ms"], 100 * pts[i]["p95_rel_error"]), fontsize=7,
                    xytext=(4, 5 if n % 2 == 0 else -11), textcoords="offset points")
    if chosen is not None:
        ax.plot([chosen["frame_ms"]], [100 * chosen["p95_rel_error"]], "*", ms=16, color="gold", mec="k",
                label="tuned choice")
    ax.axhline(100 * data["gt_mean_rel_stderr"], color="0.5", ls=":", label="mean GT noise (1σ)")
    log_log_axes(ax, "measured frame cost: precompute per env map + shading 1 Mpx (ms, 2 CPU cores)",
                 "p95 |relative luminance error| over cases (%)")
    fig.tight_layout()
    return figure_png(fig)


def _table(data, front) -> list:
    pts, keys = data["points"], [k for k, _ in data["vary"]]
    h = ["<table><tr>" + "".join(f"<th>{esc(k)}</th>" for k in keys)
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
    return h


def sweep_body(data: dict, chosen: dict | None = None) -> str:
    """The Pareto plot (with the ``chosen`` point starred, if any) and the table of every point."""
    front = set(pareto_front(data["points"]))
    h = [img("pareto", _plot(data, front, chosen))] + _table(data, front)
    h.append("<p class='small'>Times are measured in this run on this machine; compare them only within one "
             "report.</p>")
    return "\n".join(h)


def pareto_section(data, ctx) -> str | None:
    """The run's own speed-accuracy sweep (the suite's ``pareto``), on the run's GT."""
    p = data.get("pareto")
    if not p:
        return None
    return "\n".join(["<h2>Speed–accuracy trade (Pareto)</h2>",
                      "<p class='small'>The real-time model rerun on this report's GT for every combination of "
                      + _vary_text(p["vary"])
                      + ". Cost measured in this run: precompute per env map + shading one megapixel.</p>",
                      sweep_body(p)])


def build_sweep_report(data: dict, out_path, chosen: dict | None = None) -> Path:
    """HTML for a sweep: Pareto plot of error versus measured cost, and the table of every setting."""
    out_path = Path(out_path)
    name = data["suite"]["name"]
    sections = [f"<h1>Speed–accuracy sweep: suite <code>{esc(name)}</code></h1>",
                f"<p>{len(data['cases'])} cases, GT {data['suite']['spp']} spp (mean GT relative standard error "
                f"{100 * data['gt_mean_rel_stderr']:.3f}%), {len(data['points'])} settings: "
                + _vary_text(data["vary"]) + ".</p>",
                sweep_body(data, chosen),
                "<p class='small'>Versions: "
                + ", ".join(f"{esc(k)} {esc(str(v))}" for k, v in data["versions"].items()) + ".</p>"]
    out_path.write_text(html_page(f"decorval sweep: {name}", sections))
    return out_path
