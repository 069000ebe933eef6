r"""Brute-force Monte Carlo reference of the specular reflection integral, in drjit.

The specular part of the light leaving the decor plane towards :math:`v`,

.. math:: L_s(v) = \int_{H^+} L(l)\,f_s(l, v)\,(n\cdot l)\,dl,

is estimated straight from the equirectangular map (the shared lookup
:func:`realtime_model.envmap.radiance`) by multiple importance sampling
(Veach & Guibas 1995) of two strategies, one sample of each per pair:

- *environment sampling*: a cell between four texel data points, cut at the
  horizon (the table blocks everything below it), is chosen with probability
  proportional to the largest corner luminance times the cell's solid angle,
  then a direction uniform in solid angle inside it;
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
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from realtime_model import envmap as _envmap
from realtime_model import importance_sampling as _is
from realtime_model import microfacet as _mf
from realtime_model._dr import Array3f, Float, UInt32, dr
from drjit.llvm.ad import PCG32

from realtime_model.tone_mapping import REC709_Y

#: Sample pairs per batch (one kernel launch).
BATCH = 1 << 20


@dataclass
class EnvSampler:
    """Piecewise-constant cell distribution over the upper hemisphere of a map (see module docstring)."""

    env: _envmap.Equirect
    cdf: object  # Float, inclusive prefix sums of cell probabilities (W * (H-1) cells, row-major)
    pmf: object  # Float
    omega: object  # Float, solid angle of the cells of each row (H - 1), cut at the horizon
    cos0: object  # Float, cos(theta) of the upper edge of each row of cells
    cos1: object  # Float, cos(theta) of the lower edge, cut at the horizon (>= 0)

    @staticmethod
    def build(env: _envmap.Equirect) -> "EnvSampler":
        H, W = env.height, env.width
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
        cdf = np.cumsum(pmf)
        cdf[-1] = 1.0
        f32 = lambda a: Float(np.asarray(a, np.float64).astype(np.float32))  # noqa: E731
        return EnvSampler(env, f32(cdf), f32(pmf), f32(np.maximum(omega, 1e-30)), f32(cos0), f32(cos1))

    def sample(self, u0, u1, u2):
        """World directions and their solid-angle pdf, from three uniform numbers."""
        H, W = self.env.height, self.env.width
        n = (H - 1) * W
        idx = dr.binary_search(0, n - 1, lambda i: dr.gather(Float, self.cdf, i) < u0)
        i, j = idx // W, idx % W
        cos_t = dr.lerp(dr.gather(Float, self.cos0, i), dr.gather(Float, self.cos1, i), u1)
        u = (Float(j) + 0.5 + u2) / W
        u = u - dr.floor(u)
        d = _envmap.uv_to_direction(u, dr.safe_acos(cos_t) / math.pi)
        pdf = dr.gather(Float, self.pmf, idx) / dr.gather(Float, self.omega, i)
        return _envmap.map_to_world(d, self.env.rotation_deg), pdf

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

    drjit's ``PCG32(size, initstate, initseq)`` gives lane ``i`` the stream ``initseq + i``. Each seed owns
    the :data:`MAX_PAIRS` streams from ``seed * 2**32``, so no two pairs of any estimates share a stream
    (batches seeded with consecutive ``initseq`` would repeat each other's lanes, shifted by one, and
    the standard error would be too small by the square root of the number of batches).
    """
    return (int(seed) % (1 << 31)) << 32


#: Most sample pairs of one estimate (each in its own PCG32 stream, :func:`stream_base`).
MAX_PAIRS = 1 << 32


def specular_mc(sampler: EnvSampler, wo, base_color, roughness: float, metallic: float,
                pairs: int = 1 << 22, seed: int = 0):
    """(mean RGB, standard error RGB) of the specular integral by MIS Monte Carlo (module docstring).

    Every pair is independent: pair ``k`` has its own PCG32 stream (:func:`stream_base`)."""
    if not 1 < pairs <= MAX_PAIRS:
        raise ValueError(f"pairs={pairs}: allowed are 2 to {MAX_PAIRS}")
    alpha = max(roughness * roughness, _mf.ALPHA_MIN)
    v_np = np.asarray(wo, float) / np.linalg.norm(wo)
    c = Array3f(*[float(x) for x in base_color])
    s1 = np.zeros(3)
    s2 = np.zeros(3)
    done = 0
    batch = 0
    while done < pairs:
        k = min(BATCH, pairs - done)
        rng = PCG32(size=k, initstate=_splitmix64(seed, batch), initseq=stream_base(seed) + done)
        v = Array3f(*[dr.full(Float, float(x), k) for x in v_np])
        total = dr.zeros(Array3f, k)
        # environment sample
        l_e, p_e = sampler.sample(rng.next_float32(), rng.next_float32(), rng.next_float32())
        # BRDF sample (visible normals)
        h = _is.sample_vndf(v, rng.next_float32(), rng.next_float32(), alpha)
        l_b = _is.reflect(v, h)
        for l, p_own in ((l_e, None), (l_b, None)):
            hh = dr.normalize(l + v)
            p_b = dr.select(dr.dot(v, hh) > 0, _is.pdf_vndf_l(v, hh, alpha), 0.0)
            p_env = sampler.pdf(l)
            f = _mf.specular(l, v, c, roughness, metallic)
            L = _envmap.radiance(sampler.env, l)
            w = dr.maximum(l.z, 0.0) / dr.maximum(p_env + p_b, 1e-30)
            total = total + dr.select(l.z > 0, L * f * w, 0.0)
        dr.eval(total)
        for ch in range(3):  # one contiguous channel at a time: a strided (k, 3) reduction is several times slower
            t = np.asarray(total[ch], np.float64)
            s1[ch] += t.sum()
            s2[ch] += t @ t
        done += k
        batch += 1
    mean = s1 / done
    var = np.maximum(s2 / done - mean * mean, 0.0)
    return mean, np.sqrt(var / (done - 1))
