r"""Prefiltered split sum: the first sum computed once per frame into a roughness chain, one lookup per pixel.

The technique of the engines (Karis 2013; Filament's ``cmgen`` and libibl ``CubemapIBL::roughnessFilter``;
the glTF Sample Viewer), beside the seed's filtered importance sampling at run time
(:func:`realtime_model.split_sum.prefiltered_radiance` per pixel). With :math:`L` levels, level k holds the
first sum for roughness :math:`r_k`,

.. math:: \tilde L_k(d) = \frac{\sum_j L(l_j)\,(d\cdot l_j)^+}{\sum_j (d\cdot l_j)^+},
          \qquad n = v = d,\ h_j \sim D_{\alpha(r_k)}(h)\,(n\cdot h),

at the direction d of every texel of its storage, with Filament's filtered importance sampling of
the source mip chain (Colbert & Krivanek 2007; the model's dual paraboloid, each sample read at the
lod of its pdf): :func:`realtime_model.split_sum.prefiltered_radiance` with the prefilter's sample
count. At run time the shader reads :math:`\tilde L` at :math:`R` and the fractional level of its
roughness, :math:`\mathrm{lod} = g(r)\,(L - 1)`, trilinearly:

============  =========================  ====================================================
mapping       :math:`g(r)`               used by
============  =========================  ====================================================
``linear``    :math:`r`                  glTF Sample Viewer (``u_MipCount`` x roughness), UE4's
                                         prefiltered cube
``sqrt``      :math:`\sqrt r`            Filament before 1.9 (lod = sqrt(roughness) maxLod)
``quadratic`` :math:`r\,(2 - r)`         Filament (``perceptualRoughnessToLod``, a fit of
                                         :math:`\log_2 r` + 4 for a 256 cube with 5 levels)
============  =========================  ====================================================

and level k is prefiltered for :math:`r_k = g^{-1}(k/(L - 1))` (:func:`level_roughness`), so that a lookup
at a level's own roughness reads that level alone.

Storage (``specular.storage``): ``dp``, the dual paraboloid's layout (:mod:`.dual_paraboloid`), level k
of side ``max(dp.resolution >> k, specular.prefilter_min_size)`` per hemisphere (:func:`level_sides`: the
engines' chains halve down to a smallest mip, 16 texels in the glTF extension's example and in
Filament's default chain of 5 levels from 256; a larger minimum keeps many levels sharp, the technique's accurate end); or ``cube``, a cube map
(:mod:`.cubemap`) of half those sides (equal texel solid angle at the poles of the paraboloids and at
the face centres: 6 (R/2)^2 = 1.5 R^2 texels against the paraboloids' 2 R^2, of which their disks are
1.57 R^2). Level 0 (roughness 0) is the mirror: the source read at the texel's direction (its own
texels for a dual paraboloid of its side).

References
----------
- Karis, B. (2013). Real shading in Unreal Engine 4. SIGGRAPH course notes, listing ``PrefilterEnvMap``.
- Filament, ``libs/ibl/src/CubemapIBL.cpp`` (``roughnessFilter``) and
  ``shaders/src/light_indirect.fs`` (``perceptualRoughnessToLod``); Google, 2018-2024.
- Colbert, M., Krivanek, J. (2007). GPU-based importance sampling. GPU Gems 3, ch. 20.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import cubemap as _cube
from . import dual_paraboloid as _dp
from . import split_sum as _ss
from ._dr import Array3f, Float, UInt32, dr, from_numpy, vec3_from_numpy
from .settings import LOD_MAPPINGS, MAX_LANES, MAX_PREFILTER_LEVELS, STORAGES, DPSettings, SpecularSettings

_S = SpecularSettings  # the defaults below are the settings' (one definition)


def roughness_to_lod(roughness, levels: int, mapping: str):
    r"""Fractional level :math:`g(r)\,(L - 1)` of perceptual ``roughness`` (numpy or drjit) on ``levels`` levels."""
    r = dr.clip(roughness, 0.0, 1.0) if dr.is_array_v(roughness) else np.clip(roughness, 0.0, 1.0)
    sqrt = dr.sqrt if dr.is_array_v(roughness) else np.sqrt
    if mapping == "linear":
        g = r
    elif mapping == "sqrt":
        g = sqrt(r)
    elif mapping == "quadratic":
        g = r * (2.0 - r)
    else:
        raise ValueError(f"lod mapping must be one of {', '.join(LOD_MAPPINGS)}, got {mapping!r}")
    return g * (levels - 1)


def level_roughness(levels: int, mapping: str) -> np.ndarray:
    r"""The roughness each level is prefiltered for, :math:`r_k = g^{-1}(k / (L - 1))` (float64)."""
    x = np.arange(levels) / max(levels - 1, 1)
    if mapping == "linear":
        return x
    if mapping == "sqrt":
        return x * x
    if mapping == "quadratic":
        return 1.0 - np.sqrt(1.0 - x)  # Filament's lodToPerceptualRoughness
    raise ValueError(f"lod mapping must be one of {', '.join(LOD_MAPPINGS)}, got {mapping!r}")


def level_sides(resolution: int, levels: int, min_side: int, storage: str) -> tuple:
    """Side of each level: ``max(resolution >> k, min_side)`` (never above ``resolution``) for ``dp``, half of that
    (at least 1) for ``cube`` (module docstring)."""
    sides = [min(resolution, max(resolution >> k, min_side)) for k in range(levels)]
    return tuple(sides) if storage == "dp" else tuple(max(n // 2, 1) for n in sides)


@dataclass(frozen=True)
class PrefilteredChain:
    """The prefiltered radiance of one frame: its storage (a :class:`~.dual_paraboloid.DualParaboloid`
    or a :class:`~.cubemap.Cube`), and how roughness maps to its levels."""

    storage: str
    texture: object
    lod_mapping: str
    roughness: tuple

    @property
    def levels(self) -> int:
        return len(self.roughness)

    @property
    def texels(self) -> int:
        """Texels stored (both hemispheres or all faces with their borders, every level)."""
        if self.storage == "dp":
            return 2 * self.texture.hemi_size
        return int(_cube.level_offsets(self.texture.sides)[-1])


def dp_texel_directions(sides, border: bool = True) -> tuple:
    """Directions of every texel of dual-paraboloid levels of ``sides`` in the packed order (hemisphere-major,
    then level, then row-major): ``(d, level)``, float64 ``(n, 3)`` and int ``(n,)`` numpy arrays; ``border``
    as in :func:`realtime_model.dual_paraboloid.build`."""
    ds, ls = [], []
    for upper in (True, False):
        for k, r in enumerate(sides):
            s, t = _dp.texel_centers(r)
            if not border:
                rad = np.maximum(np.hypot(s, t), 1.0)
                s, t = s / rad, t / rad
            ds.append(_dp.st_to_direction(s, t, upper).reshape(-1, 3))
            ls.append(np.full(r * r, k))
    return np.concatenate(ds), np.concatenate(ls)


_DIRS: dict = {}


def _texel_directions(storage: str, sides: tuple, border: bool) -> tuple:
    """``(d, level)`` of every texel of the store (:func:`dp_texel_directions` or the cube's), numpy."""
    return dp_texel_directions(sides, border) if storage == "dp" else _cube.texel_directions(sides)


def _directions(storage: str, sides: tuple, border: bool) -> tuple:
    """``(d0, dst0, d, level, dst, n)``: level 0's texel directions and packed indices, then those of the other
    levels with their level (drjit arrays, built once per layout), and the number of texels."""
    key = (storage, sides, border)
    if key not in _DIRS:
        if len(_DIRS) > 16:
            _DIRS.clear()
        d, lvl = _texel_directions(storage, sides, border)
        d = d.astype(np.float32)
        dst = np.arange(len(d), dtype=np.uint32)
        z = lvl == 0
        _DIRS[key] = (vec3_from_numpy(d[z]), from_numpy(dst[z], UInt32), vec3_from_numpy(d[~z]),
                      from_numpy(lvl[~z].astype(np.uint32), UInt32), from_numpy(dst[~z], UInt32), len(d))
    return _DIRS[key]


#: A texel near a direction (:func:`near_texels`): within this many of its level's texel sides (in radians,
#: NEAR_TEXELS / side) of it. A texel of a level of side n spans at most 4/n rad (the paraboloid's rim; a cube
#: face's texel less), and a bilinear lookup reads texels within 1.5 such spans of its point.
NEAR_TEXELS = 12.0


def near_texels(storage: str, sides: tuple, near, border: bool = True) -> np.ndarray:
    """Packed indices of the texels above level 0 within :data:`NEAR_TEXELS` texel sides of one of the
    directions ``near`` ((k, 3)): every texel a lookup at those directions reads, and a margin."""
    return _near(*_texel_directions(storage, sides, border), sides, near)


def _near(d, lvl, sides: tuple, near) -> np.ndarray:
    """:func:`near_texels` of the texels ``(d, lvl)``."""
    u = np.asarray(near, np.float64).reshape(-1, 3)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    cos = (d / np.linalg.norm(d, axis=1, keepdims=True)) @ u.T
    reach = np.cos(np.minimum(NEAR_TEXELS / np.asarray(sides, np.float64)[lvl], np.pi))
    return np.flatnonzero((lvl > 0) & (cos.max(axis=1) >= reach)).astype(np.uint32)


def prefilter(source: _dp.DualParaboloid, storage: str = _S.storage, levels: int = _S.prefilter_levels,
              lod_mapping: str = _S.lod_mapping, n_samples: int = _S.prefilter_samples, lod_bias: float = _S.lod_bias,
              sequence: str = _S.sequence, min_side: int = _S.prefilter_min_size, border: bool = DPSettings.border,
              lod_formula: str = _S.lod_formula, resolution: int | None = None, near=None) -> PrefilteredChain:
    r"""Prefilter the ``source`` mip chain into ``levels`` roughness levels (module docstring).

    The texels of the levels above 0 in as few kernels as drjit's lane limit allows (:data:`MAX_LANES`
    texels x samples each): its direction d, its level's roughness :math:`r_k`, and
    :func:`realtime_model.split_sum.prefiltered_radiance` with ``n_samples`` filtered samples (``lod_bias``,
    ``sequence``, ``lod_formula`` as there); level 0 is the mirror: the source read at d (lod 0), or the
    source's own level-0 texels when the store is a dual paraboloid of the source's side. Level sides from
    :func:`level_sides` with ``min_side`` from ``resolution`` (the source's side unless given); ``border``: the dual paraboloid's (the cube has its own, :mod:`.cubemap`).

    ``near``: directions ((k, 3)) around which alone the levels above 0 are prefiltered (:func:`near_texels`;
    the others stay 0), for checks of lookups at those directions: each texel is computed on its own, so a
    lookup there reads what it reads from the whole chain, to the bit, at a fraction of its cost.
    """
    if storage not in STORAGES:
        raise ValueError(f"storage must be one of {', '.join(STORAGES)}, got {storage!r}")
    if not 1 <= levels <= MAX_PREFILTER_LEVELS:
        raise ValueError(f"{levels} prefiltered levels: 1..{MAX_PREFILTER_LEVELS}")
    R = source.resolution
    sides = level_sides(int(resolution or R), levels, min_side, storage)
    rough = level_roughness(levels, lod_mapping)
    d0, dst0, d, lvl, dst, n = _directions(storage, sides, border)
    if near is not None:
        d_all, lvl_all = _texel_directions(storage, sides, border)
        idx = _near(d_all, lvl_all, sides, near)
        d = vec3_from_numpy(d_all[idx].astype(np.float32))
        lvl, dst = from_numpy(lvl_all[idx].astype(np.uint32), UInt32), from_numpy(idx, UInt32)
    flat = dr.zeros(Float, 4 * n)
    if storage == "dp" and sides[0] == R:  # the source's own texels: copied (a lookup would blend the border's)
        hemi = sum(r * r for r in sides)
        src = dr.select(dst0 < hemi, dst0, dst0 - hemi + source.hemi_size)
        L0 = Array3f(*(dr.gather(Float, source.rgba, src * 4 + c) for c in range(3)))
    else:
        L0 = _dp.lookup(source, d0, 0.0)
    for c in range(3):
        dr.scatter(flat, L0[c], dst0 * 4 + c)
    rough_f = from_numpy(rough.astype(np.float32))
    m = dr.width(lvl) if levels > 1 else 0
    step = max(1, MAX_LANES // int(n_samples))  # texels per kernel: its lanes (texels x samples) stay below drjit's limit
    for a in range(0, m, step):
        if m > step:  # a slice of the texels per kernel; one kernel reads the arrays as they are
            sel = dr.arange(UInt32, a, min(m, a + step))
            d_k, lvl_k, dst_k = dr.gather(Array3f, d, sel), dr.gather(UInt32, lvl, sel), dr.gather(UInt32, dst, sel)
        else:
            d_k, lvl_k, dst_k = d, lvl, dst
        L = _ss.prefiltered_radiance(source, d_k, dr.gather(Float, rough_f, lvl_k), n_samples, lod_bias, sequence,
                                     lod_formula)
        dr.eval(L)  # the samples' loop once: three scatters of an unevaluated L ran it once each
        for c in range(3):
            dr.scatter(flat, L[c], dst_k * 4 + c)
        dr.eval(flat)
    dr.eval(flat)  # level 0's scatter, when no other level follows
    if storage == "dp":
        counts = [r * r for r in sides]
        offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.uint32)
        tex = _dp.DualParaboloid(flat, sides[0], levels, from_numpy(offsets, UInt32), int(sum(counts)), sides)
    else:
        tex = _cube.from_rgba(flat, sides)
    return PrefilteredChain(storage, tex, lod_mapping, tuple(float(x) for x in rough))


def lookup(chain: PrefilteredChain, R, roughness) -> Array3f:
    """The prefiltered radiance around reflection direction(s) ``R`` at perceptual ``roughness``: one
    trilinear lookup at :func:`roughness_to_lod`."""
    lod = roughness_to_lod(Float(roughness), chain.levels, chain.lod_mapping)
    if chain.storage == "dp":
        return _dp.lookup(chain.texture, R, lod)
    return _cube.lookup(chain.texture, R, lod)
