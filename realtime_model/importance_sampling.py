r"""GGX importance sampling, Hammersley points and filtered importance sampling.

Frames: local vectors have the normal (or, for prefiltering, the reflection
direction) along +Z. :func:`to_world` lifts them around any unit vector.

References
----------
- Walter, B. et al. (2007). Microfacet models for refraction through rough
  surfaces. EGSR. Eq. 35-36 (sampling D(h) cos(theta_h)).
- Heitz, E. (2018). Sampling the GGX distribution of visible normals. JCGT 7(4).
- Colbert, M., Krivanek, J. (2007). GPU-based importance sampling. GPU Gems 3,
  ch. 20. Eq. 13 (lod from the sample pdf), Hammersley points (sec. 20.4).
- Duff, T. et al. (2017). Building an orthonormal basis, revisited. JCGT 6(1).
"""
from __future__ import annotations

import math

from ._dr import Array3f, Float, UInt32, dr, opaque
from .microfacet import D, G1
from .settings import SpecularSettings

#: Lod bias of Colbert & Krivanek (2007), eq. 13: "+1" to smooth aliasing (the ``specular.lod_bias`` default).
LOD_BIAS = SpecularSettings.lod_bias


def radical_inverse_vdc(i):
    """Van der Corput radical inverse in base 2 of ``UInt32`` indices, as Float in [0, 1)."""
    return Float(dr.brev(UInt32(i))) * (1.0 / 4294967296.0)


def hash_to_unit(i):
    """Two independent pseudo-random numbers in [0, 1) per ``UInt32`` index (PCG hash, O'Neill 2014)."""
    def pcg(v):
        state = v * 747796405 + 2891336453
        word = ((state >> ((state >> 28) + 4)) ^ state) * 277803737
        return (word >> 22) ^ word
    a = pcg(UInt32(i))
    b = pcg(a ^ 0x9E3779B9)
    return Float(a >> 8) * (1.0 / 16777216.0), Float(b >> 8) * (1.0 / 16777216.0)


def hammersley(i, n: int):
    r"""Hammersley point :math:`(i/N, \Phi_2(i))` (Colbert & Krivanek 2007, sec. 20.4). :math:`1/N` is an opaque
    kernel input (the same float32 as a literal): one kernel serves every sample count."""
    return Float(UInt32(i)) * opaque(1.0 / n), radical_inverse_vdc(i)


def sample_ggx_h(u1, u2, alpha):
    r"""Half vector with density :math:`D(h)\,\cos\theta_h` (Walter et al. 2007, eq. 35-36).

    .. math:: \cos\theta_h = \sqrt{\frac{1-\xi_1}{1+(\alpha^2-1)\xi_1}},\quad \phi_h = 2\pi\xi_2
    """
    a2 = alpha * alpha
    cos2 = (1.0 - u1) / (1.0 + (a2 - 1.0) * u1)
    cos_t = dr.sqrt(dr.maximum(cos2, 0.0))
    sin_t = dr.sqrt(dr.maximum(1.0 - cos2, 0.0))
    s, c = dr.sincos(2.0 * math.pi * u2)
    return Array3f(sin_t * c, sin_t * s, cos_t)


def pdf_ggx_l(NoH, VoH, alpha):
    r"""Density of :math:`l = \mathrm{reflect}(v, h)` for ``h`` from :func:`sample_ggx_h`.

    .. math:: p(l) = \frac{D(h)\,(n\cdot h)}{4\,(v\cdot h)}
    """
    return D(NoH, alpha) * NoH / dr.maximum(4.0 * VoH, 1e-12)


def sample_vndf(wo, u1, u2, alpha, vec_type=Array3f):
    r"""Visible-normal GGX sampling (Heitz 2018, listing 1).

    Returns a half vector with density
    :math:`D_{wo}(h) = G_1(wo)\,\max(0, wo\cdot h)\,D(h)/\cos\theta_o`.
    ``vec_type`` is the 3-vector type to build (Mitsuba's inside the GT plugin).
    """
    vh = dr.normalize(vec_type(alpha * wo.x, alpha * wo.y, wo.z))
    lensq = vh.x * vh.x + vh.y * vh.y
    inv = dr.rsqrt(dr.maximum(lensq, 1e-20))
    T1 = dr.select(lensq > 1e-14, vec_type(-vh.y * inv, vh.x * inv, 0.0), vec_type(1.0, 0.0, 0.0))
    T2 = dr.cross(vh, T1)
    r = dr.sqrt(u1)
    s, c = dr.sincos(2.0 * math.pi * u2)
    t1, t2 = r * c, r * s
    sq = 0.5 * (1.0 + vh.z)
    t2 = (1.0 - sq) * dr.sqrt(dr.maximum(1.0 - t1 * t1, 0.0)) + sq * t2
    t3 = dr.sqrt(dr.maximum(1.0 - t1 * t1 - t2 * t2, 0.0))
    nh = T1 * t1 + T2 * t2 + vh * t3
    return dr.normalize(vec_type(alpha * nh.x, alpha * nh.y, dr.maximum(nh.z, 1e-6)))


def pdf_vndf_l(wo, h, alpha):
    r"""Density of :math:`l = \mathrm{reflect}(wo, h)` under :func:`sample_vndf`.

    .. math:: p(l) = \frac{G_1(wo)\,D(h)}{4\cos\theta_o}
    """
    return G1(wo.z, alpha) * D(h.z, alpha) / dr.maximum(4.0 * wo.z, 1e-12)


def reflect(v, h):
    r""":math:`l = 2(v\cdot h)h - v`."""
    return 2.0 * dr.dot(v, h) * h - v


def tangent_frame(n):
    """Two unit tangents completing unit ``n`` to an orthonormal frame (Duff et al. 2017)."""
    sign = dr.select(n.z >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n.z)
    b = n.x * n.y * a
    return Array3f(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Array3f(b, sign + n.y * n.y * a, -n.y)


def to_world(local, n, frame=None):
    """Express a local vector (frame with +Z = unit ``n``) in world coordinates (Duff et al. 2017); ``frame``: the
    tangents of ``n`` from :func:`tangent_frame`, when they were computed once for many vectors."""
    t, s = tangent_frame(n) if frame is None else frame
    return t * local.x + s * local.y + n * local.z


def to_local(v, n):
    """Inverse of :func:`to_world`: world vector ``v`` in the frame with +Z = unit ``n``."""
    t, s = tangent_frame(n)
    return Array3f(dr.dot(v, t), dr.dot(v, s), dr.dot(v, n))


def lod_filtered(pdf, n_samples: int, texel_solid_angle, bias: float = LOD_BIAS):
    r"""Mip level of a filtered sample (Colbert & Krivanek 2007, eq. 13).

    The sample stands for the solid angle :math:`\Omega_s = 1/(N\,p)`; a texel
    of the finest level covers :math:`\Omega_p`; the lod is

    .. math:: \mathrm{lod} = \max\left(\tfrac12\log_2\frac{\Omega_s}{\Omega_p} + b,\ 0\right)
    """
    # N and b are opaque kernel inputs (the same float32 values as literals): one kernel serves every setting
    omega_s = 1.0 / (opaque(float(n_samples)) * dr.maximum(pdf, 1e-20))
    return dr.maximum(0.5 * dr.log2(omega_s / texel_solid_angle) + opaque(float(bias)), 0.0)
