r"""Procedural decors as maps (:class:`validation.io.maps.DecorMaps`), and the maps of a suite's decor.

Procedural decors (:func:`procedural`, seeded and reproducible, generated on
demand): ``wood_knot`` (oak-like grain around a knot, satin lacquer),
``tile_grout`` (glazed tiles in a recessed grout grid), ``rusted_metal``
(a fractal rust mask driving metallic, roughness and colour; rust stands
proud of the steel) and ``lacquer_fine`` (high-gloss dark lacquer with a fine
orange-peel structure).

:func:`decor_maps` gives the maps of a :class:`validation.config.DecorSpec`: procedural ones made here,
a folder read by :func:`validation.io.maps.load_maps`.
"""
from __future__ import annotations

import numpy as np

from ..config.names import PROCEDURAL_DECORS as PROCEDURAL
from ..io.maps import DecorMaps, load_maps, normals_from_height


def decor_maps(spec) -> DecorMaps:
    """The maps of a :class:`validation.config.DecorSpec`: procedural, or read from its folder."""
    if spec.procedural is not None:
        return procedural(spec.procedural, spec.resolution, spec.seed)
    return load_maps(spec.maps, spec.name, spec.repeat_m, dict(spec.uniform), spec.height_scale_m)


def _value_noise(rng, shape, cells, octaves=4):
    """Periodic fractal value noise in [0, 1] (bicubic-smoothed lattice noise, octaves halving in amplitude)."""
    H, W = shape
    out = np.zeros(shape)
    amp, tot = 1.0, 0.0
    for o in range(octaves):
        c = cells * 2 ** o
        lat = rng.random((c, c))
        y = np.arange(H) / H * c
        x = np.arange(W) / W * c
        y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
        fy, fx = y - y0, x - x0
        sy, sx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
        a = lat[y0 % c][:, x0 % c]
        b = lat[y0 % c][:, (x0 + 1) % c]
        cc = lat[(y0 + 1) % c][:, x0 % c]
        d = lat[(y0 + 1) % c][:, (x0 + 1) % c]
        top = a + (b - a) * sx[None, :]
        bot = cc + (d - cc) * sx[None, :]
        out += amp * (top + (bot - top) * sy[:, None])
        tot += amp
        amp *= 0.5
    return out / tot


def _grid(res):
    v, u = np.meshgrid((np.arange(res) + 0.5) / res, (np.arange(res) + 0.5) / res, indexing="ij")
    return u, v


def procedural(name: str, res: int = 256, seed: int = 1) -> DecorMaps:
    """One of :data:`PROCEDURAL` at ``res`` x ``res`` texels (module docstring)."""
    rng = np.random.default_rng(seed)
    u, v = _grid(res)
    if name == "wood_knot":
        rep = (0.30, 0.30)
        n1 = _value_noise(rng, (res, res), 4)
        # grain: rings of a log seen from the side, bent around a knot at (0.6, 0.45)
        ku, kv = u - 0.6, (v - 0.45) * 1.6
        r_knot = np.sqrt(ku ** 2 + kv ** 2)
        bend = 0.08 * np.exp(-(r_knot / 0.12) ** 2) * np.sign(kv)
        rings = np.sin(2 * np.pi * (v * 14 + 1.5 * n1 + bend * 20 + 3.0 * np.exp(-(r_knot / 0.05) ** 2)))
        t = 0.5 + 0.5 * rings
        knot = np.exp(-(r_knot / 0.04) ** 2)
        light, dark = np.array([0.55, 0.36, 0.20]), np.array([0.30, 0.17, 0.08])
        c = light + (dark - light) * (0.65 * t + 0.35 * knot)[..., None]
        rough = 0.42 + 0.08 * t
        height = -40e-6 * (t > 0.8) - 0.2e-3 * knot  # pores along the late wood; the knot sinks a little
        metal = np.zeros_like(u)
    elif name == "tile_grout":
        rep = (0.40, 0.40)
        tiles, grout = 4, 0.004 / 0.40  # 4 x 4 tiles of 10 cm, grout 4 mm wide
        gu = np.abs(((u * tiles) % 1.0) - 0.5) * 2  # 1 at the grout line, 0 at a tile centre
        gv = np.abs(((v * tiles) % 1.0) - 0.5) * 2
        edge = np.maximum(gu, gv)
        w = 1.0 - grout * tiles
        in_grout = edge > w
        bevel = np.clip((edge - (w - 0.02)) / 0.02, 0.0, 1.0)
        n1 = _value_noise(rng, (res, res), 8, 2)
        c = np.where(in_grout[..., None], np.array([0.35, 0.34, 0.32]), np.array([0.80, 0.78, 0.72]) * (0.97 + 0.06 * n1[..., None]))
        rough = np.where(in_grout, 0.85, 0.12)
        height = -1.0e-3 * np.where(in_grout, 1.0, 0.3 * bevel)
        metal = np.zeros_like(u)
    elif name == "rusted_metal":
        rep = (0.25, 0.25)
        n1 = _value_noise(rng, (res, res), 4, 5)
        rust = np.clip((n1 - 0.45) / 0.1, 0.0, 1.0)  # smooth edge between bare steel and rust
        steel, rust_c = np.array([0.688, 0.649, 0.687]), np.array([0.42, 0.20, 0.09])
        n2 = _value_noise(rng, (res, res), 16, 2)
        c = steel + (rust_c * (0.8 + 0.4 * n2[..., None]) - steel) * rust[..., None]
        metal = 1.0 - rust
        rough = 0.30 + 0.55 * rust
        height = 0.2e-3 * rust
    elif name == "lacquer_fine":
        rep = (0.20, 0.20)
        n1 = _value_noise(rng, (res, res), 40, 2)  # orange peel: ~5 mm wavelength
        c = np.broadcast_to(np.array([0.20, 0.11, 0.06]), (res, res, 3)).copy()
        rough = np.full_like(u, 0.06)
        height = 5e-6 * (n1 - 0.5)
        metal = np.zeros_like(u)
    else:
        raise ValueError(f"procedural decor {name!r}: allowed: {', '.join(PROCEDURAL)}")
    return DecorMaps(name, np.clip(c, 0, 1).astype(np.float32), np.clip(rough, 0, 1).astype(np.float32),
                     np.clip(metal, 0, 1).astype(np.float32), normals_from_height(height, rep).astype(np.float32),
                     rep)
