r"""The environment radiance function :math:`L(\omega)`: the one lookup both sides share.

Convention (pinned by ``tests/validation/test_envmap_agreement.py`` against
Mitsuba's own ``envmap`` emitter):

- The world is Z-up. An equirectangular image of ``H`` rows and ``W``
  columns holds linear Rec.709 RGB radiance. It is placed as Mitsuba's
  ``envmap`` with ``to_world = rotate_z(rotation_deg) @ rotate([1, 0, 0], 90)``.
- A world direction :math:`\omega` is first rotated by ``-rotation_deg``
  about +Z into the map frame :math:`d`, then

  .. math:: u = \frac{\operatorname{atan2}(d_x, d_y)}{2\pi} \bmod 1, \qquad
            v = \frac{\arccos d_z}{\pi}

  so the image centre (u = 0.5) looks along -Y, u = 0.25 along +X, and the
  top row (v = 0) is exactly the +Z pole.
- The lookup is bilinear. Columns are texel-centred and periodic
  (:math:`x = uW - 1/2`); rows are align-corners (:math:`y = v(H-1)`): row 0
  lies on the +Z pole, row H-1 on the -Z pole.

References
----------
- Mitsuba 3.9 ``src/emitters/envmap.cpp`` (Jakob et al. 2022), ``eval()``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._dr import Array3f, Array4f, Float, UInt32, dr, from_numpy


@dataclass(frozen=True)
class Equirect:
    """An equirectangular radiance map ready for lookups.

    Attributes
    ----------
    channels
        Three flat float32 arrays (R, G, B), row-major, ``height*width`` each.
    rgba
        The same texels RGBA-packed for lookups (:func:`pack_rgba`), made with the map (not lazily: a
        first lookup may be inside a symbolic loop, where nothing can be evaluated).
    width, height
        Size in texels.
    rotation_deg
        Rotation of the map about world +Z, in degrees.
    """

    channels: tuple
    width: int
    height: int
    rotation_deg: float = 0.0
    rgba: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "rgba", pack_rgba(self.channels))

    @staticmethod
    def from_array(rgb: np.ndarray, rotation_deg: float = 0.0) -> "Equirect":
        """Build from an ``(H, W, 3)`` array of linear RGB radiance."""
        rgb = np.asarray(rgb, dtype=np.float32)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 2 or rgb.shape[1] < 2:
            raise ValueError(f"environment map must be (H>=2, W>=2, 3), got {rgb.shape}")
        chans = tuple(from_numpy(rgb[:, :, c]) for c in range(3))
        return Equirect(chans, int(rgb.shape[1]), int(rgb.shape[0]), float(rotation_deg))


def pack_rgba(channels):
    """Three flat channels as one flat Float of RGBA quadruples (A = 0), evaluated.

    A bilinear tap then reads one aligned 16-byte packet (``dr.gather(Array4f, ...)``) instead of three
    scattered floats: the forward pass at 32 samples runs in about half the time on the CPU, with the
    same values to the bit (``tests/realtime_model/test_envmap.py``)."""
    n = dr.width(channels[0])
    out = dr.zeros(Float, 4 * n)
    idx = dr.arange(UInt32, n) * 4
    for c in range(3):
        dr.scatter(out, Float(channels[c]), idx + c)
    dr.eval(out)
    return out


def world_to_map(d, rotation_deg: float):
    """Rotate world direction(s) by ``-rotation_deg`` about +Z into the map frame."""
    if rotation_deg == 0.0:
        return d
    c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
    return type(d)(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)


def map_to_world(d, rotation_deg: float):
    """Inverse of :func:`world_to_map`."""
    return world_to_map(d, -rotation_deg)


def direction_to_uv(d):
    r"""Map-frame unit direction to equirect (u, v) in [0,1)x[0,1] (see module docstring)."""
    u = dr.atan2(d.x, d.y) * (0.5 / math.pi)
    u = u - dr.floor(u)
    v = dr.safe_acos(d.z) * (1.0 / math.pi)
    return u, v


def uv_to_direction(u, v):
    r"""Inverse of :func:`direction_to_uv`: :math:`\phi = 2\pi u`, :math:`\theta = \pi v`."""
    phi = u * (2.0 * math.pi)
    theta = v * math.pi
    st, ct = dr.sincos(theta)
    sp, cp = dr.sincos(phi)
    return Array3f(st * sp, st * cp, ct)


def radiance(env: Equirect, d, unit: bool = False) -> Array3f:
    r""":math:`L(\omega)` for world direction(s) ``d`` (normalised here unless ``unit`` says they are)."""
    d = Array3f(d) if unit else Array3f(dr.normalize(Array3f(d)))
    return bilinear_gather(env.rgba, *texel_coords(env.width, env.height, env.rotation_deg, d))


def texel_coords(width: int, height: int, rotation_deg: float, d):
    """The bilinear lookup of unit world direction(s) ``d`` on a ``width x height`` map (module docstring's
    convention): the texels ``i00, i01`` (row y0, columns x0, x1), ``i10, i11`` (row y1) and the weights
    ``fx, fy``. The one definition of where a lookup reads, for :func:`radiance` and :func:`bilinear_taps`."""
    d = world_to_map(d, rotation_deg)
    u, v = direction_to_uv(d)
    W, H = int(width), int(height)
    x = u * W - 0.5
    y = v * (H - 1)
    x0f = dr.floor(x)
    y0f = dr.minimum(dr.floor(y), H - 2)
    fx, fy = x - x0f, y - y0f
    xi = dr.int32_array_t(Float)(x0f)
    x0 = UInt32(dr.select(xi < 0, xi + W, xi))
    x1 = dr.select(x0 + 1 >= W, x0 + 1 - W, x0 + 1)
    y0 = UInt32(dr.maximum(y0f, 0.0))
    i00, i01 = y0 * W + x0, y0 * W + x1
    return i00, i01, i00 + W, i01 + W, fx, fy


def bilinear_taps(width: int, height: int, rotation_deg: float, d) -> tuple:
    r"""The four ``(texel index, weight)`` taps of the lookup of unit direction(s) ``d`` (:func:`texel_coords`):
    :math:`L = \sum_k w_k L_{i_k}` with weights :math:`(1-f_x)(1-f_y), f_x(1-f_y), (1-f_x)f_y, f_x f_y`."""
    i00, i01, i10, i11, fx, fy = texel_coords(width, height, rotation_deg, d)
    return ((i00, (1.0 - fx) * (1.0 - fy)), (i01, fx * (1.0 - fy)), (i10, (1.0 - fx) * fy), (i11, fx * fy))


def bilinear_gather(rgba, i00, i01, i10, i11, fx, fy) -> Array3f:
    """Bilinear blend of the texels ``i00, i01`` (row y0, columns x0, x1) and ``i10, i11`` (row y1) of an
    RGBA-packed map (:func:`pack_rgba`), with weights ``fx`` along x and ``fy`` along y (the one texel
    filter of the model's maps); :func:`bilinear_gather_channels` is the same on three flat channels."""
    def tap(i):
        return dr.gather(Array4f, rgba, i)
    q = dr.lerp(dr.lerp(tap(i00), tap(i01), fx), dr.lerp(tap(i10), tap(i11), fx), fy)
    return Array3f(q.x, q.y, q.z)


def grid_bilinear(rgba, base, x, y, side) -> Array3f:
    """Bilinear lookup at continuous texel coordinates ``(x, y)`` (texel centres at integers) of the ``side x side``
    row-major grid that starts at texel ``base`` of an RGBA-packed array, clamped to its edge texels (UInt32
    ``base`` and ``side``, per lane: the dual paraboloid's and the cube's levels)."""
    hi = Float(side) - 1.0
    x, y = dr.clip(x, 0.0, hi), dr.clip(y, 0.0, hi)
    x0f, y0f = dr.floor(x), dr.floor(y)
    x0, y0 = UInt32(x0f), UInt32(y0f)
    x1, y1 = dr.minimum(x0 + 1, side - 1), dr.minimum(y0 + 1, side - 1)
    return bilinear_gather(rgba, base + y0 * side + x0, base + y0 * side + x1, base + y1 * side + x0,
                           base + y1 * side + x1, x - x0f, y - y0f)


_TABLES: dict = {}


def uint_table(values: tuple):
    """``values`` (a tuple of ints) as a UInt32 array, made once (the levels' sides a lookup gathers)."""
    if values not in _TABLES:
        if len(_TABLES) > 64:
            _TABLES.clear()
        _TABLES[values] = from_numpy(np.array(values, np.uint32), UInt32)
    return _TABLES[values]


def mip_lerp(tap, lod, levels: int):
    """Trilinear filtering across a mip chain: ``tap(level)`` (a bilinear lookup at a whole level, Float) at the two
    levels around ``lod``, clamped to ``[0, levels - 1]``, blended linearly (the one lod filter of the model's chains)."""
    lod = dr.clip(Float(lod), 0.0, levels - 1.0)
    l0 = dr.floor(lod)
    f = lod - l0
    l1 = dr.minimum(l0 + 1.0, levels - 1.0)
    return dr.lerp(tap(l0), tap(l1), f)


def bilinear_gather_channels(channels, i00, i01, i10, i11, fx, fy) -> Array3f:
    """:func:`bilinear_gather` on three flat channels, one scalar gather per channel and tap: the reference
    the packed lookup is tested against."""
    out = []
    for ch in channels:
        a = dr.lerp(dr.gather(Float, ch, i00), dr.gather(Float, ch, i01), fx)
        b = dr.lerp(dr.gather(Float, ch, i10), dr.gather(Float, ch, i11), fx)
        out.append(dr.lerp(a, b, fy))
    return Array3f(*out)


_GRIDS: dict = {}


def texel_directions_and_weights(width: int, height: int, rotation_deg: float = 0.0):
    """See :func:`_texel_directions_and_weights`; evaluated once per size and rotation (the last four kept)."""
    key = (int(width), int(height), float(rotation_deg))
    if key not in _GRIDS:
        if len(_GRIDS) >= 4:
            _GRIDS.pop(next(iter(_GRIDS)))
        d, w = _texel_directions_and_weights(*key)
        dr.eval(d, w)
        _GRIDS[key] = (d, w)
    return _GRIDS[key]


def _texel_directions_and_weights(width: int, height: int, rotation_deg: float = 0.0):
    r"""Quadrature nodes of the lookup grid: one per texel, at the texel's data point.

    Node (i, j) sits where :func:`radiance` returns texel (i, j) exactly:
    :math:`u_j = (j + 1/2)/W`, :math:`\theta_i = \pi\,i/(H-1)`. Its weight is the
    solid angle of the band :math:`[\theta_{i-1/2}, \theta_{i+1/2}]` (clamped to
    [0, pi] at the poles) divided by W, so the weights sum to exactly
    :math:`4\pi`.

    Returns
    -------
    (Array3f, Float)
        World directions and solid-angle weights, row-major like the image.
    """
    H, W = height, width
    th_edges = np.clip((np.arange(H + 1) - 0.5) * math.pi / (H - 1), 0.0, math.pi)
    band = (np.cos(th_edges[:-1]) - np.cos(th_edges[1:])) * (2.0 * math.pi / W)
    jj, ii = np.meshgrid(np.arange(W), np.arange(H))
    u = from_numpy((jj + 0.5) / W)
    v = from_numpy(ii / (H - 1))
    w = from_numpy(np.repeat(band, W))
    d = map_to_world(uv_to_direction(u, v), rotation_deg)
    return d, w


def downsample(env: Equirect, factor: int) -> Equirect:
    r"""The map resampled to ``W // factor`` columns and ``(H - 1) // factor + 1`` rows.

    The result keeps the lookup's conventions (texel-centred columns,
    align-corner rows). Each new texel is the solid-angle-weighted mean of
    ``factor x factor`` lookups of :func:`radiance` spread over its footprint
    (:math:`\Delta u = 1/W'`, :math:`\Delta\theta = \pi/(H'-1)`, clamped at the poles).
    """
    k = int(factor)
    if k == 1:
        return env
    W2, H2 = max(env.width // k, 2), max((env.height - 1) // k + 1, 2)
    sub = (np.arange(k) + 0.5) / k - 0.5
    u = ((np.arange(W2)[:, None] + 0.5 + sub[None, :]) / W2).ravel()
    dth = math.pi / (H2 - 1)
    th = np.clip(np.arange(H2)[:, None] * dth + sub[None, :] * dth, 0.0, math.pi).ravel()
    TH, U = np.meshgrid(th, u, indexing="ij")
    d = uv_to_direction(from_numpy(U), from_numpy(TH / math.pi))
    L = radiance(Equirect(env.channels, env.width, env.height, 0.0), d)
    L = np.stack([np.asarray(L[c], np.float64) for c in range(3)], -1).reshape(H2, k, W2, k, 3)
    w = np.maximum(np.sin(th), 1e-12).reshape(H2, k)[:, :, None, None, None]
    rgb = (L * w).sum(axis=(1, 3)) / (w.sum(axis=1)[:, 0] * k)
    return Equirect.from_array(rgb.astype(np.float32), env.rotation_deg)


def _overlaps(e_in: np.ndarray, e_out: np.ndarray):
    """Sparse overlap of two partitions of one interval, given by their increasing edges.

    Returns ``(idx, w)``, both ``(n_out, span)``: output cell ``i`` covers input cells
    ``idx[i]`` by the lengths ``w[i]`` (zero where a slot is unused).
    """
    first = np.clip(np.searchsorted(e_in, e_out[:-1], side="right") - 1, 0, len(e_in) - 2)
    last = np.clip(np.searchsorted(e_in, e_out[1:], side="left") - 1, 0, len(e_in) - 2)
    span = int((last - first).max()) + 1
    idx = np.minimum(first[:, None] + np.arange(span)[None, :], len(e_in) - 2)
    lo = np.maximum(e_in[idx], e_out[:-1, None])
    hi = np.minimum(e_in[idx + 1], e_out[1:, None])
    w = np.where(first[:, None] + np.arange(span)[None, :] <= last[:, None], np.maximum(hi - lo, 0.0), 0.0)
    return idx, w


def downsample_box(env: Equirect, factor: int) -> Equirect:
    r"""Solid-angle box filter of the texel grid to ``W // factor`` x ``(H - 1) // factor + 1``.

    Each texel is taken as constant over its cell: columns
    :math:`[j, j+1)/W` in u, rows the band :math:`[	heta_{i-1/2}, 	heta_{i+1/2}]`
    of :func:`texel_directions_and_weights` (half bands at the poles). A new
    texel is the mean of the old ones weighted by the solid angle of the
    overlap of their cells,

    .. math:: L'_{i'j'} = rac{\sum_{ij} \Omega(c'_{i'j'} \cap c_{ij})\,L_{ij}}
                               {\Omega(c'_{i'j'})},

    which is separable (:math:`\Omega` = overlap in :math:`\cos	heta` times
    overlap in u) and so costs O(HW). Both grids tile the sphere, so the
    quadrature :math:`\sum \Omega L` -- and with it the SH coefficient
    :math:`L_{00}` -- is preserved exactly (up to rounding). This is the cheap
    pre-SH downsampler; :func:`downsample` (lookups of the bilinear map) is its
    slow reference.
    """
    k = int(factor)
    if k == 1:
        return env
    W, H = env.width, env.height
    W2, H2 = max(W // k, 2), max((H - 1) // k + 1, 2)

    def row_edges(n):  # band edges in -cos(theta): overlaps are solid angles / (2 pi)
        return -np.cos(np.clip((np.arange(n + 1) - 0.5) * math.pi / (n - 1), 0.0, math.pi))
    ri, rw = _overlaps(row_edges(H), row_edges(H2))
    out = []
    for ch in env.channels:  # channel-first: every reduction runs along contiguous memory
        L = np.asarray(ch, np.float32).reshape(H, W)
        if W % W2 == 0:
            s = W // W2
            acc = L[:, 0::s].astype(np.float64)
            for i in range(1, s):
                acc += L[:, i::s]
            L = acc * (1.0 / s)
        else:
            ci, cw = _overlaps(np.arange(W + 1) / W, np.arange(W2 + 1) / W2)
            L = np.einsum("hjs,js->hj", L[:, ci], cw / cw.sum(axis=1)[:, None])
        L = np.einsum("isw,is->iw", L[ri], rw / rw.sum(axis=1)[:, None])
        out.append(L)
    return Equirect.from_array(np.stack(out, -1).astype(np.float32), env.rotation_deg)
