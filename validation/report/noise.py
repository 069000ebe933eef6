"""The ground truth's own noise: which errors it cannot resolve, what more samples would buy, and the
noise study (GT relative standard error against spp)."""
from __future__ import annotations

import matplotlib.pyplot as plt

from .page import figure_png, img, log_log_axes


def _check(chk: dict) -> str:
    if not chk["cases_below"]:
        return f"<p>Every error is at least {chk['factor']:g}× the GT standard error.</p>"
    more = (f" Raising <code>spp</code> to {chk['spp_needed']} would resolve those above "
            f"{100 * chk['min_error_to_resolve']:g}%." if chk.get("spp_needed") else "")
    return (f"<p><b>Warning:</b> {chk['cases_below']} of {chk['cases']} errors are smaller than "
            f"{chk['factor']:g}× their GT standard error, so the GT cannot measure them well; errors above "
            f"≈{100 * (chk.get('resolved_above') or 0):.2f}% are resolved.{more}</p>")


def _study_plot(study: list) -> str:
    """GT relative standard error against spp per material, with the spp^-1/2 of Monte Carlo (base64 PNG)."""
    fig, ax = plt.subplots(figsize=(5.4, 3.8))
    for st in study:
        ax.plot(st["spp"], [100 * v for v in st["rel_stderr"]], "o-", ms=4,
                label=f"{st['material']} (slope {st['exponent']:.2f})")
    s0 = study[0]
    ref = [100 * s0["rel_stderr"][-1] * (x / s0["spp"][-1]) ** -0.5 for x in s0["spp"]]
    ax.plot(s0["spp"], ref, "k:", lw=1, label="∝ spp^-1/2")
    log_log_axes(ax, "GT samples per pixel", "GT relative standard error (%)")
    fig.tight_layout()
    return figure_png(fig)


def gt_noise_section(data, ctx) -> str | None:
    """The GT noise check of the run's errors and, if the run made it, the noise study."""
    g = data.get("gt_noise")
    if not g:
        return None
    h = ["<h2>Ground-truth noise</h2>", _check(g["check"])]
    if g.get("study"):
        h.append("<p class='small'>One case per material re-rendered at fractions of the suite's spp: the GT noise "
                 "falls as spp<sup>−1/2</sup>, so 4× the samples halve it.</p>")
        h.append(img("gt noise", _study_plot(g["study"])))
    return "\n".join(h)
