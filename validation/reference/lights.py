r"""Slow, obviously-right reference of a punctual light on the decor plane: float64, from first principles.

A point or spot light of radiant intensity :math:`I` (W/sr) at :math:`p_L` adds, at a point
:math:`p` of the plane z = 0 (normal +Z), the radiance towards :math:`\omega_o`

.. math:: L_o(p) = f(l, \omega_o)\,I\,s(-l)\,\frac{\max(0, l_z)}{r^2}, \qquad
          r = |p_L - p|, \quad l = (p_L - p)/r,

with :math:`f` the model's BRDF in float64 (:func:`validation.reference.quadrature.brdf_numpy`) and
:math:`s` the spot's falloff as Mitsuba 3.9's ``spot`` emitter has it (``src/emitters/spot.cpp``):
with :math:`\theta` the angle between :math:`-l` and the spot's axis,
:math:`s = 1` for :math:`\theta \le \theta_b` (beam width), :math:`(\theta_c - \theta)/(\theta_c - \theta_b)`
up to the cutoff :math:`\theta_c`, 0 beyond (linear in the angle; :math:`\theta_b = 0.75\,\theta_c` by
default); :math:`s = 1` for a point light. The plane casts no shadow on itself and nothing else is in an
angle case's scene, so there is no visibility term.

:func:`footprint_light_stats` integrates :math:`L_o` over a square footprint of the table by
Gauss-Legendre quadrature: the GT's film sees the footprint's mean, the real-time model the value at
its centre, and the difference between the two is the footprint's bias.

The lights are duck-typed: ``position``, ``intensity`` and, for a spot, ``target``, ``cutoff_angle``
(degrees) and ``beam_width`` (degrees or None), as :mod:`realtime_model.lights` has them.
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model.tone_mapping import REC709_Y

from .quadrature import brdf_numpy


def spot_falloff_float64(cos_theta, cutoff_deg: float, beam_deg: float) -> np.ndarray:
    """Mitsuba's ``spot`` falloff (module docstring) of the angle whose cosine is ``cos_theta``."""
    theta = np.arccos(np.clip(np.asarray(cos_theta, float), -1.0, 1.0))
    tc, tb = math.radians(cutoff_deg), math.radians(beam_deg)
    ramp = (tc - theta) / (tc - tb)
    return np.where(theta <= tb, 1.0, np.where(np.cos(theta) >= math.cos(tc), ramp, 0.0))


def _is_spot(light) -> bool:
    return getattr(light, "target", None) is not None and getattr(light, "cutoff_angle", None) is not None


def light_radiance_float64(light, p, wo, base_color, roughness: float, metallic: float,
                           specular_lobe: bool = True) -> np.ndarray:
    """:math:`L_o(p)` towards ``wo`` from one light (module docstring), RGB per point; ``p`` (N, 3) or (3,)."""
    p = np.atleast_2d(np.asarray(p, float))
    wo = np.asarray(wo, float)
    wo = wo / np.linalg.norm(wo)
    d = np.asarray(light.position, float)[None, :] - p
    r2 = np.einsum("ij,ij->i", d, d)
    l = d / np.sqrt(r2)[:, None]
    I = np.asarray(light.intensity, float)[None, :]
    if _is_spot(light):
        axis = np.asarray(light.target, float) - np.asarray(light.position, float)
        axis /= np.linalg.norm(axis)
        I = I * spot_falloff_float64(-l @ axis, light.cutoff_angle, light.beam)[:, None]
    f = brdf_numpy(l, wo, base_color, roughness, metallic, specular_lobe)
    return f * I * (np.maximum(l[:, 2], 0.0) / r2)[:, None]


def lights_radiance_float64(lights, wo, base_color, roughness: float, metallic: float, p=(0.0, 0.0, 0.0),
                            specular_lobe: bool = True):
    """The sum over ``lights`` of :func:`light_radiance_float64` at the one point ``p`` (the patch centre), RGB."""
    total = np.zeros(3)
    for light in lights:
        total += light_radiance_float64(light, p, wo, base_color, roughness, metallic, specular_lobe)[0]
    return total


def footprint_points(half_size: float, phi_deg: float, nodes: int = 16):
    """Gauss-Legendre nodes (N, 3) and weights (N,) (summing to 1) over the square footprint of half-side
    ``half_size`` on z = 0, centred on the origin, with one side along the view's azimuth ``phi_deg``."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    U, V = np.meshgrid(x * half_size, x * half_size, indexing="ij")
    W = np.outer(w, w).ravel() / 4.0
    ph = math.radians(phi_deg)
    a, b = np.array([math.cos(ph), math.sin(ph), 0.0]), np.array([-math.sin(ph), math.cos(ph), 0.0])
    return U.reshape(-1, 1) * a + V.reshape(-1, 1) * b, W


def footprint_light_stats(lights, wo, base_color, roughness: float, metallic: float, half_size: float,
                          phi_deg: float, nodes: int = 16, specular_lobe: bool = True) -> dict:
    """What the lights do across the GT's footprint: its mean and its centre value (RGB) and the
    luminance's spread over the nodes (max - min); the mean minus the centre is the footprint's bias."""
    pts, w = footprint_points(half_size, phi_deg, nodes)
    L = np.zeros((len(w), 3))
    for light in lights:
        L += light_radiance_float64(light, pts, wo, base_color, roughness, metallic, specular_lobe)
    centre = lights_radiance_float64(lights, wo, base_color, roughness, metallic, specular_lobe=specular_lobe)
    Y = L @ np.asarray(REC709_Y, float)
    return {"mean": (w @ L), "centre": centre, "spread_luminance": float(Y.max() - Y.min()) if len(Y) else 0.0}
