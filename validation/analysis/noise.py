"""How well the GT resolves the errors it measures, and what more samples would buy.

Monte Carlo noise falls as :math:`\\sigma \\propto \\mathrm{spp}^{-1/2}`, so the spp that brings a
relative standard error :math:`\\sigma` down to a target :math:`t` is :math:`\\mathrm{spp}\\,(\\sigma/t)^2`.
"""
from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

#: GT noise should be this many times below the error it measures.
GT_NOISE_FACTOR = 5.0
#: Errors smaller than this (relative) are not worth more GT samples.
MIN_ERROR_TO_RESOLVE = 0.002


def gt_noise_check(cases: list, spp: int) -> dict:
    """Cases whose |error| is below GT_NOISE_FACTOR times their GT noise, and what more spp would buy.

    ``resolved_above`` is GT_NOISE_FACTOR times the median GT relative standard error: errors
    above it are measured well. ``spp_needed`` is the spp that would resolve every weak error
    of at least :data:`MIN_ERROR_TO_RESOLVE`.
    """
    weak, need = 0, 0
    noise = []
    for c in cases:
        rel, se = c["error"]["rel"]["luminance"], c["error"]["gt_rel_stderr"]
        if rel is None or se is None or not se > 0:
            continue
        rel = abs(rel)
        noise.append(se)
        if rel < GT_NOISE_FACTOR * se:
            weak += 1
            if rel >= MIN_ERROR_TO_RESOLVE:
                need = max(need, int(math.ceil(spp * (GT_NOISE_FACTOR * se / rel) ** 2)))
    return {"factor": GT_NOISE_FACTOR, "cases_below": weak, "cases": len(cases),
            "resolved_above": float(GT_NOISE_FACTOR * np.median(noise)) if noise else None,
            "spp_needed": need or None, "min_error_to_resolve": MIN_ERROR_TO_RESOLVE}


def images_noise(images: list, spp: int, target: float) -> dict:
    """The image cases' per-pixel GT noise against ``images.noise_target``, and the spp that reaches it.

    ``spp_needed`` = spp (worst median per-pixel relative standard error / target)^2.
    """
    worst = max((r["metrics"]["gt_rel_stderr_median"] for r in images), default=0.0)
    need = int(math.ceil(spp * (worst / target) ** 2)) if worst > 0 else spp
    return {"target": target, "worst_median_rel_stderr": worst, "spp": spp,
            "spp_needed": max(need, 2), "met": worst <= target}


def noise_exponent(spps, rel_stderr) -> float:
    """k of the fit sigma ~ spp^k in log-log (Monte Carlo predicts -1/2); NaN if a value is not finite."""
    if not np.all(np.isfinite(rel_stderr)):
        return float("nan")
    return float(np.polyfit(np.log(spps), np.log(rel_stderr), 1)[0])


def max_abs_z_of_noise(n: int, level: float = 0.95) -> float:
    """The |z| that the largest of ``n`` independent standard normal |z| stays below with probability ``level``."""
    p = 1.0 - level ** (1.0 / max(n, 1))
    return NormalDist().inv_cdf(1.0 - p / 2.0)
