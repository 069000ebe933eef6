r"""The live 360-degree camera's LDR capture of the room, and the inverse tone mapping back to HDR.

The seed lights the decor with frames of an LDR 360-degree camera boosted to
HDR by inverse tone mapping (Iorns & Rhee 2016). decorval simulates that path
on a true HDR capture so that the error it adds can be measured against
lighting with the HDR map itself.

Capture (:func:`capture_ldr`), per texel and channel, with the camera's
exposure :math:`k` (:func:`realtime_model.tone_mapping.key_exposure`: the
map's log-average luminance metered to middle grey, shifted by ``exposure_ev``):

.. math:: V = \operatorname{round}\!\big((2^b - 1)\,
          \operatorname{sRGB}(\min(\max(kL, 0), 1))\big) / (2^b - 1)

i.e. exposure, clipping at the sensor's white, the sRGB encoding (the
camera's response is taken to be sRGB; real cameras apply their own curve)
and b-bit quantisation (b = 8).

Expansion (:func:`expand`), operator ``iorns_rhee``: a luma-dependent gain
applied to the decoded linear values :math:`C = \operatorname{sRGB}^{-1}(V)`,

.. math:: C_{HDR} = (\alpha\,Y_V^{\,n} + \beta)\,C, \qquad
          Y_V = 0.3 R_V + 0.59 G_V + 0.11 B_V

with the luma :math:`Y_V` of the encoded LDR values and, by default,
:math:`\alpha = 10`, :math:`n = 10`, :math:`\beta = 1.8`: shadows and midtones
get the gain :math:`\beta`, the brightest pixels up to :math:`\alpha + \beta`.
The form and the constants are those of the open-source implementation
``ITMO_IornsRhee`` (8bignic8 on GitHub), which states that it follows section
4 of Iorns & Rhee (2016); they could not be checked against the printed
paper. That implementation multiplies the encoded values; decorval multiplies
the linear ones, since the result is used as radiance.

Back to scene units (:func:`reconstruct_hdr`): :math:`\hat L = C_{HDR}/(k\beta)`.
Dividing by :math:`\beta` makes the expansion the identity in the shadows, so
that a correctly exposed, unclipped texel comes back as its own radiance to
within quantisation, and the measured error is that of clipping, 8 bits and
the highlight boost -- not of an overall scale the seed leaves uncalibrated.
Operator ``none`` is the plain inverse of the capture (:math:`\hat L = C/k`):
the error of clipping and quantisation alone.

References
----------
- Iorns, T., Rhee, T. (2016). Real-time image based lighting for 360-degree
  panoramic video. PSIVT 2015 Workshops, LNCS 9555, pp. 139-151. Section 4.
- 8bignic8 (2021). ITMO_IornsRhee, ``main.py``, function ``mathiTMO``.
  https://github.com/8bignic8/ITMO_IornsRhee
- Reinhard, E. et al. (2002). Photographic tone reproduction for digital
  images. SIGGRAPH 2002. Eq. 1 (the metering of :func:`key_exposure`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import envmap as _envmap
from .settings import ITMO_OPERATORS as OPERATORS
from .settings import LDRSettings as _L  # the defaults below are the ldr settings' (one definition)
from .tone_mapping import REC709_Y, key_exposure, srgb_decode, srgb_encode
#: Luma weights of the encoded LDR values (R, G, B) in the iorns_rhee gain.
LUMA_WEIGHTS = (0.3, 0.59, 0.11)


def capture_ldr(rgb, exposure: float, bits: int = _L.bits) -> np.ndarray:
    """Code values V in [0, 1] (multiples of 1/(2^bits - 1)) of linear radiance ``rgb`` (module docstring)."""
    q = float(2 ** int(bits) - 1)
    v = srgb_encode(np.clip(np.asarray(rgb, np.float64) * exposure, 0.0, 1.0))
    return np.round(v * q) / q


def expand(V, operator: str = _L.itmo, boost: float = _L.boost, exponent: float = _L.exponent,
           base: float = _L.base) -> np.ndarray:
    r"""Linear HDR values :math:`C_{HDR}` of code values ``V``: :math:`(\alpha Y_V^n + \beta)\,\mathrm{sRGB}^{-1}(V)`.

    ``boost``, ``exponent``, ``base`` are :math:`\alpha, n, \beta`; for ``none``
    the result is the decoded :math:`C = \mathrm{sRGB}^{-1}(V)`.
    """
    if operator not in OPERATORS:
        raise ValueError(f"inverse tone mapping operator {operator!r}: allowed: {', '.join(OPERATORS)}")
    V = np.asarray(V, np.float64)
    C = srgb_decode(V)
    if operator == "none":
        return C
    Y = V @ np.asarray(LUMA_WEIGHTS)
    return (boost * Y ** exponent + base)[..., None] * C


def reconstruct_hdr(V, exposure: float, operator: str = _L.itmo, boost: float = _L.boost,
                    exponent: float = _L.exponent, base: float = _L.base) -> np.ndarray:
    r"""Radiance :math:`\hat L` from code values: :func:`expand` divided by :math:`k\beta` (by k for ``none``)."""
    scale = exposure * (base if operator == "iorns_rhee" else 1.0)
    return expand(V, operator, boost, exponent, base) / scale


@dataclass(frozen=True)
class CaptureStats:
    """How much of a map the LDR capture keeps (solid-angle weighted)."""

    exposure: float  # k
    clipped_fraction: float  # of the sphere, any channel at the sensor's white
    power_kept: float  # integral of Y of the reconstruction over that of the map (1 for a black map)


def ldr_round_trip(env: _envmap.Equirect, exposure_ev: float = _L.exposure_ev, bits: int = _L.bits,
                   operator: str = _L.itmo, boost: float = _L.boost, exponent: float = _L.exponent,
                   base: float = _L.base):
    """The map as the real-time model sees it through the LDR camera: ``(Equirect, CaptureStats)``."""
    H, W = env.height, env.width
    rgb = np.stack([np.asarray(c, np.float64) for c in env.channels], -1)
    _, w = _envmap.texel_directions_and_weights(W, H)
    w = np.asarray(w, np.float64)
    k = key_exposure(rgb, w, exposure_ev)
    V = capture_ldr(rgb, k, bits)
    out = reconstruct_hdr(V, k, operator, boost, exponent, base)
    Y0 = rgb @ np.array(REC709_Y)
    Y1 = out @ np.array(REC709_Y)
    clipped = (rgb * k >= 1.0).any(axis=-1)
    P0 = float(np.dot(w, Y0))  # a black map keeps all of its (zero) power
    stats = CaptureStats(k, float(np.dot(w, clipped) / w.sum()), float(np.dot(w, Y1)) / P0 if P0 > 0 else 1.0)
    return _envmap.Equirect.from_array(out.reshape(H, W, 3).astype(np.float32), env.rotation_deg), stats
