r"""Karis' split-sum approximation of the specular image-based lighting integral.

The specular integral is approximated by the product of two sums (Karis 2013,
eq. 4):

.. math::

    \frac1N\sum_k \frac{L(l_k)\,f_s(l_k, v)\cos\theta_{l_k}}{p(l_k, v)}
    \approx \underbrace{\frac{\sum_k L(l_k)\,(n\cdot l_k)}{\sum_k n\cdot l_k}}_{\text{prefiltered radiance}}
    \cdot \underbrace{\frac1N\sum_k \frac{f_s(l_k, v)\cos\theta_{l_k}}{p(l_k, v)}}_{\text{BRDF LUT}}

**First sum** (:func:`prefiltered_radiance`): GGX samples around the
reflection direction R with the assumption n = v = R, each a *filtered
sample* (Colbert & Krivanek 2007) read from the dual-paraboloid mip chain at
the lod of :func:`realtime_model.importance_sampling.lod_filtered`.

**Second sum** (:func:`brdf_lut`): with Schlick's Fresnel factored out,
:math:`\int f_s\cos = F_0 A + B` where, with the model's separable Smith G,

.. math::

    A = \frac1N\sum_k (1 - F_c)\,\frac{G\,(v\cdot h)}{(n\cdot h)(n\cdot v)},\quad
    B = \frac1N\sum_k F_c\,\frac{G\,(v\cdot h)}{(n\cdot h)(n\cdot v)},\quad
    F_c = (1 - v\cdot h)^5

over Hammersley samples of :math:`D(h)\cos\theta_h`. The LUT is a 2D table:
columns are :math:`n\cdot v`, rows are *roughness* (not alpha), both sampled at
texel centres :math:`(k + 1/2)/S`; lookups are bilinear, clamped to the edge
texel centres (like a GPU texture with clamp-to-edge).

References
----------
- Karis, B. (2013). Real shading in Unreal Engine 4. SIGGRAPH course
  "Physically Based Shading in Theory and Practice". Eq. 4-5, listings
  ``PrefilterEnvMap`` and ``IntegrateBRDF``.
- Colbert, M., Krivanek, J. (2007). GPU-based importance sampling. GPU Gems 3, ch. 20.
"""
from __future__ import annotations

import numpy as np

from . import dual_paraboloid as _dp
from . import importance_sampling as _is
from . import microfacet as _mf
from ._dr import Array3f, Array4f, Float, UInt32, dr, from_numpy, opaque
from .microfacet import G1, G_separable, Lambda, roughness_to_alpha
from .settings import LUT_G_TERMS  # the G terms the LUT can be built with
from .settings import LUTSettings, SpecularSettings

#: Samples of the first sum per shading point (filtered importance sampling): the ``specular.samples`` default.
SPECULAR_SAMPLES = SpecularSettings.samples
#: Side of the 2D BRDF LUT: the ``lut.size`` default.
LUT_SIZE = LUTSettings.size
#: Hammersley samples per LUT texel (Karis 2013 uses 1024): the ``lut.samples`` default.
LUT_SAMPLES = LUTSettings.samples


def _sample_points(k, pt, n_samples: int, sequence: str):
    """Sample k of N for shading point pt: Hammersley, optionally rotated per point (Cranley-Patterson)."""
    u1, u2 = _is.hammersley(k, n_samples)
    if sequence == "hammersley_rotated":
        r1, r2 = _is.hash_to_unit(pt)
        u1, u2 = u1 + r1, u2 + r2
        return u1 - dr.floor(u1), u2 - dr.floor(u2)
    if sequence != "hammersley":
        raise ValueError(f"sequence must be hammersley or hammersley_rotated, got {sequence!r}")
    return u1, u2


#: From this many samples per point on, :func:`_sample_sums` compensates its float32 sums (Neumaier). A plain
#: float32 sum of N terms loses each term below half an ulp of the sum so far: measured on the studio map's first
#: sum at roughness 0.2, 2^22 samples came out 0.8 % low at every view (2^18: within 0.4 %). The shader's sums of
#: a few dozen samples are left as a GPU sums them.
COMPENSATED_SAMPLES = 4096


def _sample_sums(n_points: int, n_samples: int, sequence: str, sample, init: tuple, by_index: bool = False) -> tuple:
    r"""Each shading point's sums over its samples :math:`k = 0, \dots, N-1`: one lane per point, a loop over k
    in the kernel.

    ``sample(u1, u2)`` gives sample k's terms (a tuple of arrays, one per sum) from its point set
    (:func:`_sample_points`), or with ``by_index`` ``sample(k)`` from the index alone (where the caller reads
    what the points give from a table); ``init`` holds the zeros they are added to. Every lane adds its terms in the
    order of k, so the sums have the same bits however drjit's CPU backend shares the lanes among its
    threads. (A lane per (point, sample), scatter-added into the point's sum, was summed in the order the
    threads took the lanes: drjit splits a small launch, a single point's 32 samples included, among its
    threads, and with 8-lane vectors 2-6 % of the evaluations of a point at 2 threads changed in the last
    bit.) The loop is also faster, no lane per sample written or gathered: per Mpx at 32 samples on 2 cores
    (best of 4 runs), the first sum 142 ms instead of 161, the whole forward pass 150 instead of 169.

    From :data:`COMPENSATED_SAMPLES` samples on, each sum carries Neumaier's compensation term (the rounding
    error of every addition, added back at the end), so that it stays the float64 sum to float32 precision
    whatever N is.
    """
    pt = dr.arange(UInt32, n_points)
    N = dr.opaque(UInt32, n_samples)  # the loop's bound an input, not a literal: one kernel for every N

    def terms(k):
        return sample(k) if by_index else sample(*_sample_points(k, pt, n_samples, sequence))

    if n_samples < COMPENSATED_SAMPLES:
        def body(k, *acc):
            return (k + 1, *[a + t for a, t in zip(acc, terms(k))])

        out = dr.while_loop((dr.zeros(UInt32, n_points), *init), lambda k, *acc: k < N, body)
        return tuple(out[1:])
    m = len(init)

    def body_compensated(k, *state):  # Neumaier: c holds what each addition to s rounded away
        s, c = list(state[:m]), list(state[m:])
        for i, t in enumerate(terms(k)):
            s_new = s[i] + t
            lost = dr.select(dr.abs(s[i]) >= dr.abs(t), (s[i] - s_new) + t, (t - s_new) + s[i])
            s[i], c[i] = s_new, c[i] + lost
        return (k + 1, *s, *c)

    zeros = tuple(dr.zeros(type(a), dr.width(a)) for a in init)
    out = dr.while_loop((dr.zeros(UInt32, n_points), *init, *zeros), lambda k, *state: k < N,
                        body_compensated)
    return tuple(s + c for s, c in zip(out[1:1 + m], out[1 + m:]))


def _sample_lod(dp, pdf, l, n_samples: int, lod_bias: float, lod_formula: str):
    """Mip level of each filtered sample: Colbert & Krivanek eq. 13, or 0 (no filtering)."""
    if lod_formula == "colbert_krivanek":
        return _is.lod_filtered(pdf, n_samples, _dp.texel_solid_angle(dp, l), lod_bias)
    if lod_formula == "none":
        return dr.zeros(Float, dr.width(pdf))
    raise ValueError(f"lod_formula must be colbert_krivanek or none, got {lod_formula!r}")


def prefiltered_radiance(dp: _dp.DualParaboloid, R, roughness, n_samples: int = SPECULAR_SAMPLES,
                         lod_bias: float = _is.LOD_BIAS, sequence: str = "hammersley",
                         lod_formula: str = "colbert_krivanek") -> Array3f:
    r"""First sum: GGX-filtered radiance around reflection direction(s) ``R``.

    For shading points :math:`j` and Hammersley samples :math:`k`, with
    :math:`n = v = R_j`: :math:`h_k \sim D\cos\theta_h`,
    :math:`l_k = 2(v\cdot h_k)h_k - v`, lod from :math:`p(l_k) = D(h_k)/4`
    and the texel solid angle at :math:`l_k`, and the estimator

    .. math:: \tilde L_j = \frac{\sum_k L_{\mathrm{lod}_k}(l_k)\,\max(0, R_j\cdot l_k)}{\sum_k \max(0, R_j\cdot l_k)}

    ``sequence``: ``hammersley`` (the same points for every shading point) or
    ``hammersley_rotated`` (a Cranley-Patterson rotation per shading point, from
    a hash of its index, which trades structured aliasing for noise).
    ``lod_formula``: ``colbert_krivanek`` (eq. 13) or ``none`` (every sample
    reads level 0: plain importance sampling without filtering).
    """
    R = dr.normalize(Array3f(R))
    n = dr.width(R)
    a = roughness_to_alpha(Float(opaque(roughness)))
    init = (dr.zeros(Array3f, n), dr.zeros(Float, n))
    if sequence == "hammersley" and dr.width(a) == 1:
        # one roughness and n = v = R: sample k's half vector in R's frame and its pdf are the same at every point
        table = _first_sum_samples(a, n_samples)
        frame = _is.tangent_frame(R)

        def sample_k(k):
            h = dr.gather(Array4f, table, k)
            l = _is.reflect(R, _is.to_world(Array3f(h.x, h.y, h.z), R, frame))
            w = dr.maximum(dr.dot(R, l), 0.0)
            return _dp.lookup(dp, l, _sample_lod(dp, h.w, l, n_samples, lod_bias, lod_formula)) * w, w

        num, den = _sample_sums(n, n_samples, sequence, sample_k, init, by_index=True)
        return num / dr.maximum(den, 1e-20)

    def sample(u1, u2):
        h_local = _is.sample_ggx_h(u1, u2, a)
        l = _is.reflect(R, _is.to_world(h_local, R))
        pdf = _is.pdf_ggx_l(h_local.z, h_local.z, a)
        L = _dp.lookup(dp, l, _sample_lod(dp, pdf, l, n_samples, lod_bias, lod_formula))
        w = dr.maximum(dr.dot(R, l), 0.0)
        return L * w, w

    num, den = _sample_sums(n, n_samples, sequence, sample, init)
    return num / dr.maximum(den, 1e-20)


def _first_sum_samples(alpha, n_samples: int):
    """The first sum's samples in the frame of R (n = v = R), the same at every shading point of one roughness:
    sample k's half vector :math:`h_k` (Hammersley, :func:`realtime_model.importance_sampling.sample_ggx_h`) and
    the pdf of its direction, :math:`p(l_k) = D(h_k)/4`, as a packed ``(h_x, h_y, h_z, p)`` array of ``4 N``
    floats, evaluated (one small kernel per call, ``alpha`` opaque)."""
    k = dr.arange(UInt32, n_samples)
    u1, u2 = _is.hammersley(k, n_samples)
    h = _is.sample_ggx_h(u1, u2, alpha)
    pdf = _is.pdf_ggx_l(h.z, h.z, alpha)
    table = dr.zeros(Float, 4 * n_samples)
    for i, v in enumerate((h.x, h.y, h.z, pdf)):
        dr.scatter(table, v, 4 * k + i)
    dr.eval(table)
    return table


def brdf_lut(size: int = LUT_SIZE, n_samples: int = LUT_SAMPLES, g_term: str = "separable") -> np.ndarray:
    r"""Second sum: the 2D BRDF LUT, ``(size, size, 2)`` float32 holding (A, B).

    ``lut[i, j]`` is for roughness :math:`(i+1/2)/S` and :math:`n\cdot v = (j+1/2)/S`. Estimates of
    A + B above the bound 1 (by at most 1e-4 at 1024 samples) are scaled back to 1, so every stored
    value lies in [0, 1].
    ``g_term``: ``"separable"`` (the model's :math:`G_1(l)G_1(v)`),
    ``"schlick_ggx"`` (Karis 2013: :math:`G_1 = \frac{n\cdot x}{(n\cdot x)(1-k)+k}`,
    :math:`k = \alpha/2`), ``"height_correlated"`` (Heitz 2014 eq. 99:
    :math:`1/(1+\Lambda(v)+\Lambda(l))`) or ``"masking_only"`` (:math:`G_1(v)`,
    for which :math:`A + B = 1` wherever no reflection falls below the horizon:
    the white-furnace identity of a microfacet BRDF without shadowing).
    Only ``separable`` matches the model (and GT); the others measure what
    a different G in the LUT costs.
    """
    if g_term not in LUT_G_TERMS:
        raise ValueError(f"LUT g_term must be one of {LUT_G_TERMS}, got {g_term!r}")
    S = int(size)
    n_cells = S * S
    idx = dr.arange(UInt32, n_cells * n_samples)
    cell = idx // n_samples
    k = idx - cell * n_samples
    i = cell // S
    j = cell - i * S
    rough = (Float(i) + 0.5) / S
    NoV = (Float(j) + 0.5) / S
    alpha = roughness_to_alpha(rough)
    v = Array3f(dr.sqrt(dr.maximum(1.0 - NoV * NoV, 0.0)), 0.0, NoV)
    u1, u2 = _is.hammersley(k, n_samples)
    h = _is.sample_ggx_h(u1, u2, alpha)
    VoH = dr.dot(v, h)
    l = 2.0 * VoH * h - v
    NoL = l.z
    NoH = h.z
    if g_term == "separable":
        G = G_separable(NoL, NoV, alpha)
    elif g_term == "schlick_ggx":
        kk = alpha * 0.5
        pos_l = dr.maximum(NoL, 0.0)
        G = (NoV / (NoV * (1.0 - kk) + kk)) * (pos_l / (pos_l * (1.0 - kk) + kk))
    elif g_term == "height_correlated":
        G = dr.select(NoL > 0, 1.0 / (1.0 + Lambda(NoV, alpha) + Lambda(dr.maximum(NoL, 1e-6), alpha)), 0.0)
    else:
        G = G1(NoV, alpha)
    g_vis = dr.select((NoL > 0) & (VoH > 0), G * VoH / dr.maximum(NoH * NoV, 1e-12), 0.0)
    Fc = _mf.F_Schlick(VoH, 0.0)  # (1 - v.h)^5: F = F0 (1 - Fc) + Fc splits into the A and B sums
    A = dr.block_sum((1.0 - Fc) * g_vis, n_samples) / n_samples
    B = dr.block_sum(Fc * g_vis, n_samples) / n_samples
    lut = np.stack([np.asarray(A, np.float64), np.asarray(B, np.float64)], axis=-1).reshape(S, S, 2)
    # A + B is the white directional albedo, <= 1; the estimate can exceed it by a few 1e-5 (at
    # glossy texels, where single samples of G (v.h)/((n.h)(n.v)) exceed 1): scale those back
    total = lut.sum(axis=-1, keepdims=True)
    lut = np.where(total > 1.0, lut / np.maximum(total, 1e-30), lut)
    return np.clip(lut, 0.0, 1.0).astype(np.float32)


def quantize_lut(lut: np.ndarray, precision: str = "float32") -> np.ndarray:
    """The LUT as stored in a texture of ``precision`` (float32, float16 or unorm8), returned as float32.

    unorm8 stores round(255 x) / 255 of values clamped to [0, 1] (A, B lie in [0, 1]).
    """
    if precision == "float32":
        return lut.astype(np.float32)
    if precision == "float16":
        return lut.astype(np.float16).astype(np.float32)
    if precision == "unorm8":
        return (np.round(np.clip(lut, 0.0, 1.0) * 255.0) / 255.0).astype(np.float32)
    raise ValueError(f"LUT precision must be float32, float16 or unorm8, got {precision!r}")


def lut_lookup(lut: np.ndarray, NoV, roughness, filter: str = "bilinear"):
    """(A, B) at ``NoV`` and ``roughness``: bilinear (or nearest) over texel centres, clamp to edge."""
    S = lut.shape[0]
    A_tab = from_numpy(lut[..., 0])
    B_tab = from_numpy(lut[..., 1])
    x = dr.clip(Float(NoV) * S - 0.5, 0.0, S - 1.0)
    y = dr.clip(Float(roughness) * S - 0.5, 0.0, S - 1.0)
    if filter == "nearest":
        xi, yi = UInt32(dr.round(x)), UInt32(dr.round(y))
        i = yi * S + xi
        return dr.gather(Float, A_tab, i), dr.gather(Float, B_tab, i)
    if filter != "bilinear":
        raise ValueError(f"LUT filter must be 'bilinear' or 'nearest', got {filter!r}")
    x0f, y0f = dr.floor(x), dr.floor(y)
    fx, fy = x - x0f, y - y0f
    x0, y0 = UInt32(x0f), UInt32(y0f)
    x1, y1 = dr.minimum(x0 + 1, S - 1), dr.minimum(y0 + 1, S - 1)
    out = []
    for tab in (A_tab, B_tab):
        a = dr.lerp(dr.gather(Float, tab, y0 * S + x0), dr.gather(Float, tab, y0 * S + x1), fx)
        b = dr.lerp(dr.gather(Float, tab, y1 * S + x0), dr.gather(Float, tab, y1 * S + x1), fx)
        out.append(dr.lerp(a, b, fy))
    return out[0], out[1]


def specular_filtered_is(dp: _dp.DualParaboloid, wo, base_color, roughness, metallic,
                         n_samples: int = SPECULAR_SAMPLES, lod_bias: float = _is.LOD_BIAS,
                         sequence: str = "hammersley", lod_formula: str = "colbert_krivanek") -> Array3f:
    r"""Specular reflection by filtered importance sampling *without* the split sum (Colbert & Krivanek 2007).

    The normal is +Z. For view(s) ``wo`` and Hammersley samples :math:`h_k \sim D\cos\theta_h`,
    :math:`l_k = 2(v\cdot h_k)h_k - v`, each sample is read from the mip chain at the lod of its pdf
    :math:`p(l_k) = D(h_k)(n\cdot h_k)/(4\,v\cdot h_k)`, and the estimator is the plain Monte
    Carlo sum of the full integrand (F and G per sample, nothing factored out):

    .. math:: L_s \approx \frac1N\sum_k \frac{L_{\mathrm{lod}_k}(l_k)\,f_s(l_k, v)\,(n\cdot l_k)}{p(l_k)}
              = \frac1N\sum_k L_{\mathrm{lod}_k}(l_k)\,F\,\frac{G\,(v\cdot h_k)}{(n\cdot h_k)(n\cdot v)}

    This is the ladder step between the exact integral and the split sum.
    """
    from .microfacet import F_Schlick, base_color_to_F0
    v = dr.normalize(Array3f(opaque(wo)))
    n = dr.width(v)
    a = roughness_to_alpha(opaque(float(roughness)))
    F0 = base_color_to_F0(opaque(base_color), opaque(float(metallic)))

    def sample(u1, u2):
        h = _is.sample_ggx_h(u1, u2, a)
        VoH = dr.dot(v, h)
        l = 2.0 * VoH * h - v
        NoL, NoV, NoH = l.z, v.z, h.z
        pdf = _is.pdf_ggx_l(NoH, VoH, a)
        L = _dp.lookup(dp, l, _sample_lod(dp, pdf, l, n_samples, lod_bias, lod_formula))
        g_vis = dr.select((NoL > 0) & (VoH > 0) & (NoV > 0),
                          G_separable(NoL, NoV, a) * VoH / dr.maximum(NoH * NoV, 1e-12), 0.0)
        return (L * F_Schlick(VoH, F0) * g_vis,)

    (total,) = _sample_sums(n, n_samples, sequence, sample, (dr.zeros(Array3f, n),))
    return total / opaque(float(n_samples))  # an input, as the loop's N: one kernel for every N
