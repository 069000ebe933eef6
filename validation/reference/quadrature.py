r"""Slow, obviously-right reference for an angle case: deterministic float64 quadrature.

The outgoing radiance of the decor plane (normal +Z) towards :math:`\omega_o`,

.. math:: L_o(\omega_o) = \int_{H^+} L(\omega_i)\,f(\omega_i, \omega_o)\cos\theta_i\,d\omega_i,

is summed over a ``k``-times supersampled equirectangular grid: node
:math:`(i, j)` at :math:`\theta_i = \pi(i + 1/2)/(kH)`,
:math:`\phi_j = 2\pi(j + 1/2)/(kW)` with weight
:math:`\Delta\omega_{ij} = (\cos\theta_i^- - \cos\theta_i^+)\,2\pi/(kW)`, and
:math:`L` read with the shared bilinear lookup
(:func:`realtime_model.envmap.radiance`). The BRDF is evaluated in float64
numpy from the formulas of :mod:`realtime_model.microfacet` re-derived here
independently, so this also cross-checks that module.

It needs no random numbers, so it carries no noise, only a discretisation
error that shrinks with ``k``; it is accurate when the BRDF lobe spans many
nodes (roughly ``roughness >= 0.2`` at ``k = 4`` on a 1024 x 512 map).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from realtime_model import envmap as _envmap
from realtime_model._dr import Float64, UInt32, dr, vec3_from_numpy
from realtime_model.microfacet import ALPHA_MIN, DIELECTRIC_F0  # the material's definition, shared


def brdf_numpy(wi: np.ndarray, wo: np.ndarray, base_color, roughness: float, metallic: float,
               specular_lobe: bool = True) -> np.ndarray:
    """The model's BRDF in float64 numpy; ``wi`` (N, 3), ``wo`` (3,) unit vectors, local frame (+Z normal);
    without its specular lobe when ``specular_lobe`` is False (a Lambertian material)."""
    c = np.asarray(base_color, float)
    a = max(roughness * roughness, ALPHA_MIN)
    a2 = a * a
    cos_i, cos_o = wi[:, 2], float(wo[2])
    h = wi + wo[None, :]
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    NoH, VoH = h[:, 2], h @ wo
    D = np.where(NoH > 0, a2 / (math.pi * (NoH ** 2 * (a2 - 1) + 1) ** 2), 0.0)

    def G1(ct):
        ct = np.maximum(ct, 1e-12)
        tan2 = np.maximum(1 - ct * ct, 0) / (ct * ct)
        return np.where(ct > 0, 2.0 / (1.0 + np.sqrt(1.0 + a2 * tan2)), 0.0)

    F0 = DIELECTRIC_F0 * (1 - metallic) + c * metallic
    F = F0[None, :] + (1 - F0[None, :]) * np.clip(1 - VoH, 0, 1)[:, None] ** 5
    spec = (D * G1(cos_i) * G1(np.full_like(cos_i, cos_o)) / np.maximum(4 * cos_i * cos_o, 1e-12))[:, None] * F
    f = (1 - metallic) * c[None, :] / math.pi + (spec if specular_lobe else 0.0)
    return np.where(((cos_i > 0) & (cos_o > 0))[:, None], f, 0.0)


def reference_radiance(env: _envmap.Equirect, base_color, roughness: float, metallic: float,
                       wo, supersample: int = 4, chunk: int = 1 << 20) -> np.ndarray:
    """:math:`L_o(\\omega_o)` of the lit plane by float64 quadrature (see module docstring), RGB."""
    wo = np.asarray(wo, float)
    wo = wo / np.linalg.norm(wo)
    H, W = env.height * supersample, env.width * supersample
    H_up = H // 2  # nodes with theta < pi/2 only (the plane blocks the lower hemisphere)
    th_e = np.arange(H_up + 1) * math.pi / H
    th = (np.arange(H_up) + 0.5) * math.pi / H
    band = (np.cos(th_e[:-1]) - np.cos(th_e[1:])) * 2 * math.pi / W
    ph = (np.arange(W) + 0.5) * 2 * math.pi / W
    total = np.zeros(3)
    rows_per_chunk = max(1, chunk // W)
    for r0 in range(0, H_up, rows_per_chunk):
        t = th[r0:r0 + rows_per_chunk]
        T, P = np.meshgrid(t, ph, indexing="ij")
        d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
        L = _envmap.radiance(env, vec3_from_numpy(d))
        L = np.stack([np.asarray(L[k], dtype=np.float64) for k in range(3)], -1)
        f = brdf_numpy(d, wo, base_color, roughness, metallic)
        w = np.repeat(band[r0:r0 + rows_per_chunk], W) * d[:, 2]
        total += (L * f * w[:, None]).sum(axis=0)
    return total


def exact_irradiance_up(env: _envmap.Equirect) -> np.ndarray:
    r"""Irradiance of the decor plane, :math:`E = \int_{H^+} L(\omega)\cos\theta\,d\omega`, RGB, float64.

    Quadrature on the texel data points of the lookup (the nodes of the SH
    transform), so that the difference from the SH irradiance :math:`E_{SH}(+Z)`
    is the SH approximation alone: truncation to l <= 2, whose clamped-cosine
    kernel also picks up light from below the horizon, which the table blocks.
    """
    d, w = _envmap.texel_directions_and_weights(env.width, env.height, env.rotation_deg)
    z = np.asarray(d.z, np.float64)
    w = np.asarray(w, np.float64) * np.maximum(z, 0.0)
    L = np.stack([np.asarray(c, np.float64) for c in env.channels], -1)
    return (L * w[:, None]).sum(axis=0)


def specular_albedo_quadrature(NoV: float, roughness: float, F0=1.0, g_term: str = "separable",
                               n_u: int = 2048, n_phi: int = 512):
    r"""Directional albedo :math:`\int f_s \cos\theta_l\,d\omega_l` of the specular lobe, float64.

    Midpoint quadrature in the variables (u, phi) of GGX half-vector sampling,
    where :math:`D\cos\theta_h\,d\omega_h = du\,d\phi/2\pi` with
    :math:`\cos^2\theta_h = (1-u)/(1+(\alpha^2-1)u)`, so the integrand is
    :math:`G\,F\,(v\cdot h)/((n\cdot h)(n\cdot v))` on a regular grid; it resolves
    even very narrow lobes. ``F0`` may be a scalar or RGB (then the result is RGB,
    :math:`F_0 A + B` with Karis' scale and bias). ``g_term``: ``"separable"`` (the model's)
    or ``"masking_only"`` (G1(v)).

    Memoised: a suite asks for few distinct (n.v, roughness) pairs many times (the quick suite, 25 in 300
    calls), and the answer depends on nothing else (:func:`_albedo_scale_bias`, :func:`_albedo_scalar`).
    """
    F0 = np.asarray(F0, float)
    if F0.ndim == 0:
        return _albedo_scalar(float(NoV), float(roughness), float(F0), g_term, int(n_u), int(n_phi))
    A, B = _albedo_scale_bias(float(NoV), float(roughness), g_term, int(n_u), int(n_phi))
    return F0 * A + B


def _lobe(NoV: float, roughness: float, g_term: str, n_u: int, n_phi: int):
    """The quadrature grid of :func:`specular_albedo_quadrature`: ``(G v.h/(n.h n.v), (1 - v.h)^5)``."""
    a = max(roughness ** 2, ALPHA_MIN)
    a2 = a * a
    u = (np.arange(n_u) + 0.5) / n_u
    ph = (np.arange(n_phi) + 0.5) / n_phi * 2 * math.pi
    U, P = np.meshgrid(u, ph, indexing="ij")
    c2 = (1 - U) / (1 + (a2 - 1) * U)
    ct, st = np.sqrt(c2), np.sqrt(1 - c2)
    h = np.stack([st * np.cos(P), st * np.sin(P), ct], -1)
    v = np.array([math.sqrt(max(1 - NoV * NoV, 0.0)), 0.0, NoV])
    VoH = h @ v
    l = 2 * VoH[..., None] * h - v
    NoL = l[..., 2]

    def G1(c):
        c = np.maximum(c, 1e-12)
        return 2 / (1 + np.sqrt(1 + a2 * (1 - c * c) / (c * c)))
    G = G1(NoL) * G1(NoV) if g_term == "separable" else G1(NoV) + 0 * NoL
    g_vis = np.where((NoL > 0) & (VoH > 0), G * VoH / (ct * NoV), 0.0)
    Fc = np.clip(1 - VoH, 0, 1) ** 5
    return g_vis, Fc


def _albedo_sums(NoV: float, roughness: float, g_term: str, n_u: int, n_phi: int) -> tuple:
    """The means of ``g_vis`` and ``g_vis Fc`` over the grid of :func:`_lobe`, evaluated in one float64 drjit kernel.

    The same nodes and formulas as :func:`_lobe` (the numpy statement of them, which a test holds this
    to); n.v and alpha^2 are opaque inputs, so one compiled kernel serves every pair of a suite."""
    a = max(roughness ** 2, ALPHA_MIN)
    a2 = dr.opaque(Float64, a * a)
    nv = dr.opaque(Float64, float(NoV))
    sv = dr.opaque(Float64, math.sqrt(max(1 - NoV * NoV, 0.0)))
    k = dr.arange(UInt32, n_u * n_phi)
    i, j = k // n_phi, k % n_phi
    U = (Float64(i) + 0.5) / n_u
    P = (Float64(j) + 0.5) * (2 * math.pi / n_phi)
    c2 = (1 - U) / (1 + (a2 - 1) * U)
    ct, st = dr.sqrt(c2), dr.sqrt(1 - c2)
    sp, cp = dr.sincos(P)
    hx, hz = st * cp, ct
    VoH = hx * sv + hz * nv
    NoL = 2 * VoH * hz - nv

    def G1(c):
        c = dr.maximum(c, 1e-12)
        return 2 / (1 + dr.sqrt(1 + a2 * (1 - c * c) / (c * c)))
    G = G1(NoL) * G1(nv) if g_term == "separable" else G1(nv) + 0 * NoL
    g_vis = dr.select((NoL > 0) & (VoH > 0), G * VoH / (ct * nv), 0.0)
    Fc = dr.clip(1 - VoH, 0, 1)
    Fc2 = Fc * Fc
    x0, x1 = g_vis, g_vis * (Fc2 * Fc2 * Fc)
    dr.eval(x0, x1)
    # summed by numpy: the same order whatever drjit's thread count (its own reduction splits by threads)
    return float(np.mean(np.asarray(x0))), float(np.mean(np.asarray(x1)))


@lru_cache(maxsize=4096)
def _albedo_scale_bias(NoV: float, roughness: float, g_term: str, n_u: int, n_phi: int) -> tuple:
    """Karis' (A, B): the albedo is :math:`F_0 A + B`."""
    S0, S1 = _albedo_sums(NoV, roughness, g_term, n_u, n_phi)
    return S0 - S1, S1


def _albedo_scalar(NoV: float, roughness: float, F0: float, g_term: str, n_u: int, n_phi: int) -> float:
    A, B = _albedo_scale_bias(NoV, roughness, g_term, n_u, n_phi)
    return F0 * A + B


def _grid(env: _envmap.Equirect, supersample: int, upper_only: bool):
    H, W = env.height * supersample, env.width * supersample
    rows = H // 2 if upper_only else H
    th_e = np.arange(rows + 1) * math.pi / H
    th = (np.arange(rows) + 0.5) * math.pi / H
    band = (np.cos(th_e[:-1]) - np.cos(th_e[1:])) * 2 * math.pi / W
    ph = (np.arange(W) + 0.5) * 2 * math.pi / W
    T, P = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    L = _envmap.radiance(env, vec3_from_numpy(d))
    L = np.stack([np.asarray(L[k], dtype=np.float64) for k in range(3)], -1)
    return d, np.repeat(band, W), L


def exact_first_sum(env: _envmap.Equirect, R, roughness: float, supersample: int = 4) -> np.ndarray:
    r"""Karis' first sum without sampling error: :math:`\int L(l)\,p(l)\,(R\cdot l)^+ / \int p(l)\,(R\cdot l)^+`.

    With n = v = R the sample density is :math:`p(l) = D(h)/4`, h the half vector of R and l.
    """
    return exact_first_sums(env, np.asarray(R, float)[None], roughness, supersample)[0]


def exact_first_sums(env: _envmap.Equirect, Rs, roughness: float, supersample: int = 4) -> np.ndarray:
    """:func:`exact_first_sum` at every direction of ``Rs`` ``(M, 3)``, ``(M, 3)``: the map's grid is looked up once."""
    d, w, L = _grid(env, supersample, upper_only=False)
    a = max(roughness * roughness, ALPHA_MIN)
    a2 = a * a
    out = []
    for R in np.asarray(Rs, float):
        R = R / np.linalg.norm(R)
        h = d + R
        h /= np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-300)
        NoH = h @ R
        D = np.where(NoH > 0, a2 / (math.pi * (NoH ** 2 * (a2 - 1) + 1) ** 2), 0.0)
        wt = D * np.maximum(d @ R, 0.0) * w
        out.append((L * wt[:, None]).sum(axis=0) / wt.sum())
    return np.array(out)


def sh_float64(rgb: np.ndarray, order: int = 3) -> np.ndarray:
    """Float64 numpy SH projection on the lookup's texel grid (the reference of the drjit transform)."""
    H, W = rgb.shape[:2]
    th_edges = np.clip((np.arange(H + 1) - 0.5) * math.pi / (H - 1), 0.0, math.pi)
    band = (np.cos(th_edges[:-1]) - np.cos(th_edges[1:])) * (2 * math.pi / W)
    th = np.arange(H) * math.pi / (H - 1)
    ph = (np.arange(W) + 0.5) / W * 2 * math.pi
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    x, y, z = np.sin(TH) * np.sin(PH), np.sin(TH) * np.cos(PH), np.cos(TH)  # u = atan2(x, y) / 2 pi
    # the real SH normalisations in closed form (RH01 eq. 3 publishes them rounded: 0.282095, 0.488603,
    # 1.092548, 0.315392, 0.546274; the rounding was 1.4e-6 relative, more than float32's)
    k0 = 0.5 / math.sqrt(math.pi)
    k1, k2 = math.sqrt(3.0) * k0, math.sqrt(15.0) * k0
    k20, k22 = 0.5 * math.sqrt(5.0) * k0, 0.5 * k2
    Y = [k0 + 0 * x, k1 * y, k1 * z, k1 * x, k2 * x * y, k2 * y * z, k20 * (3 * z * z - 1), k2 * x * z,
         k22 * (x * x - y * y)]
    w = np.repeat(band[:, None], W, axis=1)
    return np.array([[np.sum(rgb[..., c].astype(np.float64) * Yk * w) for c in range(3)] for Yk in Y[:order * order]])


def bilinear_equirect_float64(rgb: np.ndarray, d: np.ndarray, rotation_deg: float = 0.0) -> np.ndarray:
    """The shared bilinear lookup (:func:`realtime_model.envmap.radiance`) in float64 numpy; ``d`` (..., 3) unit."""
    H, W = rgb.shape[:2]
    if rotation_deg:
        c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
        d = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1], d[..., 2]], -1)
    u = (np.arctan2(d[..., 0], d[..., 1]) / (2 * math.pi)) % 1.0
    v = np.arccos(np.clip(d[..., 2], -1, 1)) / math.pi
    x, y = u * W - 0.5, v * (H - 1)
    x0 = np.floor(x).astype(np.int64)
    y0 = np.minimum(np.floor(y).astype(np.int64), H - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0 %= W
    x1 = (x0 + 1) % W
    a = rgb[y0, x0] * (1 - fx) + rgb[y0, x1] * fx
    b = rgb[y0 + 1, x0] * (1 - fx) + rgb[y0 + 1, x1] * fx
    return a * (1 - fy) + b * fy


def dual_paraboloid_float64(rgb: np.ndarray, resolution: int, supersample: int, rotation_deg: float = 0.0,
                            mip_filter: str = "solid_angle") -> list:
    """Float64 numpy dual-paraboloid chain (the reference of :func:`realtime_model.dual_paraboloid.build`).

    Level 0: ``supersample**2`` bilinear lookups per texel weighted by the Jacobian
    :math:`4/(1+s^2+t^2)^2`, over the whole square (the beyond-horizon border included);
    every coarser level: the 2 x 2 children weighted by their exact solid angles (or equally,
    ``box``). Returns one ``(2, R_k, R_k, 3)`` array per level (upper, lower).
    """
    from realtime_model import dual_paraboloid as _dp
    R, sub = int(resolution), int(supersample)
    rgb = np.asarray(rgb, np.float64)
    s, t = _dp.texel_centers(R, sub)
    w = 4.0 / (1.0 + s * s + t * t) ** 2
    lv = []
    for upper in (True, False):
        L = bilinear_equirect_float64(rgb, _dp.st_to_direction(s, t, upper), rotation_deg)
        lv.append((L * w[..., None]).reshape(R, sub, R, sub, 3).sum(axis=(1, 3))
                  / w.reshape(R, sub, R, sub).sum(axis=(1, 3))[..., None])
    level = np.stack(lv)
    levels = [level]
    while level.shape[1] > 1:
        r = level.shape[1] // 2
        wc = _dp.texel_solid_angles(2 * r) if mip_filter == "solid_angle" else np.ones((2 * r, 2 * r))
        wc = wc[None, ..., None]
        level = ((level * wc).reshape(2, r, 2, r, 2, 3).sum(axis=(2, 4))
                 / wc.reshape(1, r, 2, r, 2, 1).sum(axis=(2, 4)))
        levels.append(level)
    return levels
