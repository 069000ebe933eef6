r"""Dual-paraboloid environment map with a mip chain (Bjorke 2004; Heidrich & Seidel 1998).

Mapping (world frame, Z up): the upper paraboloid holds :math:`z \ge 0`, the
lower one :math:`z < 0`. A direction :math:`d` maps to

.. math:: (s, t) = \left(\frac{d_x}{1 + |d_z|}, \frac{d_y}{1 + |d_z|}\right) \in [-1, 1]^2

and texel (i, j) of an R x R level has its centre at
:math:`s = 2(j + 1/2)/R - 1`, :math:`t = 2(i + 1/2)/R - 1` (row i along +t).
The inverse is :math:`d = (2s, 2t, \pm(1 - s^2 - t^2))/(1 + s^2 + t^2)`; it is
used for every texel, also outside the unit disk, where it continues past the
horizon into the other hemisphere: the corners form a seamless overlap border
that keeps bilinear and mip lookups correct at the rim.

Solid angle: :math:`d\omega = 4\,ds\,dt/(1+s^2+t^2)^2 = (1+|d_z|)^2\,ds\,dt`, so
a texel of level 0 seen from direction d covers
:math:`\Omega_p(d) = (2/R)^2 (1+|d_z|)^2`.

Level 0 is built by averaging ``supersample**2`` lookups of
:math:`L(\omega)` per texel, weighted by the Jacobian; coarser levels average
2x2 children weighted by their exact solid angles
(:func:`texel_solid_angles`), so every level holds the mean radiance over its
texels' solid angles and :math:`\sum_t \Omega_t L_t` is the same on every level.
The whole chain is built in drjit without a round trip through numpy: one
kernel per level, both hemispheres together (level 0: one lane per texel with
its sub-sample lookups unrolled; coarser levels: gathers of the 2x2 children),
each writing its level straight into the packed layout (RGBA quadruples, so that a
bilinear tap is one 16-byte gather).

References
----------
- Heidrich, W., Seidel, H.-P. (1998). View-independent environment maps.
  Graphics Hardware 1998.
- Bjorke, K. (2004). Image-based lighting. GPU Gems, ch. 19.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import envmap as _envmap
from ._dr import Array3f, Float, UInt32, dr, from_numpy
from .settings import MIP_FILTERS, DPSettings

#: Resolution of each paraboloid (texels per side) of the finest level: the ``dp.resolution`` default.
DP_RESOLUTION = DPSettings.resolution
#: Lookups of L per texel side when building level 0: the ``dp.supersample`` default (one definition, in
#: :mod:`realtime_model.settings`, with why it is what it is).
DP_SUPERSAMPLE = DPSettings.supersample


@dataclass(frozen=True)
class DualParaboloid:
    """Both paraboloids with all their mip levels, packed for gathers.

    Attributes
    ----------
    rgba
        One flat Float array of RGBA quadruples (A = 0, :func:`realtime_model.envmap.pack_rgba`'s
        layout): hemisphere-major (upper, lower), then level, then row-major texels.
    resolution
        Side of level 0.
    levels
        Number of mip levels (level k has side ``resolution >> k``).
    offsets
        ``UInt32`` offset of each level within one hemisphere.
    hemi_size
        Texels per hemisphere (all levels).
    sides
        Side of each level where it is not ``resolution >> k`` (a prefiltered chain's,
        :mod:`realtime_model.prefiltered`), else None.
    """

    rgba: object
    resolution: int
    levels: int
    offsets: object
    hemi_size: int
    sides: tuple | None = None

    @property
    def level_sides(self) -> tuple:
        """The side of every level."""
        return self.sides if self.sides is not None else tuple(self.resolution >> k for k in range(self.levels))

    @property
    def channels(self) -> tuple:
        """The three channels (R, G, B) as flat float32 numpy arrays in the packed order, for inspection."""
        flat = np.asarray(self.rgba).reshape(-1, 4)
        return tuple(np.ascontiguousarray(flat[:, c]) for c in range(3))

    @property
    def level_arrays(self) -> tuple:
        """numpy ``(2, R_k, R_k, 3)`` float32 per level (upper, lower), for inspection and tests."""
        flat = np.asarray(self.rgba).reshape(-1, 4)[:, :3]
        off = np.asarray(self.offsets)
        out = []
        for k, r in enumerate(self.level_sides):
            out.append(np.stack([flat[h * self.hemi_size + off[k]: h * self.hemi_size + off[k] + r * r].reshape(r, r, 3)
                                 for h in (0, 1)]))
        return tuple(out)


def from_levels(level_arrays) -> DualParaboloid:
    """A chain given level by level, ``[(2, R_k, R_k, 3)]`` (upper, lower; as :attr:`DualParaboloid.level_arrays`
    gives it), packed for gathers: e.g. an engine's own levels. Level k must be ``R_0 >> k`` texels square."""
    R = int(np.shape(level_arrays[0])[1])
    sizes = [(R >> k) ** 2 for k in range(len(level_arrays))]
    for k, a in enumerate(level_arrays):
        if np.shape(a) != (2, R >> k, R >> k, 3):
            raise ValueError(f"level {k} is {np.shape(a)}; a chain of {R}^2 needs (2, {R >> k}, {R >> k}, 3)")
    hemi = int(sum(sizes))
    flat = np.zeros((2, hemi, 4), np.float32)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.uint32)
    for k, a in enumerate(level_arrays):
        flat[:, offsets[k]: offsets[k] + sizes[k], :3] = np.asarray(a, np.float32).reshape(2, -1, 3)
    return DualParaboloid(from_numpy(flat.ravel()), R, len(level_arrays), from_numpy(offsets, UInt32), hemi)


def texel_centers(res: int, sub: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(s, t) of the ``sub x sub`` sub-sample points of every texel, shape (res*sub, res*sub)."""
    c = (np.arange(res * sub) + 0.5) / (res * sub) * 2.0 - 1.0
    s, t = np.meshgrid(c, c)
    return s, t


def st_to_direction(s, t, upper: bool):
    r""":math:`d = (2s, 2t, \pm(1-s^2-t^2))/(1+s^2+t^2)` (numpy, float64)."""
    r2 = s * s + t * t
    z = (1.0 - r2) / (1.0 + r2)
    return np.stack([2 * s / (1 + r2), 2 * t / (1 + r2), z if upper else -z], axis=-1)


def texel_solid_angles(res: int) -> np.ndarray:
    r"""Exact solid angle of every texel of an R x R paraboloid level, ``(R, R)`` float64.

    With :math:`F(s,t) = 2\left[\frac{s}{\sqrt{1+s^2}}\arctan\frac{t}{\sqrt{1+s^2}}
    + \frac{t}{\sqrt{1+t^2}}\arctan\frac{s}{\sqrt{1+t^2}}\right]`, whose mixed
    derivative is the Jacobian :math:`4/(1+s^2+t^2)^2`, a texel
    :math:`[s_0,s_1]\times[t_0,t_1]` covers
    :math:`F(s_1,t_1) - F(s_0,t_1) - F(s_1,t_0) + F(s_0,t_0)`.
    """
    e = np.linspace(-1.0, 1.0, res + 1)
    s, t = np.meshgrid(e, e)

    def F(s, t):
        a, b = np.sqrt(1 + s * s), np.sqrt(1 + t * t)
        return 2.0 * (s / a * np.arctan(t / a) + t / b * np.arctan(s / b))
    f = F(s, t)
    return f[1:, 1:] - f[1:, :-1] - f[:-1, 1:] + f[:-1, :-1]


def build(env: _envmap.Equirect, resolution: int = DP_RESOLUTION, levels: int | None = None,
          supersample: int = DP_SUPERSAMPLE, border: bool = True, mip_filter: str = "solid_angle") -> DualParaboloid:
    """Build both paraboloids from the shared lookup, and their mip chain.

    ``border``: texels outside the unit disk hold the directions beyond the
    horizon (True, seamless) or repeat the rim, the horizon direction at the
    same azimuth (False, as a map that stores only the disk).
    ``mip_filter``: ``solid_angle`` (each parent is the solid-angle-weighted
    mean of its 2x2 children) or ``box`` (their plain mean, as a GPU's
    automatic mip generation does).
    """
    if mip_filter not in MIP_FILTERS:
        raise ValueError(f"mip_filter must be one of {', '.join(MIP_FILTERS)}, got {mip_filter!r}")
    if resolution < 1 or resolution & (resolution - 1):
        raise ValueError(f"dual-paraboloid resolution must be a power of two, got {resolution}")
    max_levels = int(np.log2(resolution)) + 1
    levels = max_levels if levels is None else int(levels)
    if not 1 <= levels <= max_levels:
        raise ValueError(f"mip levels must be in 1..{max_levels} for resolution {resolution}, got {levels}")
    level0, chans = build_level0(env, resolution, supersample, border, levels)
    return build_mips(level0, chans, resolution, levels, mip_filter)


def subsample(tex, sub_k: tuple, resolution: int, supersample: int, border: bool):
    r"""Direction and Jacobian weight of sub-sample ``sub_k = (ki, kj)`` of level-0 texel(s) ``tex`` (UInt32,
    upper hemisphere then lower, row-major): ``(d, J)``, ``d`` a unit world direction and
    :math:`J = 4/(1+s^2+t^2)^2`. The one definition :func:`build_level0` and the resampling operator
    (:mod:`realtime_model.dp_resampling`) share (see :func:`build` for ``border``)."""
    R, sub = int(resolution), int(supersample)
    n0 = R * R
    lower = tex >= n0
    loc = dr.select(lower, tex - n0, tex)
    i, j = loc // R, loc % R
    ki, kj = sub_k
    s = (Float(j * sub + kj) + 0.5) * (2.0 / (R * sub)) - 1.0
    t = (Float(i * sub + ki) + 0.5) * (2.0 / (R * sub)) - 1.0
    if not border:
        r = dr.sqrt(s * s + t * t)
        kk = dr.select(r > 1.0, 1.0 / dr.maximum(r, 1e-12), 1.0)
        s, t = s * kk, t * kk
    r2 = s * s + t * t
    inv = 1.0 / (1.0 + r2)
    z = (1.0 - r2) * inv
    # (2s, 2t, +-(1 - r^2)) / (1 + r^2) is a unit vector: no normalisation needed
    return Array3f(2.0 * s * inv, 2.0 * t * inv, dr.select(lower, -z, z)), 4.0 * inv * inv


def build_level0(env: _envmap.Equirect, resolution: int = DP_RESOLUTION, supersample: int = DP_SUPERSAMPLE,
                 border: bool = True, levels: int | None = None) -> tuple:
    r"""Level 0 of both paraboloids by lookups: ``(level, chans)``, evaluated.

    ``level``: three Float arrays of ``2 R^2`` (upper, then lower hemisphere, row-major);
    ``chans``: the packed RGBA array of a ``levels``-level chain (:class:`DualParaboloid`) with level 0
    already stored, for :func:`build_mips`. One kernel: a lane per texel with its
    ``supersample**2`` lookups unrolled,

    .. math:: L_t = \frac{\sum_k J(s_k, t_k)\,L(d(s_k, t_k))}{\sum_k J(s_k, t_k)}, \qquad
              J = \frac{4}{(1 + s^2 + t^2)^2},

    at the sub-sample centres :math:`(s_k, t_k)` of the texel (:func:`subsample`). This is the
    reference of the precomputed operator (:mod:`realtime_model.dp_resampling`), which the pipeline
    applies instead.
    """
    R, sub = int(resolution), int(supersample)
    tex = dr.arange(UInt32, 2 * R * R)

    def body(k, num, den):  # sub-sample k = (k // sub, k % sub), in the order of a row-major loop
        d, w = subsample(tex, (k // sub, k % sub), R, sub, border)
        L = _envmap.radiance(env, d, unit=True)
        return k + 1, Array3f(*[dr.fma(L[c], w, num[c]) for c in range(3)]), den + w

    # a symbolic loop, not unrolled: a 32^2 reference is one small kernel, not 1024 lookups to compile
    _, num, den = dr.while_loop((dr.zeros(UInt32, 2 * R * R), dr.zeros(Array3f, 2 * R * R), dr.zeros(Float, 2 * R * R)),
                                lambda k, num, den: k < sub * sub, body)
    level = [num[c] / den for c in range(3)]
    return level, pack_level0(level, R, levels)


def pack_level0(level, resolution: int, levels: int | None = None):
    """The packed RGBA array of a ``levels``-level chain with level 0 (three Floats of ``2 R^2``) stored, evaluated."""
    R = int(resolution)
    levels = int(np.log2(R)) + 1 if levels is None else int(levels)
    hemi = sum((R >> k) ** 2 for k in range(levels))
    chans = dr.zeros(Float, 4 * 2 * hemi)  # every texel's RGB is written by the chain's kernels, A stays 0
    dst = _pack_index(R, levels, 0) * 4
    for c in range(3):
        dr.scatter(chans, level[c], dst + c)
    dr.eval(level, chans)
    return chans


def build_mips(level0, chans, resolution: int, levels: int | None = None,
               mip_filter: str = "solid_angle") -> DualParaboloid:
    """The mip chain above ``level0``, stored into ``chans`` (both as from :func:`build_level0`).

    One kernel per level, both hemispheres together: each parent is the weighted mean of its
    2 x 2 children (see :func:`build`), written straight into the packed layout.
    """
    R = int(resolution)
    levels = int(np.log2(R)) + 1 if levels is None else int(levels)
    sizes = [(R >> lvl) ** 2 for lvl in range(levels)]
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.uint32)
    hemi = int(sum(sizes))
    if dr.width(chans) != 4 * 2 * hemi:
        raise ValueError(f"a packed array of {dr.width(chans) // 4} texels does not hold {levels} levels of "
                         f"{R}^2 x 2")
    level = list(level0)
    for lvl in range(1, levels):
        # parent = sum over its 4 children of (normalised weight x child), both hemispheres
        child, weight = _mip_tables(R >> lvl, mip_filter)
        n = 2 * (R >> lvl) ** 2
        q = dr.arange(UInt32, n)
        num = [0.0, 0.0, 0.0]
        for k in range(4):
            ci = dr.gather(UInt32, child, q + k * n)
            wk = dr.gather(Float, weight, q + k * n)
            num = [dr.fma(dr.gather(Float, level[c], ci), wk, num[c]) for c in range(3)]
        level = num
        dst = _pack_index(R, levels, lvl) * 4
        for c in range(3):  # into the packed layout, in the kernel that computes the level
            dr.scatter(chans, level[c], dst + c)
        dr.eval(level, chans)
    return DualParaboloid(chans, R, levels, from_numpy(offsets, UInt32), hemi)


_MIP_TABLES: dict = {}


def _mip_tables(res: int, mip_filter: str):
    """Children and normalised weights of every parent of a res x res level, both hemispheres.

    Two flat arrays, child-major (``k * n + parent``, n = 2 res^2): the index of child k in the
    level below (hemisphere-major, row-major) and its weight -- its exact solid angle
    (:func:`texel_solid_angles`) or 1 (``box``) -- divided by the sum over the four children.
    """
    key = ("mip", res, mip_filter)
    if key not in _MIP_TABLES:
        if len(_MIP_TABLES) > 64:
            _MIP_TABLES.clear()
        c = 2 * res
        w = texel_solid_angles(c) if mip_filter == "solid_angle" else np.ones((c, c))
        pi, pj = np.meshgrid(np.arange(res), np.arange(res), indexing="ij")
        idx, wk = [], []
        for a in (0, 1):
            for b in (0, 1):
                ci = ((2 * pi + a) * c + 2 * pj + b).ravel()
                idx.append(np.concatenate([ci, ci + c * c]))
                wk.append(np.tile(w[2 * pi + a, 2 * pj + b].ravel(), 2))
        wk = np.array(wk)
        wk /= wk.sum(axis=0, keepdims=True)
        _MIP_TABLES[key] = (from_numpy(np.concatenate(idx), UInt32), from_numpy(wk))
    return _MIP_TABLES[key]


def _pack_index(R: int, levels: int, lvl: int):
    """Where each texel of level ``lvl`` (both hemispheres, as computed) goes in the packed layout."""
    key = ("pack", R, levels, lvl)
    if key not in _MIP_TABLES:
        if len(_MIP_TABLES) > 64:
            _MIP_TABLES.clear()
        sizes = [(R >> k) ** 2 for k in range(levels)]
        hemi, off, n = sum(sizes), sum(sizes[:lvl]), sizes[lvl]
        q = np.arange(2 * n)
        _MIP_TABLES[key] = from_numpy(np.where(q >= n, q - n + hemi, q) + off, UInt32)
    return _MIP_TABLES[key]


def direction_to_st(d):
    """(s, t, upper) of unit direction(s) ``d`` (drjit)."""
    upper = d.z >= 0
    k = 1.0 / (1.0 + dr.abs(d.z))
    return d.x * k, d.y * k, upper


def texel_solid_angle(dp: DualParaboloid, d):
    r""":math:`\Omega_p(d) = (2/R)^2(1+|d_z|)^2` of a level-0 texel at direction ``d``."""
    k = 1.0 + dr.abs(d.z)
    return (2.0 / dp.resolution) ** 2 * k * k


def _bilinear(dp: DualParaboloid, s, t, upper, level):
    level = UInt32(level)
    res_i = UInt32(dp.resolution) >> level if dp.sides is None else dr.gather(UInt32, _envmap.uint_table(dp.sides), level)
    res = Float(res_i)
    base = dr.gather(UInt32, dp.offsets, level) + dr.select(upper, 0, dp.hemi_size)
    return _envmap.grid_bilinear(dp.rgba, base, (s + 1.0) * 0.5 * res - 0.5, (t + 1.0) * 0.5 * res - 0.5, res_i)


def lookup(dp: DualParaboloid, d, lod=0.0) -> Array3f:
    """Trilinear lookup of direction(s) ``d`` at (fractional) mip level ``lod``, clamped to the chain."""
    d = dr.normalize(Array3f(d))
    s, t, upper = direction_to_st(d)
    return _envmap.mip_lerp(lambda level: _bilinear(dp, s, t, upper, level), lod, dp.levels)
