r"""Tests of many hypotheses at once: normal tail probabilities, Šidák's and Holm's corrections.

Used by the regression gate (:mod:`.gate`): a suite is one family of tests (its angle cases and images),
an image a family of pixels.

References
----------
- Holm, S. (1979). A simple sequentially rejective multiple test procedure. Scand. J. Statist. 6(2).
- Šidák, Z. (1967). Rectangular confidence regions for the means of multivariate normal distributions.
  JASA 62(318).
"""
from __future__ import annotations

import math

import numpy as np


def two_sided_p(z: float) -> float:
    """:math:`P(|Z| \\ge |z|)` of a standard normal."""
    return math.erfc(abs(z) / math.sqrt(2.0))


def z_for_p(p: float) -> float:
    """The |z| whose two-sided p-value is ``p`` (bisection of :func:`two_sided_p`; 0 < p <= 1)."""
    lo, hi = 0.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if two_sided_p(mid) > p else (lo, mid)
    return 0.5 * (lo + hi)


def sidak_p(p_min: float, n: int) -> float:
    """Šidák-adjusted p-value of the smallest of ``n`` independent p-values: :math:`1 - (1 - p)^n`."""
    return float(-math.expm1(n * math.log1p(-min(p_min, 1.0 - 1e-300)))) if p_min < 1.0 else 1.0


def sidak_level(alpha: float, n: int) -> float:
    """Per-test level of ``n`` independent tests whose family rate is ``alpha``: :math:`1 - (1-\\alpha)^{1/n}`."""
    return float(-math.expm1(math.log1p(-alpha) / n))


def holm(pvalues, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Holm's step-down procedure: (rejected, level) of each p-value, family-wise rate ``alpha``.

    The k-th smallest p-value (k = 0, 1, ...) is compared with :math:`\\alpha/(m - k)`; the first that
    is not below its level, and all larger ones, are kept. ``level`` is the threshold each p-value was
    (or would have been) compared with."""
    p = np.asarray(pvalues, float)
    m = p.size
    order = np.argsort(p, kind="stable")
    rejected = np.zeros(m, bool)
    level = np.zeros(m)
    going = True
    for k, i in enumerate(order):
        level[i] = alpha / (m - k)
        going = going and p[i] < level[i]
        rejected[i] = going
    return rejected, level
