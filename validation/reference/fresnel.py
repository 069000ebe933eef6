r"""Exact Fresnel reflectance in float64, beside Schlick's approximation of the model.

- :func:`fresnel_dielectric`: unpolarised reflectance from outside a dielectric of index ``ior``;
- :func:`fresnel_conductor`: unpolarised reflectance of a conductor of complex index
  :math:`\eta + ik` (Born & Wolf; pbrt-v3 eq. 8.3), and its normal incidence :func:`conductor_F0`;
- :func:`fresnel_schlick`: :math:`F_0 + (1 - F_0)(1 - \cos\theta)^5` (Schlick 1994);
- :func:`grazing_fresnel_table`: both at grazing views, for the report's Fresnel section.

The model's F0 is :func:`realtime_model.microfacet.base_color_to_F0`. Importable without Mitsuba:
the RGB (eta, k) of a measured conductor come from :func:`validation.gt.physical.conductor_ior`.

References
----------
- Born, M., Wolf, E. (1999). Principles of Optics, 7th ed., section 14.2.
- Pharr, M., Jakob, W., Humphreys, G. (2016). Physically Based Rendering, 3rd ed., section 8.2.
- Schlick, C. (1994). An inexpensive BRDF model for physically-based rendering. CGF 13(3).
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model.microfacet import base_color_to_F0
from realtime_model.tone_mapping import luminance


def conductor_F0(eta, k) -> np.ndarray:
    r"""Normal-incidence reflectance :math:`((\eta-1)^2 + k^2)/((\eta+1)^2 + k^2)`."""
    eta, k = np.asarray(eta, float), np.asarray(k, float)
    return ((eta - 1) ** 2 + k ** 2) / ((eta + 1) ** 2 + k ** 2)


def fresnel_conductor(cos_theta, eta, k) -> np.ndarray:
    r"""Unpolarised exact Fresnel reflectance of a conductor, float64 (Born & Wolf; pbrt-v3 eq. 8.3).

    With :math:`a^2 + b^2 = \sqrt{(\eta^2 - k^2 - \sin^2\theta)^2 + 4\eta^2k^2}`:
    :math:`R_s = \frac{a^2+b^2 - 2a\cos\theta + \cos^2\theta}{a^2+b^2 + 2a\cos\theta + \cos^2\theta}`,
    :math:`R_p = R_s\frac{\cos^2\theta(a^2+b^2) - 2a\cos\theta\sin^2\theta + \sin^4\theta}
    {\cos^2\theta(a^2+b^2) + 2a\cos\theta\sin^2\theta + \sin^4\theta}`, :math:`F = (R_s + R_p)/2`.
    """
    c = np.clip(np.asarray(cos_theta, float), 0.0, 1.0)[..., None]
    eta, k = np.asarray(eta, float), np.asarray(k, float)
    s2 = 1 - c * c
    t0 = eta * eta - k * k - s2
    a2b2 = np.sqrt(t0 * t0 + 4 * eta * eta * k * k)
    a = np.sqrt(np.maximum(0.5 * (a2b2 + t0), 0.0))
    t1 = a2b2 + c * c
    t2 = 2 * a * c
    Rs = (t1 - t2) / (t1 + t2)
    t3 = c * c * a2b2 + s2 * s2
    t4 = t2 * s2
    Rp = Rs * (t3 - t4) / (t3 + t4)
    return 0.5 * (Rs + Rp)


def fresnel_dielectric(cos_theta, ior: float) -> np.ndarray:
    r"""Unpolarised exact Fresnel reflectance from outside a dielectric of index ``ior`` (float64)."""
    c = np.clip(np.asarray(cos_theta, float), 0.0, 1.0)
    s_t = np.sqrt(np.maximum(1 - c * c, 0.0)) / ior
    ct = np.sqrt(np.maximum(1 - s_t * s_t, 0.0))
    rs = (c - ior * ct) / (c + ior * ct)
    rp = (ior * c - ct) / (ior * c + ct)
    return 0.5 * (rs * rs + rp * rp)


def fresnel_schlick(cos_theta, F0) -> np.ndarray:
    r""":math:`F_0 + (1 - F_0)(1 - \cos\theta)^5` (Schlick 1994), float64."""
    c = np.clip(np.asarray(cos_theta, float), 0.0, 1.0)[..., None]
    F0 = np.asarray(F0, float)
    return F0 + (1 - F0) * (1 - c) ** 5


def ior_to_F0(ior: float) -> float:
    return ((ior - 1) / (ior + 1)) ** 2


def model_error_causes(NoV: float, diffuse_rgb, specular_rgb, base_color, metallic: float, y_physical: float,
                       ior: float = 1.5, eta=None, k=None) -> dict:
    """What each departure of the material model from physics adds to the model error at a view of cosine
    ``NoV``, relative to the physical GT's luminance ``y_physical`` (each part signed, model minus physics):

    - ``diffuse_without_fresnel``: the model's diffuse lobe ``diffuse_rgb`` has no (1 - F) factor; a coated
      surface passes only 1 - F_dielectric(NoV) of it to the viewer: Y(diffuse) F(NoV) / Y_physical;
    - ``schlick_fresnel``: the specular lobe ``specular_rgb`` weighs Schlick's F(F0) where physics has the exact
      Fresnel (the dielectric of ``ior``, or the conductor ``eta``, ``k`` of a pure metal), taken at the mirror
      direction (v.h = NoV): Y(specular (1 - F_exact / F_Schlick)) / Y_physical.

    Their sum is the part of the model error the model itself accounts for; the rest (the coating's
    internal reflections, the plastic's diffuse model) it does not define."""
    if not y_physical or not math.isfinite(y_physical):
        return {"diffuse_without_fresnel": None, "schlick_fresnel": None}
    F0 = base_color_to_F0(np.asarray(base_color, float), metallic)
    sch = fresnel_schlick(NoV, F0).ravel()
    exact = (fresnel_conductor(NoV, eta, k).ravel() if metallic >= 1.0 and eta is not None
             else np.full(3, float(fresnel_dielectric(NoV, ior))))
    diffuse = float(luminance(np.asarray(diffuse_rgb, float))) * float(fresnel_dielectric(NoV, ior))
    spec = float(luminance(np.asarray(specular_rgb, float) * (1.0 - exact / np.maximum(sch, 1e-12))))
    return {"diffuse_without_fresnel": diffuse / y_physical, "schlick_fresnel": spec / y_physical}


def grazing_fresnel_table(cos_values, base_color, metallic: float, ior: float = 1.5, eta=None, k=None) -> list:
    """Schlick (the model's F0) against exact Fresnel at the given cosines: rows of Rec.709 luminance.

    The exact side is the conductor of RGB ``eta``, ``k`` for a pure metal (metallic = 1) when they are
    given, else the dielectric of index ``ior``.
    """
    F0 = base_color_to_F0(np.asarray(base_color, float), metallic)
    rows = []
    for c in cos_values:
        sch = fresnel_schlick(c, F0).ravel()
        if metallic >= 1.0 and eta is not None:
            exact = fresnel_conductor(c, eta, k).ravel()
        else:
            exact = np.full(3, float(fresnel_dielectric(c, ior)))
        rows.append({"cos": float(c), "theta_deg": math.degrees(math.acos(min(max(c, 0.0), 1.0))),
                     "schlick": float(luminance(sch)), "exact": float(luminance(exact))})
    return rows
