"""The colour scale of a signed relative error, shared by the report's table cells and the error images.

|error| on a log axis from :data:`LOW` (white) to :data:`HIGH` and beyond (full colour), so that 0.1 %,
1 %, 10 % and 100 % are equally spaced; orange where the real-time value is above the GT, purple below
(ColorBrewer's PuOr, a colour-blind-safe diverging pair), light enough for dark text throughout; grey where
the error is within the GT's noise (|error| <= 2 standard errors).
"""
from __future__ import annotations

import numpy as np

LOW, HIGH = 0.001, 1.0
WHITE = np.array([247.0, 247.0, 247.0])
ABOVE = np.array([230.0, 145.0, 56.0])  # PuOr's orange and purple at the light end of their ramps
BELOW = np.array([153.0, 142.0, 195.0])
GREY = np.array([224.0, 224.0, 224.0])


def position(rel) -> np.ndarray:
    """Where |rel| lies on the scale: 0 at :data:`LOW` and below (and for NaN), 1 at :data:`HIGH` and above."""
    a = np.abs(np.asarray(rel, dtype=np.float64))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.log10(np.maximum(a, LOW) / LOW) / np.log10(HIGH / LOW)
    return np.where(np.isfinite(t), np.clip(t, 0.0, 1.0), 0.0)


def error_rgb(rel, within_noise=None) -> np.ndarray:
    """The scale's colour of each ``rel`` (any shape), ``(..., 3)`` float in 0..255; :data:`GREY` where
    ``within_noise`` (a boolean array of the same shape) is set."""
    rel = np.asarray(rel, dtype=np.float64)
    t = position(rel)[..., None]
    end = np.where((np.nan_to_num(rel) >= 0)[..., None], ABOVE, BELOW)
    out = WHITE + (end - WHITE) * t
    if within_noise is not None:
        out = np.where(np.asarray(within_noise, bool)[..., None], GREY, out)
    return out
