r"""Analytic punctual lights: point and spot, with the falloff of Mitsuba's emitters.

A punctual light of radiant intensity :math:`I(\omega)` (W/sr) at position
:math:`p_L` adds, at a surface point :math:`p` with normal n,

.. math:: L_o = f(l, v)\,\frac{I(-l)}{r^2}\,\max(0, n\cdot l),\quad l = \frac{p_L - p}{r}

For a spot light the intensity is scaled by Mitsuba's ``spot`` falloff, which
is linear in the angle :math:`\theta` from the axis: 1 for
:math:`\theta \le` beam width, :math:`(\theta_c - \theta)/(\theta_c - \theta_b)`
up to the cutoff angle :math:`\theta_c`, 0 beyond.

References
----------
- Mitsuba 3.9 ``src/emitters/spot.cpp``, ``point.cpp`` (Jakob et al. 2022).
- Karis, B. (2013). Real shading in Unreal Engine 4 (punctual lights).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ._dr import Array3f, dr, opaque
from .microfacet import brdf


@dataclass(frozen=True)
class PointLight:
    """Isotropic point light; ``intensity`` is RGB radiant intensity in W/sr."""

    position: tuple
    intensity: tuple


#: Mitsuba's spot beam width when none is given, as a fraction of the cutoff angle (``spot``: 0.75).
BEAM_FRACTION = 0.75


@dataclass(frozen=True)
class SpotLight:
    """Spot light at ``position`` aimed at ``target``; angles in degrees (Mitsuba's defaults)."""

    position: tuple
    target: tuple
    intensity: tuple
    cutoff_angle: float = 20.0
    beam_width: float | None = None  # None: BEAM_FRACTION * cutoff_angle, as Mitsuba

    @property
    def beam(self) -> float:
        """The beam width in effect: ``beam_width``, or Mitsuba's default :data:`BEAM_FRACTION` of the cutoff."""
        return BEAM_FRACTION * self.cutoff_angle if self.beam_width is None else self.beam_width


def spot_falloff(cos_theta, cutoff_deg: float, beam_deg: float):
    """Mitsuba's spot falloff, linear in the angle between beam width and cutoff.

    The angles (and their difference, taken in double precision) enter the kernel as opaque inputs: one
    compiled kernel serves every spot light."""
    theta = dr.safe_acos(cos_theta)
    tc, tb = math.radians(cutoff_deg), math.radians(beam_deg)
    span = tc - tb
    tc, tb, span = opaque(tc), opaque(tb), opaque(span)
    ramp = (tc - theta) / span
    return dr.select(theta <= tb, 1.0, dr.select(theta < tc, ramp, 0.0))


def _vec(v) -> Array3f:
    """A light's position, target or intensity as an opaque kernel input (:func:`realtime_model._dr.opaque`):
    the kernel of a light's shading is the same for every light of its type."""
    return opaque(tuple(float(x) for x in v))


def radiance_from_light(light, p, wo, base_color, roughness, metallic, n=None, specular_lobe=True) -> Array3f:
    """Outgoing radiance towards ``wo`` at points ``p`` from one light.

    ``n``: the shading normal(s); None for the plane's +Z (the angle cases). With a normal, the
    BRDF is evaluated in its frame and light from below the geometric plane (z < 0 at p) is blocked.
    """
    pl = _vec(light.position)
    dvec = pl - p
    r2 = dr.squared_norm(dvec)
    l = dvec / dr.sqrt(r2)
    I = _vec(light.intensity)
    if isinstance(light, SpotLight):
        axis = dr.normalize(_vec(light.target) - pl)
        I = I * spot_falloff(dr.dot(-l, axis), light.cutoff_angle, light.beam)
    if n is None:
        f = brdf(l, wo, base_color, roughness, metallic, specular_lobe)
        return f * I * (dr.maximum(l.z, 0.0) / r2)
    from .importance_sampling import to_local
    n = Array3f(n)
    l_loc, wo_loc = to_local(l, n), to_local(Array3f(wo), n)
    f = brdf(l_loc, wo_loc, base_color, roughness, metallic, specular_lobe)
    return dr.select(l.z > 0, f * I * (dr.maximum(l_loc.z, 0.0) / r2), 0.0)
