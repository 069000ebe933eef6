r"""Brute-force Monte Carlo reference of the specular reflection integral, in drjit.

The specular part of the light leaving the decor plane towards :math:`v`,

.. math:: L_s(v) = \int_{H^+} L(l)\,f_s(l, v)\,(n\cdot l)\,dl,

is estimated straight from the equirectangular map (the shared lookup
:func:`realtime_model.envmap.radiance`) by multiple importance sampling
(Veach & Guibas 1995) of two strategies, one sample of each per pair:

- *environment sampling*: a cell between four texel data points, cut at the
  horizon (the table blocks everything below it), is chosen with probability
  proportional to the largest corner luminance times the cell's solid angle
  (Walker's alias method, Vose's construction: a uniform cell, then a 32-bit
  coin between it and its alias), then a direction uniform in solid angle
  inside it;
- *BRDF sampling*: GGX visible normals (Heitz 2018) around the true n and v.

With the balance heuristic each pair contributes

.. math:: X = \sum_{s \in \{e, b\}} \frac{L(l_s)\,f_s(l_s, v)\,(n\cdot l_s)}{p_e(l_s) + p_b(l_s)},

an unbiased estimate of :math:`L_s`; the reference is the mean of K pairs
with standard error :math:`s_X/\sqrt K`. (The diffuse part needs no Monte
Carlo: it is :math:`(1-m)\,c/\pi` times the exact irradiance of
:func:`validation.reference.quadrature.exact_irradiance_up`.)

References
----------
- Veach, E., Guibas, L. (1995). Optimally combining sampling techniques for
  Monte Carlo rendering. SIGGRAPH 1995. Eq. 3 (balance heuristic).
- Heitz, E. (2018). Sampling the GGX distribution of visible normals. JCGT 7(4).
- Walker, A. J. (1977). An efficient method for generating discrete random variables with general
  distributions. ACM TOMS 3(3). Vose, M. D. (1991). A linear algorithm for generating random numbers with a
  given distribution. IEEE TSE 17(9).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from realtime_model import envmap as _envmap
from realtime_model import importance_sampling as _is
from realtime_model import microfacet as _mf
from realtime_model._dr import PCG32, Array3f, Array3f64, Float, UInt32, UInt64, dr, from_numpy, opaque

from realtime_model.tone_mapping import REC709_Y

def alias_table(pmf) -> tuple:
    """Walker's alias table of a discrete distribution (Vose 1991), in float64: ``(prob, alias)`` such that
    drawing a cell ``k`` uniformly and keeping it with probability ``prob[k]``, else taking ``alias[k]``, picks
    cell ``i`` with probability ``pmf[i]`` (``pmf`` sums to 1; cells of probability 0 are never picked)."""
    p = np.asarray(pmf, np.float64)
    n = p.size
    q = (p * (n / p.sum())).tolist()
    prob, alias = [1.0] * n, list(range(n))
    small = [i for i, x in enumerate(q) if x < 1.0]
    large = [i for i, x in enumerate(q) if x >= 1.0]
    while small and large:
        s, g = small.pop(), large[-1]
        prob[s], alias[s] = q[s], g
        q[g] = (q[g] + q[s]) - 1.0
        if q[g] < 1.0:
            small.append(large.pop())
    # what is left holds 1 to rounding: it keeps itself (prob 1)
    return np.array(prob), np.array(alias, np.int64)


#: The alias coin's resolution: a cell keeps itself when a uniform 32-bit integer is below its threshold.
COIN = 1 << 32
#: Bits of a packed alias-table entry that hold the alias (the threshold, 0 to 2^32, is above them).
ALIAS_BITS = 31


def pack_alias_table(prob, alias) -> np.ndarray:
    """One uint64 per cell: the coin threshold ``round(prob * 2^32)`` (0 to 2^32) above the alias's
    :data:`ALIAS_BITS` bits, so that a sample reads its cell's entry with one gather."""
    thr = np.rint(np.clip(np.asarray(prob, np.float64), 0.0, 1.0) * COIN).astype(np.uint64)
    return (thr << np.uint64(ALIAS_BITS)) | np.asarray(alias, np.uint64)


def pick_probabilities(packed) -> np.ndarray:
    """The exact probability (float64) with which :meth:`EnvSampler.sample` picks each cell from ``packed``
    (:func:`pack_alias_table`): its own threshold's share, plus what the cells aliased to it pass on."""
    packed = np.asarray(packed, np.uint64)
    n = packed.size
    keep = (packed >> np.uint64(ALIAS_BITS)).astype(np.float64) / COIN
    alias = (packed & np.uint64((1 << ALIAS_BITS) - 1)).astype(np.int64)
    out = keep / n
    np.add.at(out, alias, (1.0 - keep) / n)
    return out


@dataclass
class EnvSampler:
    """Piecewise-constant cell distribution over the upper hemisphere of a map (see module docstring)."""

    env: _envmap.Equirect
    table: object  # UInt64, the packed alias table of the cells (pack_alias_table; W * (H-1) cells, row-major)
    pmf: object  # Float
    omega: object  # Float, solid angle of the cells of each row (H - 1), cut at the horizon
    cos0: object  # Float, cos(theta) of the upper edge of each row of cells
    cos1: object  # Float, cos(theta) of the lower edge, cut at the horizon (>= 0)

    @staticmethod
    def build(env: _envmap.Equirect) -> "EnvSampler":
        H, W = env.height, env.width
        if (H - 1) * W >= 1 << ALIAS_BITS:
            raise ValueError(f"a {W}x{H} map has more cells than an alias table of {ALIAS_BITS}-bit aliases holds")
        Y = sum(w * np.asarray(c, np.float64) for w, c in zip(REC709_Y, env.channels)).reshape(H, W)
        Y = np.maximum(Y, 0.0)
        Yr = np.roll(Y, -1, axis=1)
        corner = np.maximum(np.maximum(Y[:-1], Y[1:]), np.maximum(Yr[:-1], Yr[1:]))
        corner += 1e-6 * max(float(corner.mean()), 1e-12)  # every cell above the horizon can be chosen
        th = np.arange(H) * math.pi / (H - 1)
        cos0 = np.cos(th[:-1])
        cos1 = np.maximum(np.cos(th[1:]), 0.0)
        omega = np.maximum(cos0 - cos1, 0.0) * (2 * math.pi / W)
        weight = corner * omega[:, None]
        pmf = (weight / weight.sum()).ravel()
        return EnvSampler(env, from_numpy(pack_alias_table(*alias_table(pmf)), UInt64), from_numpy(pmf),
                          from_numpy(np.maximum(omega, 1e-30)), from_numpy(cos0), from_numpy(cos1))

    @property
    def cells(self) -> int:
        """The number of cells, ``W * (H - 1)``."""
        return (self.env.height - 1) * self.env.width

    def sample(self, cell, coin, u1, u2):
        """World directions and their solid-angle pdf: ``cell`` uniform in ``[0, cells)`` and ``coin`` a uniform
        32-bit integer (UInt32) pick the cell through the alias table, ``u1`` and ``u2`` (uniform in [0, 1)) the
        direction inside it."""
        W = self.env.width
        entry = dr.gather(UInt64, self.table, UInt32(cell))
        keep = UInt64(coin) < (entry >> ALIAS_BITS)
        idx = dr.select(keep, UInt32(cell), UInt32(entry & ((1 << ALIAS_BITS) - 1)))
        i, j = idx // W, idx % W
        cos_t = dr.lerp(dr.gather(Float, self.cos0, i), dr.gather(Float, self.cos1, i), u1)
        u = (Float(j) + 0.5 + u2) / W
        u = u - dr.floor(u)
        d = _envmap.uv_to_direction(u, dr.safe_acos(cos_t) / math.pi)
        pdf = dr.gather(Float, self.pmf, idx) / dr.gather(Float, self.omega, i)
        return _envmap.map_to_world(d, self.env.rotation_deg), pdf

    def draw(self, rng):
        """:meth:`sample` of the next numbers of ``rng`` (a PCG32): the cell, the coin, then ``u1`` and ``u2``."""
        cell = rng.next_uint32_bounded(self.cells)
        coin = rng.next_uint32()
        return self.sample(cell, coin, rng.next_float32(), rng.next_float32())

    def pdf(self, d):
        """Solid-angle pdf of :meth:`sample` at world direction(s) ``d``."""
        H, W = self.env.height, self.env.width
        u, v = _envmap.direction_to_uv(_envmap.world_to_map(Array3f(d), self.env.rotation_deg))
        x = u * W - 0.5
        j = dr.int32_array_t(Float)(dr.floor(x))
        j = UInt32(dr.select(j < 0, j + W, j))
        i = UInt32(dr.clip(dr.floor(v * (H - 1)), 0.0, H - 2.0))
        p = dr.gather(Float, self.pmf, i * W + j) / dr.gather(Float, self.omega, i)
        return dr.select(d.z > 0, p, 0.0)


def _splitmix64(*words: int) -> int:
    """A 64-bit hash of non-negative integers (SplitMix64's finaliser, Steele et al. 2014)."""
    x = 0x9E3779B97F4A7C15
    for w in words:
        x = (x ^ (int(w) & 0xFFFFFFFFFFFFFFFF)) * 0xBF58476D1CE4E5B9 & 0xFFFFFFFFFFFFFFFF
        x = (x ^ (x >> 27)) * 0x94D049BB133111EB & 0xFFFFFFFFFFFFFFFF
        x ^= x >> 31
    return x


def stream_base(seed: int) -> int:
    """First PCG32 stream (increment) of an estimate with ``seed``: pair ``k`` draws from stream base + k.

    Pair ``k`` is seeded with ``PCG32.seed(initstate + k, base + k)`` (:func:`_pair_value`). Each seed
    owns the :data:`MAX_PAIRS` streams from ``seed * 2**32``, so no two pairs of any estimates share a
    stream (estimates seeded with consecutive bases would repeat each other's pairs, shifted by one, and
    the standard error would be too small by the square root of the pairs they share).
    """
    return (int(seed) % (1 << 31)) << 32


#: Most sample pairs of one estimate (each in its own PCG32 stream, :func:`stream_base`).
MAX_PAIRS = 1 << 32
#: Lanes of one estimate's kernel: lane ``i`` draws the pairs ``i, i + LANES, i + 2 LANES, ...`` and sums
#: them (and their squares) in float64 registers, so only ``LANES`` partial sums leave the kernel.
LANES = 1 << 16


def _inputs(wo, base_color, roughness: float, metallic: float, seed: int) -> tuple:
    """An estimate's per-case values as opaque kernel inputs (:func:`realtime_model._dr.opaque`): not baked into the kernel as
    literals, so that one compiled kernel serves every view, material and seed on a map of a given size."""
    v = np.asarray(wo, float) / np.linalg.norm(wo)
    return (opaque(v), opaque(base_color), opaque(float(roughness)), opaque(float(metallic)),
            dr.opaque(UInt64, _splitmix64(seed)), dr.opaque(UInt64, stream_base(seed)))


def _pair_value(sampler: EnvSampler, k, inputs: tuple):
    """The estimate :math:`X` (RGB, module docstring) of pair(s) ``k`` (UInt64), each from its own stream."""
    v, c, roughness, metallic, state, base = inputs
    rng = PCG32(dr.width(k))
    rng.seed(state + k, base + k)
    alpha = _mf.roughness_to_alpha(roughness)
    # environment sample
    l_e, _ = sampler.draw(rng)
    # BRDF sample (visible normals)
    h = _is.sample_vndf(v, rng.next_float32(), rng.next_float32(), alpha)
    l_b = _is.reflect(v, h)
    total = dr.zeros(Array3f, dr.width(k))
    for l in (l_e, l_b):
        hh = dr.normalize(l + v)
        p_b = dr.select(dr.dot(v, hh) > 0, _is.pdf_vndf_l(v, hh, alpha), 0.0)
        f = _mf.specular(l, v, c, roughness, metallic)
        L = _envmap.radiance(sampler.env, l)
        w = dr.maximum(l.z, 0.0) / dr.maximum(sampler.pdf(l) + p_b, 1e-30)
        total = total + dr.select(l.z > 0, L * f * w, 0.0)
    return total


def _check_pairs(pairs: int) -> None:
    if not 1 < pairs <= MAX_PAIRS:
        raise ValueError(f"pairs={pairs}: allowed are 2 to {MAX_PAIRS}")


def pair_values(sampler: EnvSampler, wo, base_color, roughness: float, metallic: float, pairs: int,
                seed: int = 0) -> np.ndarray:
    """The reference of :func:`specular_mc`'s sums: every pair's :math:`X` (``(pairs, 3)`` float64), one lane
    per pair and no loop, for numpy to sum. Only for small ``pairs``: it holds them all in memory."""
    _check_pairs(pairs)
    x = _pair_value(sampler, dr.arange(UInt64, pairs), _inputs(wo, base_color, roughness, metallic, seed))
    return np.stack([np.asarray(x[ch], np.float64) for ch in range(3)], -1)


def specular_mc(sampler: EnvSampler, wo, base_color, roughness: float, metallic: float,
                pairs: int = 1 << 22, seed: int = 0):
    """(mean RGB, standard error RGB) of the specular integral by MIS Monte Carlo (module docstring).

    Every pair is independent: pair ``k`` has its own PCG32 stream (:func:`stream_base`). One kernel
    makes the whole estimate: :data:`LANES` lanes loop over the pairs and keep float64 sums of
    :math:`X` and :math:`X^2`; the view, material and seed are opaque inputs, so it is compiled once per
    map size (:func:`_inputs`)."""
    _check_pairs(pairs)
    inputs = _inputs(wo, base_color, roughness, metallic, seed)
    lanes = min(LANES, pairs)
    n = dr.opaque(UInt64, pairs)
    zero = dr.zeros(Array3f64, lanes)

    def body(k, s1, s2):
        x = Array3f64(_pair_value(sampler, k, inputs))
        return k + lanes, s1 + x, s2 + x * x

    _, s1, s2 = dr.while_loop((dr.arange(UInt64, lanes), zero, zero), lambda k, s1, s2: k < n, body)
    dr.eval(s1, s2)
    s1 = np.array([np.asarray(s1[ch], np.float64).sum() for ch in range(3)])
    s2 = np.array([np.asarray(s2[ch], np.float64).sum() for ch in range(3)])
    mean = s1 / pairs
    var = np.maximum(s2 / pairs - mean * mean, 0.0)
    return mean, np.sqrt(var / (pairs - 1))
