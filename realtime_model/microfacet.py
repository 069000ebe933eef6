r"""Metalness-roughness Cook-Torrance GGX BRDF of the real-time shader.

All vectors are in the local shading frame: the normal is +Z, so
``NoL = wi.z`` and ``NoV = wo.z``. ``wi`` points towards the light, ``wo``
towards the viewer; both point away from the surface.

The model (after Karis 2013, the Unreal Engine 4 shading model):

.. math::

    f(\omega_i, \omega_o) = (1-m)\,\frac{c}{\pi}
      + \frac{D(h)\,G_1(\omega_i)\,G_1(\omega_o)\,F(\omega_o\cdot h)}
             {4\,\cos\theta_i\cos\theta_o},
    \qquad F_0 = \mathrm{lerp}(0.04, c, m),\quad \alpha = \mathrm{roughness}^2

with GGX :math:`D`, separable Smith-GGX masking-shadowing and Schlick's
Fresnel. There is deliberately no :math:`(1-F)` factor on the diffuse term.

Every function is a pure function of drjit arrays and works for any drjit
array type (``drjit.llvm.ad`` here, ``mitsuba`` types inside the GT plugin).

References
----------
- Walter, B., Marschner, S., Li, H., Torrance, K. (2007). Microfacet models
  for refraction through rough surfaces. EGSR. Eq. 33 (D), eq. 34 (G1).
- Heitz, E. (2014). Understanding the masking-shadowing function in
  microfacet-based BRDFs. JCGT 3(2). Eq. 72 (Lambda for GGX), eq. 43 (G1).
- Schlick, C. (1994). An inexpensive BRDF model for physically-based
  rendering. Computer Graphics Forum 13(3). Eq. 24.
- Karis, B. (2013). Real shading in Unreal Engine 4. SIGGRAPH course notes.
"""
from __future__ import annotations

import math

from ._dr import dr

#: Dielectric reflectance at normal incidence used by the metalness workflow.
DIELECTRIC_F0 = 0.04
#: Smallest GGX alpha; keeps D finite for roughness -> 0 (as Mitsuba's principled).
ALPHA_MIN = 1e-4


def roughness_to_alpha(roughness):
    r"""Perceptual roughness to GGX alpha: :math:`\alpha = \max(r^2, \alpha_{min})` (Karis 2013)."""
    return dr.maximum(roughness * roughness, ALPHA_MIN)


def D(NoH, alpha):
    r"""GGX (Trowbridge-Reitz) normal distribution (Walter et al. 2007, eq. 33).

    .. math:: D(h) = \frac{\alpha^2}{\pi\,((n\cdot h)^2(\alpha^2-1)+1)^2}

    Zero for back-facing microfacets (``NoH <= 0``). Normalised so that
    :math:`\int D(h)\,(n\cdot h)\,d\omega_h = 1`.

    The denominator is evaluated as :math:`\sin^2\theta_h + \alpha^2\cos^2\theta_h` with
    :math:`\sin^2\theta_h = (1 - n\cdot h)(1 + n\cdot h)`: in float32 the textbook
    :math:`(n\cdot h)^2(\alpha^2 - 1) + 1` rounds :math:`\alpha^2 - 1` to -1 below
    :math:`\alpha \approx 2.4\cdot10^{-4}` and divides by zero at the mirror direction.
    """
    a2 = alpha * alpha
    sin2 = dr.maximum((1.0 - NoH) * (1.0 + NoH), 0.0)
    t = sin2 + a2 * NoH * NoH
    return dr.select(NoH > 0, a2 / (math.pi * t * t), 0.0)


def Lambda(cos_theta, alpha):
    r"""Smith Lambda of GGX (Heitz 2014, eq. 72).

    .. math:: \Lambda(\omega) = \frac{-1 + \sqrt{1 + \alpha^2\tan^2\theta}}{2}
    """
    c2 = dr.maximum(cos_theta * cos_theta, 1e-12)
    tan2 = dr.maximum(1.0 - c2, 0.0) / c2
    return 0.5 * (dr.sqrt(1.0 + alpha * alpha * tan2) - 1.0)


def G1(cos_theta, alpha):
    r"""Smith masking of GGX, :math:`G_1 = 1/(1+\Lambda)` (Heitz 2014, eq. 43).

    The microfacet side test :math:`\chi^+(\omega\cdot h)` is applied by the
    callers (:func:`specular`), which know ``h``. Zero below the horizon.
    """
    return dr.select(cos_theta > 0, 1.0 / (1.0 + Lambda(cos_theta, alpha)), 0.0)


def G_separable(NoL, NoV, alpha):
    r"""Separable Smith masking-shadowing :math:`G = G_1(\omega_i)\,G_1(\omega_o)`.

    This is the model's G and also what Mitsuba's microfacet BSDFs use.
    """
    return G1(NoL, alpha) * G1(NoV, alpha)


def F_Schlick(VoH, F0):
    r"""Schlick's Fresnel approximation (Schlick 1994, eq. 24).

    .. math:: F = F_0 + (1-F_0)(1-v\cdot h)^5
    """
    c = dr.clip(1.0 - VoH, 0.0, 1.0)
    c2 = c * c
    return F0 + (1.0 - F0) * (c2 * c2 * c)


def base_color_to_F0(base_color, metallic):
    r""":math:`F_0 = \mathrm{lerp}(0.04, c, m)` of the metalness workflow (Karis 2013)."""
    return DIELECTRIC_F0 + (base_color - DIELECTRIC_F0) * metallic


def diffuse(base_color, metallic):
    r"""Lambertian lobe :math:`(1-m)\,c/\pi`, without any :math:`(1-F)` factor."""
    return base_color * ((1.0 - metallic) / math.pi)


def specular(wi, wo, base_color, roughness, metallic):
    r"""Cook-Torrance GGX lobe :math:`D\,G\,F/(4\cos\theta_i\cos\theta_o)`.

    Zero unless both directions are above the surface.
    """
    alpha = roughness_to_alpha(roughness)
    NoL, NoV = wi.z, wo.z
    h = dr.normalize(wi + wo)
    NoH = h.z
    VoH = dr.dot(wo, h)
    F = F_Schlick(VoH, base_color_to_F0(base_color, metallic))
    value = D(NoH, alpha) * G_separable(NoL, NoV, alpha) / dr.maximum(4.0 * NoL * NoV, 1e-12)
    valid = (NoL > 0) & (NoV > 0)
    return dr.select(valid, F * value, 0.0)


def brdf(wi, wo, base_color, roughness, metallic, specular_lobe=True):
    r"""The full model :math:`f(\omega_i,\omega_o)` (diffuse + specular), RGB, in 1/sr.

    Not multiplied by :math:`\cos\theta_i`. Zero unless both directions are
    above the surface. ``specular_lobe`` False leaves the specular lobe out (a Lambertian material).
    """
    valid = (wi.z > 0) & (wo.z > 0)
    f_d = dr.select(valid, diffuse(base_color, metallic), 0.0)
    if not specular_lobe:
        return f_d
    return f_d + specular(wi, wo, base_color, roughness, metallic)
