r"""Decor map folders: base colour, roughness, metallic and structure (height or normal map) as arrays.

A :class:`DecorMaps` holds one texture repeat of a decor:

- ``base_color``: (H, W, 3) *linear* Rec.709 (files: sRGB-encoded PNG, or linear EXR);
- ``roughness``, ``metallic``: (H, W) linear in [0, 1];
- ``normal``: (H, W, 3) unit tangent-space normals (+Z out of the surface, +X along the
  texture's u, +Y along v), from a normal map or derived from a height map:
  with heights :math:`h` in metres and texel pitches :math:`\Delta_u, \Delta_v`
  (repeat size / resolution), :math:`n \propto (-\partial h/\partial u, -\partial h/\partial v, 1)`
  by central differences, periodic across the repeat.

``repeat_m`` is the physical size (metres) of one repeat; the decor tiles the
table with it. Row 0 of a map is the texture's v = 0 edge.

User maps (:func:`load_maps`): a folder with ``base_color.png|exr``,
``roughness.png|exr``, ``metallic.png|exr`` (each optional when the suite
gives a uniform value) and either ``normal.png|exr`` (tangent space,
encoded as (n + 1)/2) or ``height.png|exr`` with the suite's ``height_scale_m``
(metres per unit of the map). All maps of a folder must have the same size.
The procedural decors are made in :mod:`validation.cases.decor`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from realtime_model.tone_mapping import srgb_decode

from .errors import InputError
from .files import input_file, input_folder


@dataclass(frozen=True)
class DecorMaps:
    name: str
    base_color: np.ndarray
    roughness: np.ndarray
    metallic: np.ndarray
    normal: np.ndarray
    repeat_m: tuple

    @property
    def shape(self) -> tuple:
        return self.roughness.shape

    @cached_property
    def flat(self) -> bool:
        """Whether every texel's normal is the surface's own, +Z exactly: a decor without structure, which
        its renders shade without a normal map. Read once per decor (a case asks it for each of its renders
        and its cache keys, and a normal map may hold 2^26 texels)."""
        n = self.normal
        return bool(np.all(n[..., 0] == 0) and np.all(n[..., 1] == 0) and np.all(n[..., 2] == 1))


def normals_from_height(height_m: np.ndarray, repeat_m) -> np.ndarray:
    """Unit tangent-space normals of a periodic height field (metres), by central differences."""
    h = np.asarray(height_m, np.float64)
    H, W = h.shape
    du, dv = repeat_m[0] / W, repeat_m[1] / H
    dh_du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) / (2 * du)
    dh_dv = (np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) / (2 * dv)
    n = np.stack([-dh_du, -dh_dv, np.ones_like(h)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


#: The most texels of a decor map (8192 x 8192): the decor's maps and their float copies stay a few GB.
MAX_MAP_PIXELS = 2 ** 26
#: The maps a folder may hold, each as ``<stem>.png`` or ``<stem>.exr``.
MAP_STEMS = ("base_color", "roughness", "metallic", "normal", "height")
#: PNG modes (Pillow's) read as they are: grey, grey + alpha, RGB, RGBA (alpha dropped) and 16-bit grey.
#: Palette images are expanded to their colours and 1-bit ones to grey; any other mode is refused.
PNG_MODES = ("L", "LA", "RGB", "RGBA", "I;16", "I;16B", "I;16L", "I")


def _read(path: Path) -> np.ndarray:
    """A map file as float32, (H, W) or (H, W, 3): a PNG scaled to [0, 1] (8 or 16 bit), an EXR as stored.

    Any alpha channel is dropped. A file that is not the image its name says, an unknown PNG mode, an
    image beyond :data:`MAX_MAP_PIXELS` and an EXR with NaN or infinite texels are
    one line of bad input."""
    if path.suffix.lower() == ".exr":
        from .exr import read_exr_any
        a = read_exr_any(path)
        if a.shape[0] * a.shape[1] > MAX_MAP_PIXELS:
            raise InputError(f"{path}: {a.shape[1]}x{a.shape[0]} texels; a map has at most {MAX_MAP_PIXELS}")
        bad = ~np.isfinite(a)
        if bad.any():
            raise InputError(f"{path}: {int(bad.sum())} NaN or infinite values; a map must be finite")
    else:
        a = _read_png(input_file(path, "PNG map"), MAX_MAP_PIXELS)
    return a if a.ndim == 2 or a.shape[-1] >= 3 else a[..., 0]


def _read_png(path: Path, max_pixels: int) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path, formats=["PNG"]) as im:
            im.verify()  # every chunk there and its CRC right: a file cut short is not read as a smaller one
        with Image.open(path, formats=["PNG"]) as im:
            if im.width * im.height > max_pixels:
                raise InputError(f"{path}: {im.width}x{im.height} pixels; a map has at most {max_pixels}")
            if im.mode in ("P", "PA"):
                im = im.convert("RGBA")
            elif im.mode == "1":
                im = im.convert("L")
            elif im.mode not in PNG_MODES:
                raise InputError(f"{path}: PNG mode {im.mode}: a map is grey, RGB or 16-bit grey (with or without "
                                 f"alpha)")
            a = np.asarray(im)
    except UnidentifiedImageError:
        raise InputError(f"{path}: not a PNG image (maps are .png or .exr files of their format)") from None
    except (OSError, SyntaxError, ValueError, EOFError, Image.DecompressionBombError) as exc:
        raise InputError(f"{path}: not a readable PNG, truncated or damaged ({' '.join(str(exc).split())})") from None
    if a.ndim == 3:
        a = a[..., :3] if a.shape[-1] >= 3 else a[..., 0]
    scale = 255.0 if a.dtype == np.uint8 else 65535.0  # PNG holds 8 or 16 bits a channel
    return a.astype(np.float32) / scale


def _unit_range(a: np.ndarray, path: Path, what: str) -> np.ndarray:
    """``a`` if all of it lies in [0, 1]; otherwise one line naming how much does not."""
    bad = (a < 0) | (a > 1)
    if bad.any():
        raise InputError(f"{path}: {int(bad.sum())} values of the {what} map outside [0, 1] (e.g. "
                         f"{float(a[bad].flat[0]):g}); it holds a fraction")
    return a


def _normals(raw: np.ndarray, path: Path) -> np.ndarray:
    """Unit tangent-space normals from a normal map encoded as (n + 1)/2; refuses a map that is not one."""
    if raw.ndim != 3:
        raise InputError(f"{path}: a normal map needs three channels (x, y, z); this one has one")
    n = raw[..., :3] * 2.0 - 1.0
    length = np.linalg.norm(n, axis=-1)
    bad = (length < 0.5) | (n[..., 2] <= 0)
    if bad.any():
        r, c = (int(x) for x in np.argwhere(bad)[0])
        raise InputError(f"{path}: {int(bad.sum())} texels are no usable normal (first at row {r}, column {c}: "
                         f"{[round(float(x), 3) for x in n[r, c]]}); a tangent-space normal has length ~1 and "
                         f"z > 0 (encoded as (n + 1)/2)")
    return n / length[..., None]


def load_maps(folder, name: str, repeat_m, uniform: dict, height_scale_m: float | None = None) -> DecorMaps:
    """Maps from ``folder`` (module docstring); ``uniform`` gives values for absent maps
    (``base_color``, ``roughness``, ``metallic``). Raises InputError (one line) naming the file."""
    folder = input_folder(folder, "decor map folder")

    def find(stem):
        for ext in (".png", ".exr"):
            if os.path.lexists(folder / (stem + ext)):  # a link or special file is named, not skipped
                return folder / (stem + ext)
        return None
    found = {k: find(k) for k in MAP_STEMS}
    shapes = {}
    arrays = {}
    for k, p in found.items():
        if p is None:
            continue
        a = _read(p)
        arrays[k] = a
        shapes[k] = a.shape[:2]
    if not shapes:
        raise InputError(f"{folder}: no maps (base_color, roughness, metallic, normal or height .png/.exr)")
    if len(set(shapes.values())) > 1:
        raise InputError(f"{folder}: maps of different sizes: "
                         + ", ".join(f"{found[k].name} {s[1]}x{s[0]}" for k, s in shapes.items()))
    H, W = next(iter(shapes.values()))

    def scalar(k):
        if k in arrays:
            a = _unit_range(arrays[k], found[k], k)
            return a if a.ndim == 2 else a[..., 0]
        if k not in uniform:
            raise InputError(f"{folder}: no {k} map and no uniform {k} in the suite")
        return np.full((H, W), float(uniform[k]), np.float32)
    if "base_color" in arrays:
        a = _unit_range(arrays["base_color"], found["base_color"], "base_color")
        a = np.repeat(a[..., None], 3, -1) if a.ndim == 2 else a[..., :3]
        c = srgb_decode(a) if found["base_color"].suffix.lower() == ".png" else a
    elif "base_color" in uniform:
        c = np.broadcast_to(np.asarray(uniform["base_color"], np.float32), (H, W, 3))
    else:
        raise InputError(f"{folder}: no base_color map and no uniform base_color in the suite")
    if "normal" in arrays:
        n = _normals(arrays["normal"], found["normal"])
    elif "height" in arrays:
        if height_scale_m is None:
            raise InputError(f"{found['height']}: a height map needs height_scale_m (metres per unit)")
        h = arrays["height"]
        n = normals_from_height((h if h.ndim == 2 else h[..., 0]) * height_scale_m, repeat_m)
    else:
        n = np.broadcast_to(np.array([0.0, 0.0, 1.0], np.float32), (H, W, 3))
    return DecorMaps(name, np.clip(np.asarray(c, np.float32), 0, 1), np.clip(scalar("roughness"), 0, 1),
                     np.clip(scalar("metallic"), 0, 1), np.asarray(n, np.float32), tuple(repeat_m))
