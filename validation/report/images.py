"""The image cases: their metrics beside the noise floor, the GT noise of the images, and GT, real-time
and error pictures side by side (the PNGs the run wrote beside the results)."""
from __future__ import annotations

from ..analysis.scoring import Z_RESOLVED
from .page import cell_color, esc, img, png_b64, scale_legend, signed_pct

INTRO = ("<p>The decor covers the table's display; the eye is tracked and the camera is Kooima's off-axis "
         "projection through the display (the seed's figure-6 views and grazing ones). GT and real-time shader "
         "render the same pixels with the same sensor, film, box filter and samples (<code>decor_rt</code> "
         "integrator). Per image: the signed mean and mean |relative luminance error|, its 95th percentile, "
         "the relMSE in excess of the GT noise's, ΔE<sub>ITP</sub> (BT.2124, at 203 cd/m² for exposed 1.0) and "
         "HDR-FLIP; in brackets the same metric between two independent GT renders (the noise floor). "
         "<b>Model error</b>: the model's GT image against the physical counterpart (Mitsuba's "
         "<code>principled</code> dielectric blended by the metallic map with <code>roughconductor</code> of the "
         "decor's measured metal, in <code>normalmap</code>; same seed, so their noise largely cancels).</p>")
HEADER = ("<table><tr><th class='l'>decor</th><th class='l'>env</th><th class='l'>view</th><th>mean rel</th>"
          "<th>mean |rel|</th><th>p95 |rel|</th><th>relMSE excess</th><th>ΔE<sub>ITP</sub> mean</th>"
          "<th>HDR-FLIP</th><th>GT σ/px</th><th>model error: mean rel, ΔE<sub>ITP</sub></th></tr>")
#: The pictures of an image case: (alt text, key of its PNG in the record's ``files``).
PICTURES = (("gt", "gt_png"), ("rt", "rt_png"), ("error", "error_png"))


def _floor(nf: dict, k: str, pct: bool = True) -> str:
    """The noise floor of metric ``k`` in brackets, or nothing when the record has none."""
    if k not in nf:
        return ""
    return f" <span class='small'>({100 * nf[k]:.1f}%)</span>" if pct else f" <span class='small'>({nf[k]:.3g})</span>"


def _row(r) -> str:
    mt, nf = r["metrics"], r.get("noise_floor", {})
    me = (r.get("physical") or {}).get("model_error")
    return (f"<tr><td class='l'>{esc(r['decor'])}</td><td class='l'>{esc(r['envmap'])}</td>"
            f"<td class='l'>{esc(r['view'])}</td>"
            f"<td style='background:{cell_color(mt['mean_rel'])}'>{signed_pct(mt['mean_rel'], digits=1)}</td>"
            f"<td>{100 * mt['mean_abs_rel']:.1f}%{_floor(nf, 'mean_abs_rel')}</td>"
            f"<td>{100 * mt['p95_abs_rel']:.1f}%{_floor(nf, 'p95_abs_rel')}</td>"
            f"<td>{mt['rel_mse_excess']:.4f}</td>"
            f"<td>{mt['delta_E_ITP_mean']:.2f}{_floor(nf, 'delta_E_ITP_mean', False)}</td>"
            f"<td>{mt['flip_hdr_mean']:.3f}{_floor(nf, 'flip_hdr_mean', False)}</td>"
            f"<td>{100 * mt['gt_rel_stderr_median']:.1f}%</td>"
            + (f"<td style='background:{cell_color(me['mean_rel'])}'>{signed_pct(me['mean_rel'], digits=1)}, "
               f"{me['delta_E_ITP_mean']:.2f}</td>" if me else "<td>–</td>")
            + "</tr>")


def _noise(nz) -> list:
    if not nz:
        return []
    return ["<p>GT noise of the images: median per-pixel relative standard error "
            f"{100 * nz['worst_median_rel_stderr']:.1f}% in the worst image at {nz['spp']} spp; target "
            f"{100 * nz['target']:g}% " + ("met." if nz["met"] else
                                          f"<b>not met</b>: {nz['spp_needed']} spp would reach it.") + "</p>"]


#: The largest picture a report embeds.
MAX_PNG_BYTES = 64 * 2 ** 20


def _png(results_dir, rel) -> bytes:
    """The bytes of a PNG a record names, relative to the results directory: a path that leaves it, a file
    that is not a regular one or not a PNG is a ValueError (the report says the picture is missing)."""
    from ..io.files import inside, read_input
    p = inside(results_dir, rel)
    if p is None:
        raise ValueError(f"{rel}: outside the results directory")
    data = read_input(p, "picture", MAX_PNG_BYTES)
    if not data.startswith(b"\x89PNG\r\n\x1a\n"):
        raise ValueError(f"{rel}: not a PNG")
    return data


#: Width of each picture of an image case on the page (CSS pixels; a small film is scaled up, pixelated).
PANEL_PX = 360


def _pictures(r, results_dir) -> str:
    """GT, real-time and error PNGs of one image case, read from the results directory; each links to its
    file (the film's own pixels, to open at full size)."""
    try:
        pngs = [(alt, _png(results_dir, r["files"][key]), r["files"][key]) for alt, key in PICTURES]
        attrs = f"width='{max(PANEL_PX, int(r['width']))}' style='image-rendering:pixelated'"
    except (KeyError, OSError, TypeError, ValueError):  # older results, or files moved away: the table still stands
        return f"<figure>(images of {esc(r['decor'])} / {esc(r['view'])} not found)</figure>"
    links = "".join(f"<a href='{esc(rel)}' target='_blank' title='{esc(alt)}: open at full film size'>"
                    f"{img(alt, png_b64(png), attrs)}</a>" for alt, png, rel in pngs)
    return (f"<figure>{links}<figcaption>"
            f"<code>{esc(r['decor'])}</code> / <code>{esc(r['envmap'])}</code> / <code>{esc(r['view'])}</code>"
            "</figcaption></figure>")


def images_section(data, ctx) -> str | None:
    """Image cases: metrics beside their noise floor, and GT, real-time and error side by side."""
    ims = data.get("images")
    if not ims:
        return None
    h = ["<h2>Images: what the person at the table sees</h2>", INTRO, HEADER]
    h += [_row(r) for r in ims]
    h.append("</table>")
    h += _noise(data.get("images_noise"))
    disp = (data.get("settings") or {}).get("display") or {}
    op = {"reinhard": "Reinhard", "clamp": "clipped"}.get(disp.get("operator"), str(disp.get("operator", "Reinhard")))
    white = f", white {disp['white']:g}" if disp.get("white") else ""
    h.append(f"<p class='small'>GT, real-time ({esc(op)}{esc(white)}, the env map's key exposure) and the signed "
             "relative luminance error on the tables' scale (log magnitude; orange above the GT, purple below), grey "
             f"where the difference is within {Z_RESOLVED:g}σ of the GT's per-pixel noise (not resolved by it). "
             "Click a picture for its file.</p>")
    h.append(scale_legend())
    h.append("<div class='thumbs'>")
    h += [_pictures(r, ctx.results_dir) for r in ims]
    h.append("</div>")
    return "\n".join(h)
