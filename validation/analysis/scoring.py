r"""Scoring of a real-time estimate against noisy GT.

For one case with GT mean :math:`\hat L` (standard error :math:`\sigma`) and
real-time value :math:`L_{rt}`:

- ``abs`` = :math:`L_{rt} - \hat L` per RGB channel;
- ``rel`` = :math:`(L_{rt} - \hat L)/\hat L` per channel, and for the
  Rec.709 luminance :math:`Y = 0.2126R + 0.7152G + 0.0722B`;
- ``z`` = :math:`(Y_{rt} - \hat Y)/\sigma_Y`: the error in units of GT noise;
- ``gt_rel_stderr`` = :math:`\sigma_Y/\hat Y`: the GT noise in the same units as ``rel``.

An error is *resolved* when :math:`|z| > 3`; below that the GT cannot tell it
from noise and more GT samples are needed before reading anything into it.

Display-referred (:func:`display_record`): both values go through the same
tone mapping operator and exposure (:mod:`realtime_model.tone_mapping`) and
the sRGB encoding; ``code_diff`` is the largest per-channel difference in
8-bit code values (below 0.5 an 8-bit display shows the same colour), and
``gt_stderr_code`` the GT noise carried through the same curve.
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model.tone_mapping import display_encode, luminance

#: |z| beyond which an error is resolved by the GT.
Z_RESOLVED = 3.0


def _safe_rel(a, b):
    b = np.asarray(b, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(np.abs(b) > 0, (np.asarray(a, float) - b) / np.where(b == 0, 1, b), np.nan)
    return r


def error_record(rt_rgb, gt_rgb, gt_stderr_luminance: float) -> dict:
    """The ``error`` record of a case (see module docstring); None where undefined (GT zero, no noise)."""
    rt, gt = np.asarray(rt_rgb, float), np.asarray(gt_rgb, float)
    y_rt, y_gt = float(luminance(rt)), float(luminance(gt))
    def opt(v):  # undefined (GT of zero, no noise): None, so that NaN in results always means a bug
        v = float(v)
        return v if math.isfinite(v) else None
    z = (y_rt - y_gt) / gt_stderr_luminance if gt_stderr_luminance > 0 else float("nan")
    return {
        "rel": {"luminance": opt(_safe_rel(y_rt, y_gt)), "rgb": [opt(v) for v in _safe_rel(rt, gt)]},
        "abs": {"luminance": y_rt - y_gt, "rgb": [float(v) for v in rt - gt]},
        "z": opt(z),
        "gt_rel_stderr": opt(gt_stderr_luminance / y_gt) if y_gt > 0 else None,
    }


def display_record(rt_rgb, gt_rgb, gt_rel_stderr: float, exposure: float, operator: str, white: float) -> dict:
    """The ``error.display`` record of a case (module docstring); codes are 8-bit values, 0..255."""
    gt = np.asarray(gt_rgb, float)
    c_rt = 255.0 * display_encode(rt_rgb, exposure, operator, white)
    c_gt = 255.0 * display_encode(gt, exposure, operator, white)
    se = gt_rel_stderr if gt_rel_stderr is not None and np.isfinite(gt_rel_stderr) else 0.0
    c_hi = 255.0 * display_encode(gt * (1.0 + se), exposure, operator, white)
    return {"operator": operator, "exposure": float(exposure), "white": float(white),
            "gt_code": [float(v) for v in c_gt], "rt_code": [float(v) for v in c_rt],
            "code_diff": float(np.max(np.abs(c_rt - c_gt))), "gt_stderr_code": float(np.max(np.abs(c_hi - c_gt)))}
