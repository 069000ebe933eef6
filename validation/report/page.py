"""What every page shares: the style sheet, the HTML document around the sections, figures as
embedded PNGs, the colour of an error cell and the formatting of numbers.

Used by the run report (:mod:`.run_report`), the sweep page (:mod:`.sweep`) and the bench page
(:mod:`.bench`).
"""
from __future__ import annotations

import base64
import html
import io
import math
import re

import matplotlib

matplotlib.use("Agg")  # pages are written without a display
import matplotlib.pyplot as plt  # noqa: E402

from ..analysis.error_scale import error_rgb, position  # noqa: E402
from ..analysis.scoring import Z_RESOLVED  # noqa: E402

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:1200px;color:#222}
h1{font-size:1.6em} h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}
td,th{border:1px solid #ccc;padding:4px 8px;text-align:right;vertical-align:top}
th{background:#f4f4f4} td.l,th.l{text-align:left}
.small{color:#555;font-size:0.85em} td .small{color:#333} .thumbs img{margin:4px;border:1px solid #ccc}
.thumbs figure{display:inline-block;margin:0 8px 8px 0;text-align:center}
img{max-width:100%;height:auto}
.suspect{color:#800;font-weight:bold;font-size:0.85em}
.warn{background:#fff3cd;border:1px solid #e0c060;padding:6px 10px}
"""

esc = html.escape


def html_page(title: str, sections) -> str:
    """The HTML document of ``title`` (plain text, escaped here) and ``sections`` (HTML strings, in order)."""
    head = (f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(title)}</title>"
            f"<style>{CSS}</style></head><body>")
    return "\n".join([head, *sections, "</body></html>"])


def log_log_axes(ax, xlabel: str, ylabel: str, legend_size: float | None = 7) -> None:
    """Both axes logarithmic, labelled, with a light grid on major and minor ticks (and the legend,
    unless ``legend_size`` is None): the frame of every cost and noise plot."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if legend_size is not None:
        ax.legend(fontsize=legend_size)


def figure_png(fig, dpi: int = 110) -> str:
    """A matplotlib figure as a base64 PNG (cropped to its content); the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def img(alt: str, png_b64: str, attrs: str = "") -> str:
    """An ``<img>`` embedding a base64 PNG; ``attrs`` are further attributes, written as given. Text that is
    not base64 (a results file may hold anything) embeds an empty picture, never markup."""
    if not isinstance(png_b64, str) or not _BASE64.fullmatch(png_b64):
        png_b64 = ""
    return f"<img alt='{esc(alt)}'{' ' + attrs if attrs else ''} src='data:image/png;base64,{png_b64}'>"


_BASE64 = re.compile(r"[A-Za-z0-9+/]*={0,2}")


def png_b64(data: bytes) -> str:
    """PNG bytes (a file's) as the base64 text :func:`img` embeds."""
    return base64.b64encode(data).decode()


#: Background of a cell whose error is within the GT's noise (|error| <= 2 GT standard errors).
NOISE_GREY = "rgb(224,224,224)"


def scale_position(rel: float) -> float:
    """Where |rel| lies on the cells' log scale (:func:`validation.analysis.error_scale.position`)."""
    return float(position(rel if rel is not None else float("nan")))


def cell_color(rel: float, noise: float | None = None) -> str:
    """Background of a cell of relative error ``rel`` on the error scale (:mod:`validation.analysis.error_scale`):
    white to orange (above the GT) or purple (below); grey when ``noise`` (the GT's relative standard error)
    is given and |rel| <= Z_RESOLVED noise (an error the GT does not resolve, as the report's text counts them)."""
    v = float("nan") if rel is None else float(rel)
    within = noise is not None and math.isfinite(noise) and math.isfinite(v) and abs(v) <= Z_RESOLVED * noise
    r, g, b = (int(round(c)) for c in error_rgb(v, within))
    return f"rgb({r},{g},{b})"


def scale_legend() -> str:
    """The cells' colour scale as a strip of swatches with their |error|."""
    cells = [("within GT noise", NOISE_GREY)]
    for sign in (-1, 1):
        for v in (0.001, 0.01, 0.1, 1.0):
            cells.append((f"{'−' if sign < 0 else '+'}{100 * v:g}%{'+' if v == 1.0 else ''}", cell_color(sign * v)))
    return ("<p class='small'>" + " ".join(f"<span style='background:{c};padding:1px 6px;border:1px solid #ccc;"
                                            f"color:#222'>{esc(t)}</span>" for t, c in cells) + "</p>")


def signed_pct(x, digits: int = 2) -> str:
    """A relative value as a signed percentage (``+1.23%``); ``n/a`` for None or not finite."""
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{100 * x:+.{digits}f}%"


def pct(x, digits: int = 1) -> str:
    """A fraction as a percentage (``12.3%``); ``n/a`` for None or not finite."""
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.{digits}f}%"


def num(x, spec: str = ".2f") -> str:
    """``x`` formatted by ``spec``; ``n/a`` for None (how results store NaN) or not finite."""
    return "n/a" if x is None or not math.isfinite(x) else format(x, spec)


def theta_headers(thetas, suffix: str = "") -> list:
    """Table header cells ``θ=..°`` of the view zeniths ``thetas``."""
    return [f"<th>θ={t:g}°{suffix}</th>" for t in thetas]


def panel_grid(n: int, width: float, height: float):
    """A figure of ``n`` panels, at most 3 a row, each ``width`` x ``height`` inches; (fig, flat list of axes).

    Panels past ``n`` are hidden.
    """
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    flat = [ax for row in axes for ax in row]
    for ax in flat[n:]:
        ax.axis("off")
    return fig, flat[:n]
