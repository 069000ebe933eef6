r"""Cube maps in OpenGL's layout, with a mip chain and a one-texel border per face.

Faces are +X, -X, +Y, -Y, +Z, -Z (index 0..5) in the world frame (Z up). A direction's face is
that of its major axis; on the face, OpenGL's table gives :math:`(s_c, t_c, m)`:

======  ========  ========  =======
face    s_c       t_c       m
======  ========  ========  =======
+X      -z        -y        \|x\|
-X      +z        -y        \|x\|
+Y      +x        +z        \|y\|
-Y      +x        -z        \|y\|
+Z      +x        -y        \|z\|
-Z      -x        -y        \|z\|
======  ========  ========  =======

and :math:`s = (s_c/m + 1)/2`, :math:`t = (t_c/m + 1)/2` in [0, 1]; texel row i of an N x N face
has its centre at :math:`t = (i + 1/2)/N`, column j at :math:`s = (j + 1/2)/N`
(:func:`face_directions`, the numpy reference; :func:`cube_taps` and :func:`sample_cube` its inverse
and clamp-to-edge bilinear lookup, the texture an engine uploads).

The model's own cube (:class:`Cube`, :func:`texel_directions`, :func:`lookup`) stores each face of
level k, :math:`N_k = N \gg k` texels square, with a border of one texel all round: texel
(i, j), i, j in 0..N_k + 1, holds the direction of face coordinates
:math:`s = (j - 1/2)/N_k`, :math:`t = (i - 1/2)/N_k`, the face's plane continued past its
edge. A bilinear tap therefore never leaves its face, and across an edge it reads values
of the very directions there: the seamless filtering of GPUs (``GL_TEXTURE_CUBE_MAP_SEAMLESS``,
every D3D11 and Vulkan device) without the averaging of the three texels at a corner.

Solid angle of a texel at face coordinates (u, v) in [-1, 1]^2 (u = 2s - 1):
:math:`d\omega = du\,dv/(1 + u^2 + v^2)^{3/2}`, so a level-0 texel at direction d covers
:math:`\Omega_p(d) = (2/N)^2 / (1 + u^2 + v^2)^{3/2} = (2/N)^2\,m^3` for a unit d.

References
----------
- Segal, M., Akeley, K. The OpenGL Graphics System, 4.6 core, section 8.13 "Cube Map Texture Selection",
  table 8.19; section 8.14.1 on seamless cube map filtering.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import envmap as _envmap
from ._dr import Array3f, Float, UInt32, dr, from_numpy

#: Face names in the order of their index.
FACES = ("px", "nx", "py", "ny", "pz", "nz")


def _face_vectors(face: int, sc, tc):
    """The (unnormalised) direction of face coordinates (s_c, t_c) in [-1, 1] on ``face`` (numpy)."""
    one = np.ones_like(sc)
    return [np.stack([one, -tc, -sc], -1), np.stack([-one, -tc, sc], -1), np.stack([sc, one, tc], -1),
            np.stack([sc, -one, -tc], -1), np.stack([sc, -tc, one], -1), np.stack([-sc, -tc, -one], -1)][face]


def face_directions(face: int, size: int, border: int = 0) -> np.ndarray:
    """Unit directions ``(size + 2 border, size + 2 border, 3)`` of the texel centres of cube face ``face``
    (0..5, +X..-Z), float64; ``border`` texels past each edge continue the face's plane."""
    c = 2.0 * (np.arange(-border, size + border) + 0.5) / size - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")  # row i <-> t, column j <-> s
    d = _face_vectors(face, sc, tc)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def cube_taps(d: np.ndarray, N: int) -> tuple:
    """The bilinear taps of directions ``(M, 3)`` on an N x N cube: ``face, (i0, j0), (i1, j1), fu, fv``.

    The inverse of :func:`face_directions` by OpenGL's selection rule (module docstring); clamped to the
    face's edge texels, as a texture without seamless filtering does."""
    d = np.asarray(d, dtype=np.float64)
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    face = np.where((ax >= ay) & (ax >= az), np.where(x >= 0, 0, 1),
                    np.where(ay >= az, np.where(y >= 0, 2, 3), np.where(z >= 0, 4, 5)))
    table = {0: (-z, -y, ax), 1: (z, -y, ax), 2: (x, z, ay), 3: (x, -z, ay), 4: (x, -y, az), 5: (-x, -y, az)}
    sc, tc, ma = np.zeros_like(x), np.zeros_like(x), np.ones_like(x)
    for f, (s_f, t_f, m_f) in table.items():
        sel = face == f
        sc[sel], tc[sel], ma[sel] = s_f[sel], t_f[sel], m_f[sel]
    u = np.clip((sc / ma + 1.0) * 0.5 * N - 0.5, 0.0, N - 1.0)
    v = np.clip((tc / ma + 1.0) * 0.5 * N - 0.5, 0.0, N - 1.0)
    j0, i0 = np.floor(u).astype(int), np.floor(v).astype(int)
    return face, (i0, j0), (np.minimum(i0 + 1, N - 1), np.minimum(j0 + 1, N - 1)), u - j0, v - i0


def sample_cube(faces: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Bilinear lookup of ``faces`` ``(6, N, N, 3)`` at directions ``(M, 3)`` (:func:`cube_taps`)."""
    face, (i0, j0), (i1, j1), fu, fv = cube_taps(d, faces.shape[1])
    fu, fv = fu[:, None], fv[:, None]
    top = faces[face, i0, j0] * (1 - fu) + faces[face, i0, j1] * fu
    bottom = faces[face, i1, j0] * (1 - fu) + faces[face, i1, j1] * fu
    return top * (1 - fv) + bottom * fv


@dataclass(frozen=True)
class Cube:
    """A bordered cube mip chain (module docstring), packed for gathers.

    Attributes
    ----------
    rgba
        One flat Float array of RGBA quadruples (A = 0): level-major, then face, then the
        ``(N_k + 2)^2`` texels of the bordered face, row-major.
    sides
        Side N_k of a face of each level (without its border): ``size >> k`` for a mip chain.
    offsets
        ``UInt32`` offset of each level's first texel.
    """

    rgba: object
    sides: tuple
    offsets: object

    @property
    def size(self) -> int:
        """Side of a face of level 0."""
        return self.sides[0]

    @property
    def levels(self) -> int:
        return len(self.sides)

    @property
    def level_arrays(self) -> tuple:
        """numpy ``(6, N_k + 2, N_k + 2, 3)`` float32 per level (with the border), for inspection and tests."""
        flat = np.asarray(self.rgba).reshape(-1, 4)[:, :3]
        off = np.asarray(self.offsets)
        out = []
        for k, side in enumerate(self.sides):
            n = side + 2
            out.append(flat[off[k]: off[k] + 6 * n * n].reshape(6, n, n, 3))
        return tuple(out)


def level_offsets(sides) -> np.ndarray:
    """Offset of each level's first texel in the packed layout (texels, not floats), and the total last."""
    return np.concatenate([[0], np.cumsum([6 * (n + 2) ** 2 for n in sides])]).astype(np.int64)


def texel_directions(sides) -> tuple:
    """Directions of every stored texel of levels of ``sides`` in the packed order (the bordered faces'
    centres): ``(d, level)``, float64 ``(n, 3)`` unit vectors and the int level of each texel (numpy)."""
    dirs, lvl = [], []
    for k, n in enumerate(sides):
        d = np.concatenate([face_directions(f, n, border=1).reshape(-1, 3) for f in range(6)])
        dirs.append(d)
        lvl.append(np.full(len(d), k))
    return np.concatenate(dirs), np.concatenate(lvl)


def from_rgba(rgba, sides) -> Cube:
    """The :class:`Cube` of levels of ``sides`` whose packed RGBA texels (:func:`texel_directions`' order) are ``rgba``."""
    sides = tuple(int(n) for n in sides)
    off = level_offsets(sides)
    if dr.width(rgba) != 4 * int(off[-1]):
        raise ValueError(f"{dr.width(rgba) // 4} texels for a cube of sides {sides}, which has {int(off[-1])}")
    return Cube(rgba, sides, from_numpy(off[:-1].astype(np.uint32), UInt32))


def direction_to_face(d):
    """``(face, u, v)`` of unit direction(s) ``d`` (drjit): the major axis's face and its coordinates in
    [-1, 1] (u = 2s - 1, v = 2t - 1; module docstring's table)."""
    ax, ay, az = dr.abs(d.x), dr.abs(d.y), dr.abs(d.z)
    use_x = (ax >= ay) & (ax >= az)
    use_y = ~use_x & (ay >= az)
    pos = dr.select(use_x, d.x >= 0, dr.select(use_y, d.y >= 0, d.z >= 0))
    axis = dr.select(use_x, UInt32(0), dr.select(use_y, UInt32(1), UInt32(2)))
    face = 2 * axis + dr.select(pos, UInt32(0), UInt32(1))
    m = dr.select(use_x, ax, dr.select(use_y, ay, az))
    sgn = dr.select(pos, 1.0, -1.0)
    # s_c: -z sgn (x faces), x (y faces), x sgn (z faces); t_c: -y (x faces), z sgn (y faces), -y (z faces)
    sc = dr.select(use_x, -d.z * sgn, dr.select(use_y, d.x, d.x * sgn))
    tc = dr.select(use_y, d.z * sgn, -d.y)
    inv = 1.0 / dr.maximum(m, 1e-30)
    return face, sc * inv, tc * inv


def texel_solid_angle(cube: Cube, d):
    r""":math:`\Omega_p(d) = (2/N)^2\,m^3` of a level-0 texel at unit direction ``d``, m its major component."""
    m = dr.maximum(dr.maximum(dr.abs(d.x), dr.abs(d.y)), dr.abs(d.z))
    return (2.0 / cube.size) ** 2 * m * m * m


def _bilinear(cube: Cube, face, u, v, level):
    level = UInt32(level)
    n_i = dr.gather(UInt32, _envmap.uint_table(cube.sides), level)
    n = Float(n_i)
    side = n_i + 2
    base = dr.gather(UInt32, cube.offsets, level) + face * side * side
    # bordered texel centres: column j at u = 2 (j - 1/2) / N - 1, so x = (u + 1) N / 2 + 1/2
    return _envmap.grid_bilinear(cube.rgba, base, (u + 1.0) * 0.5 * n + 0.5, (v + 1.0) * 0.5 * n + 0.5, side)


def lookup(cube: Cube, d, lod=0.0) -> Array3f:
    """Trilinear lookup of direction(s) ``d`` at (fractional) level ``lod``, clamped to the chain."""
    d = dr.normalize(Array3f(d))
    face, u, v = direction_to_face(d)
    return _envmap.mip_lerp(lambda level: _bilinear(cube, face, u, v, level), lod, cube.levels)
