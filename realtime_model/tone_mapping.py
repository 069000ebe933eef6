r"""Tone mapping for display-referred metrics, and the sRGB transfer functions.

Display-referred comparison applies one operator, with one exposure, to GT and
to the real-time value, then encodes for an 8-bit sRGB display; a difference
smaller than half a code value cannot be seen on such a display.

Conventions (pinned by ``tests/realtime_model/test_tone_mapping.py``):

- Input is linear Rec.709 RGB radiance (scene units), last axis RGB.
- Exposure is a scale :math:`k` on radiance. :func:`key_exposure` meters a map
  the way Reinhard et al. (2002) do: the solid-angle-weighted log-average
  luminance :math:`\bar L_w = \exp\big(\sum_t \Delta\omega_t \log(\delta + Y_t)
  / 4\pi\big)` (eq. 1) is mapped to the key :math:`a` (0.18, middle grey),
  :math:`k = 2^{EV} a / \bar L_w`.
- Operators act on luminance and keep chromaticity (colour scaled by
  :math:`L_d/L`), then each channel is clipped to [0, 1] and sRGB-encoded:

  ``reinhard``  :math:`L_d = L\,(1 + L/L_{white}^2)/(1 + L)` with :math:`L = kY`
                (eq. 4; eq. 3, :math:`L/(1+L)`, when ``white`` is 0)
  ``clamp``     :math:`L_d = L` (exposure and clipping only)

References
----------
- Reinhard, E., Stark, M., Shirley, P., Ferwerda, J. (2002). Photographic tone
  reproduction for digital images. SIGGRAPH 2002. Eq. 1-4.
- IEC 61966-2-1:1999. Multimedia systems and equipment -- Colour measurement
  and management -- Default RGB colour space -- sRGB. Eq. for the transfer
  function (linear segment below 0.0031308).
"""
from __future__ import annotations

import numpy as np

from .settings import DISPLAY_OPERATORS as OPERATORS
from .settings import DisplaySettings as _D  # the defaults below are the display settings' (one definition)

#: Rec.709 luminance weights of linear RGB.
REC709_Y = (0.2126, 0.7152, 0.0722)
#: Reinhard et al. 2002's key (middle grey).
KEY = 0.18
#: Offset in the log-average against log(0) (Reinhard et al. 2002, eq. 1).
LOG_DELTA = 1e-6


def luminance(rgb):
    """Rec.709 luminance of linear RGB (last axis), float64."""
    return np.asarray(rgb, np.float64) @ np.asarray(REC709_Y)


def srgb_encode(linear):
    r"""IEC 61966-2-1 OETF: :math:`12.92\,x` below 0.0031308, else :math:`1.055\,x^{1/2.4} - 0.055`.

    Defined for x in [0, 1]; negative input is clipped to 0 (values above 1 are
    encoded on the same curve, above 1).
    """
    x = np.maximum(np.asarray(linear, np.float64), 0.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded):
    r"""Inverse of :func:`srgb_encode`: :math:`V/12.92` below 0.04045, else :math:`((V+0.055)/1.055)^{2.4}`."""
    v = np.maximum(np.asarray(encoded, np.float64), 0.0)
    return np.where(v <= 0.04045, v / 12.92, np.power((v + 0.055) / 1.055, 2.4))


def log_average_luminance(rgb, solid_angles, delta: float = LOG_DELTA) -> float:
    r""":math:`\bar L_w` of a map: solid-angle-weighted geometric mean of :math:`\delta + Y` (Reinhard 2002 eq. 1)."""
    Y = luminance(rgb).ravel()
    w = np.asarray(solid_angles, np.float64).ravel()
    return float(np.exp(np.dot(w, np.log(delta + Y)) / w.sum()))


def key_exposure(rgb, solid_angles, exposure_ev: float = 0.0, key: float = KEY) -> float:
    r"""Exposure scale :math:`k = 2^{EV}\,a/\bar L_w` that meters the map's log-average to the key."""
    return float(2.0 ** exposure_ev * key / log_average_luminance(rgb, solid_angles))


def tonemap(rgb, exposure: float, operator: str = _D.operator, white: float = _D.white):
    """Display-linear RGB in [0, 1] of linear radiance ``rgb`` (module docstring), float64."""
    if operator not in OPERATORS:
        raise ValueError(f"tone mapping operator {operator!r}: allowed: {', '.join(OPERATORS)}")
    c = np.maximum(np.asarray(rgb, np.float64) * exposure, 0.0)
    if operator == "reinhard":
        L = luminance(c)
        Ld = L * (1.0 + L / white ** 2) / (1.0 + L) if white > 0 else L / (1.0 + L)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(L > 0, Ld / np.where(L > 0, L, 1.0), 0.0)
        c = c * s[..., None]
    return np.clip(c, 0.0, 1.0)


def display_encode(rgb, exposure: float, operator: str = _D.operator, white: float = _D.white):
    """sRGB-encoded display values in [0, 1] (multiply by 255 for 8-bit code values)."""
    return srgb_encode(tonemap(rgb, exposure, operator, white))
