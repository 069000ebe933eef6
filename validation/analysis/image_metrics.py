r"""Image metrics of a real-time image against its GT, over the pixels.

:func:`image_metrics`, on luminance Y unless said:

- ``rel_mse`` :math:`= \mathrm{mean}\,(Y_{rt} - Y_{gt})^2/(Y_{gt}^2 + \epsilon)`,
  :math:`\epsilon = 10^{-4}\,\bar Y_{gt}^2`; ``noise_rel_mse``, the same
  with the GT variance in the numerator (what GT noise alone contributes), and
  ``rel_mse_excess`` = their difference, an unbiased estimate of the relMSE
  against the noise-free GT;
- ``mean_abs_rel`` and ``p95_abs_rel`` of :math:`(Y_{rt} - Y_{gt})/Y_{gt}`;
- ``delta_E_ITP_mean``/``_p95`` (ITU-R BT.2124; colour-science's ``ITP``) on
  absolute luminance: radiance times the display exposure k (the map's key
  metering, :mod:`realtime_model.tone_mapping`) times 203 cd/m² (BT.2408's HDR
  reference white), converted to BT.2020 — 1 is about a just-noticeable difference;
- ``flip_hdr_mean``: HDR-FLIP (Andersson et al. 2021, NVIDIA ``flip-evaluator``)
  on the same exposed linear values, at its default 67 pixels per degree.
"""
from __future__ import annotations

import warnings

import numpy as np

from realtime_model.tone_mapping import luminance

#: HDR reference white (ITU-R BT.2408), cd/m^2, for display-exposed linear 1.0.
REFERENCE_WHITE = 203.0
#: relMSE's epsilon, relative to the squared mean GT luminance.
REL_MSE_EPS = 1e-4


def _ictcp(rgb709, scale):
    import colour
    rgb2020 = colour.RGB_to_RGB(np.maximum(rgb709, 0.0) * scale, colour.RGB_COLOURSPACES["sRGB"],
                                colour.RGB_COLOURSPACES["ITU-R BT.2020"], apply_cctf_decoding=False,
                                apply_cctf_encoding=False)
    return colour.RGB_to_ICtCp(np.maximum(rgb2020, 0.0))


def image_metrics(gt: np.ndarray, rt: np.ndarray, gt_stderr_y: np.ndarray, exposure: float) -> dict:
    """The metrics of the module docstring; ``exposure`` is the display exposure k of the env map."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
        import flip_evaluator as flip
        yg, yr = luminance(gt), luminance(rt)
        eps = REL_MSE_EPS * float(np.mean(yg)) ** 2
        rel = (yr - yg) / np.maximum(yg, 1e-12)
        dE = colour.delta_E(_ictcp(gt, exposure * REFERENCE_WHITE), _ictcp(rt, exposure * REFERENCE_WHITE),
                            method="ITP")
        _, flip_mean, _ = flip.evaluate(np.ascontiguousarray((gt * exposure).astype(np.float32)),
                                        np.ascontiguousarray((rt * exposure).astype(np.float32)), "HDR",
                                        applyMagma=False)
    rel_mse = float(np.mean((yr - yg) ** 2 / (yg ** 2 + eps)))
    noise = float(np.mean(gt_stderr_y ** 2 / (yg ** 2 + eps)))
    return {"rel_mse": rel_mse, "noise_rel_mse": noise, "rel_mse_excess": rel_mse - noise,
            "mean_rel": float(np.mean(rel)), "mean_abs_rel": float(np.mean(np.abs(rel))),
            "p95_abs_rel": float(np.quantile(np.abs(rel), 0.95)),
            "delta_E_ITP_mean": float(np.mean(dE)), "delta_E_ITP_p95": float(np.quantile(dE, 0.95)),
            "flip_hdr_mean": float(flip_mean),
            "gt_rel_stderr_median": float(np.median(gt_stderr_y / np.maximum(yg, 1e-12)))}
