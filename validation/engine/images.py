r"""The BRDF LUT and the dual-paraboloid levels as image files, each with its convention beside it; and back.

**LUT** (``lut.exr``, float32, and ``lut.png``, 16-bit unorm): row i is roughness :math:`(i+\frac12)/S`
(row 0 first in the file, the top of the image), column j is :math:`n\cdot v = (j+\frac12)/S`;
R = A (the scale of F0), G = B (the bias), B = 0, so that :math:`\int f_s \cos\theta = F_0 A + B`.
An engine whose texture has v = 0 at the bottom samples it at v = 1 - roughness.

**Dual paraboloid** (``dp/level<k>_<upper|lower>.exr``): level k is :math:`R_k = R/2^k` texels square;
texel (i, j) -- row i, column j, row 0 first -- is the direction at :math:`s = 2(j+\frac12)/R_k - 1`,
:math:`t = 2(i+\frac12)/R_k - 1` of the upper (z >= 0) or lower paraboloid, in decorval's frame
(``docs/conventions.md``): the solid-angle-weighted mean radiance of the texel.

Every file ``F`` written here has ``F.convention.json`` beside it (:func:`write_sidecar`).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..io.errors import InputError
from ..io.exr import read_exr_any, write_exr_rgb
from ..io.files import atomic_write, input_folder, json_text
from ..io.png import png16_bytes, read_png

#: How an imported LUT's axes lie: rows are roughness (decorval's, the default) or rows are n.v.
LUT_AXES = ("roughness_rows", "nov_rows")
#: The most LUT texels per side read.
MAX_LUT_SIZE = 4096
_LEVEL = re.compile(r"level(\d+)_(upper|lower)\.exr")


def write_sidecar(path, doc: dict) -> Path:
    """``path.convention.json``: what the file ``path`` holds and how to read it."""
    side = Path(f"{path}.convention.json")
    atomic_write(side, (json_text({"file": Path(path).name, **doc}, indent=1) + "\n").encode())
    return side


def lut_convention(S: int, encoding: str) -> dict:
    return {"quantity": "split-sum BRDF LUT (Karis 2013): integral of f_s cos = F0 * A + B",
            "encoding": encoding, "size": [S, S],
            "rows": f"roughness (perceptual) = (i + 0.5) / {S}, row 0 first (top of the image)",
            "columns": f"n.v = (j + 0.5) / {S}", "channels": {"R": "A", "G": "B", "B": "0"},
            "filter": "bilinear between texel centres, clamped to the edge texels"}


def write_lut(folder, lut: np.ndarray) -> list:
    """``lut.exr`` and ``lut.png`` (with sidecars) of the ``(S, S, 2)`` LUT; the paths written."""
    lut = np.asarray(lut, dtype=np.float32)
    S = lut.shape[0]
    rgb = np.concatenate([lut, np.zeros((S, S, 1), np.float32)], axis=-1)
    exr, png = Path(folder) / "lut.exr", Path(folder) / "lut.png"
    write_exr_rgb(exr, rgb)
    atomic_write(png, png16_bytes(np.round(np.clip(rgb, 0.0, 1.0) * 65535.0).astype(np.uint16)))
    return [exr, write_sidecar(exr, lut_convention(S, "float32 RGB OpenEXR")),
            png, write_sidecar(png, lut_convention(S, "16-bit unorm RGB PNG: value = code / 65535"))]


def read_lut(path, axes: str = "roughness_rows") -> np.ndarray:
    """An engine's LUT image (EXR or 8/16-bit PNG; R = A, G = B) as decorval's ``(S, S, 2)`` float32.

    ``axes``: ``roughness_rows`` (decorval's) or ``nov_rows`` (transposed on reading). One-line errors
    for a non-square image, too few channels or values outside [0, 1]."""
    if axes not in LUT_AXES:
        raise InputError(f"{path}: LUT axes {axes!r}: allowed are {', '.join(LUT_AXES)}")
    if str(path).lower().endswith(".png"):
        a, depth = read_png(path)
        rgb = a.astype(np.float64) / (2 ** depth - 1)
    else:
        rgb = read_exr_any(path)
    if rgb.ndim != 3 or rgb.shape[2] < 2:
        raise InputError(f"{path}: a LUT needs two channels (R = A, G = B); this image has "
                         f"{1 if rgb.ndim == 2 else rgb.shape[2]}")
    H, W = rgb.shape[:2]
    if H != W or not 2 <= H <= MAX_LUT_SIZE:
        raise InputError(f"{path}: {W}x{H} texels: a LUT is square, 2 to {MAX_LUT_SIZE} texels a side")
    lut = np.ascontiguousarray(rgb[..., :2], dtype=np.float64)
    if not np.isfinite(lut).all() or lut.min() < 0.0 or lut.max() > 1.0 + 1e-6:
        raise InputError(f"{path}: LUT values must be finite and within [0, 1] (A and B are fractions of "
                         f"the albedo); found {np.nanmin(lut):g} to {np.nanmax(lut):g}")
    if axes == "nov_rows":
        lut = lut.transpose(1, 0, 2)
    return np.ascontiguousarray(np.clip(lut, 0.0, 1.0), dtype=np.float32)


def write_dp_levels(folder, level_arrays) -> list:
    """``level<k>_<upper|lower>.exr`` (with sidecars) of each level ``(2, R_k, R_k, 3)``; the paths written."""
    out = []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    R = level_arrays[0].shape[1]
    for k, lv in enumerate(level_arrays):
        for h, name in enumerate(("upper", "lower")):
            p = folder / f"level{k}_{name}.exr"
            write_exr_rgb(p, lv[h])
            r = lv.shape[1]
            out += [p, write_sidecar(p, {
                "quantity": "mean radiance of each texel (solid-angle weighted), linear Rec.709 RGB",
                "level": k, "of_levels": len(level_arrays), "size": [r, r], "level0_size": R,
                "hemisphere": f"{name} (z {'>=' if h == 0 else '<'} 0), decorval frame (Z up)",
                "texel": f"row i, column j: s = 2 (j + 0.5) / {r} - 1, t = 2 (i + 0.5) / {r} - 1; "
                         "direction = (2s, 2t, +-(1 - s^2 - t^2)) / (1 + s^2 + t^2)"})]
    return out


def read_dp_levels(folder) -> list:
    """The levels of a ``dp.levels`` folder as ``[(2, R_k, R_k, 3) float32, ...]``; one-line errors.

    Level k must be present for both hemispheres for every k from 0 to the last, square, its side
    half the one before (R_0 a power of two), finite and >= 0."""
    d = input_folder(folder, "dual-paraboloid levels folder (dp.levels)")
    found = {}
    for p in d.iterdir():
        m = _LEVEL.fullmatch(p.name)
        if m:
            found[(int(m.group(1)), m.group(2))] = p
    if not found:
        raise InputError(f"{folder}: no level<k>_upper.exr / level<k>_lower.exr files (as decorval export writes)")
    n = max(k for k, _ in found) + 1
    levels = []
    for k in range(n):
        pair = []
        for name in ("upper", "lower"):
            if (k, name) not in found:
                raise InputError(f"{folder}: level{k}_{name}.exr is missing (levels 0 to {n - 1} need both hemispheres)")
            a = read_exr_any(found[(k, name)])
            want = None if k == 0 else levels[0].shape[1] >> k
            if a.ndim != 3 or a.shape[0] != a.shape[1] or (want is not None and a.shape[0] != want):
                raise InputError(f"{found[(k, name)]}: {a.shape[1]}x{a.shape[0]} texels"
                                 + (f"; level {k} must be {want}x{want}" if want else "; RGB and square"))
            if not np.isfinite(a).all() or a.min() < 0:
                raise InputError(f"{found[(k, name)]}: radiance must be finite and >= 0")
            pair.append(a)
        R0 = pair[0].shape[0]
        if k == 0 and (R0 & (R0 - 1) or R0 < 2):
            raise InputError(f"{found[(0, 'upper')]}: {R0}x{R0} texels: level 0 is a power of two, at least 2")
        levels.append(np.stack(pair).astype(np.float32))
    return levels
