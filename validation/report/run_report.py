"""The run report, ``report.html``: a header with the summary, then each section of :data:`SECTIONS`.

A section is a function ``(data, ctx) -> str | None`` of the results dict and the
:class:`~.context.ReportContext`: its HTML, or None when the results hold nothing for it (a suite
without images, Pareto sweep or stability checks, say). The page shows the sections in the order of
:data:`SECTIONS`; a new section is one function here.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.scoring import Z_RESOLVED
from ..analysis.summary import rel_error
from . import accuracy, envmaps, gt_check, images, ladder, noise, physical, stability, stages, sweep, techniques
from .compare import gate_banner
from .context import ReportContext
from .page import esc, html_page

#: The sections of the run report, in the order they appear.
SECTIONS = (
    accuracy.env_tables,
    ladder.ladder_section,
    stages.stages_section,
    gt_check.gt_check_section,
    physical.physical_section,
    accuracy.error_plot,
    accuracy.absolute_plot,
    images.images_section,
    sweep.pareto_section,
    techniques.techniques_section,
    noise.gt_noise_section,
    stability.stability_section,
    envmaps.envmaps_section,
    envmaps.settings_section,
)


def header(data, ctx) -> str:
    """Title and summary: the size of the suite, the median and largest error, how many the GT resolves (over the
    cases whose GT is not suspect)."""
    cases = data["cases"]
    trusted = [c for c in cases if not c.get("gt_suspect")]
    n_res = sum(1 for c in trusted if c["error"]["z"] is not None and abs(c["error"]["z"]) > Z_RESOLVED)
    rels = np.abs([rel_error(c) for c in trusted])
    rels = rels[np.isfinite(rels)]
    errors = (f"Median |relative luminance error| {100 * np.median(rels):.2f}%, max {100 * rels.max():.2f}%."
              if len(rels) else "No case has a defined error with a GT that is not suspect.")
    left_out = (f" ({len(cases) - len(trusted)} GT-suspect cases left out of these figures)"
                if len(trusted) < len(cases) else "")
    h = [f"<h1>decorval accuracy report: suite <code>{esc(data['suite']['name'])}</code></h1>",
         f"<p>{len(cases)} cases ({len(ctx.mats)} materials × {len(ctx.envs)} env maps × {len(ctx.thetas)} θ × "
         f"{len(ctx.phis)} φ), GT {data['suite']['spp']} spp × {data['suite']['gt_pixels']}² pixels. "
         f"{errors} {n_res} of {len(trusted)} errors are resolved by the GT "
         f"(|z| &gt; {Z_RESOLVED:g}, z = error / GT standard error); the rest are within GT noise{left_out}.</p>"]
    engine = [f"<code>{esc(em['name'])}</code>: {esc(envmaps.engine_text(em['engine'], prefix=False))}" for em in data["envmaps"]
              if em.get("engine")]
    if engine:
        h.append("<p><b>These errors are of an engine's precomputation, not the model's own</b> (the ladder's "
                 "sh_diffuse, dp_filtered (or prefiltered_storage) and lut_storage parts show each engine stage's share):<br>"
                 + "<br>".join(engine) + "</p>")
    frames = [esc(em["name"]) for em in data["envmaps"] if em.get("ldr_frame")]
    if frames:
        h.append(f"<p><b>Lit by 8-bit LDR camera frames</b> ({', '.join(frames)}) through the model's inverse tone "
                 "mapping: GT and model share that reconstruction, so these errors are of the shading, and the "
                 "lighting itself is a reconstruction.</p>")
    for banner in (gt_check.suspect_banner(data), gate_banner(data, ctx.results_dir)):
        if banner is not None:
            h.append(banner)
    if data.get("finished") is None:
        h.append("<p><b>This run did not finish; the report shows the cases done so far.</b></p>")
    return "\n".join(h)


def build_report(data: dict, out_path, results_dir=None) -> Path:
    """Write the HTML report of ``data`` (a results dict) to ``out_path``.

    Parameters
    ----------
    data : dict
        The results, as :func:`validation.records.results.read_results` returns them.
    out_path : path-like
        The HTML file to write.
    results_dir : path-like, optional
        The directory the paths in the results (the image cases' PNGs) are relative to: the results
        file's directory. Defaults to the directory of ``out_path``.

    Returns
    -------
    Path
        ``out_path``.
    """
    out_path = Path(out_path)
    ctx = ReportContext.of(data, out_path.parent if results_dir is None else results_dir)
    body = [header(data, ctx)]
    body += [s for s in (section(data, ctx) for section in SECTIONS) if s is not None]
    out_path.write_text(html_page(f"decorval: {data['suite']['name']}", body))
    return out_path
