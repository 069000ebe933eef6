"""Reading and writing linear RGB EXR images (OpenEXR), as ``(H, W, 3)`` float32 arrays.

decorval's radiance is linear Rec.709 / sRGB primaries with a D65 white. An EXR whose header
declares other ``chromaticities`` is converted on reading with a Bradford chromatic adaptation
(colour-science's ``matrix_RGB_to_RGB``). The GT gets the very same array (as a Mitsuba
``Bitmap``), so both sides light the decor with identical numbers; Mitsuba's own EXR reader
would convert without chromatic adaptation (``city.exr`` declares the sRGB primaries adapted to
D50, which that reading turns into a +17 % red, -28 % blue cast).
"""
from __future__ import annotations

import contextlib
import io

import numpy as np
import OpenEXR

from realtime_model.tone_mapping import REC709_Y

from .errors import InputError
from .files import input_file

#: Smallest env map accepted (columns x rows).
MIN_ENVMAP = (8, 4)
#: Largest radiance of an env map texel: the sun is about 2e7 W/m^2/sr, and Mitsuba's float32 sampling CDF
#: of a 16k map of 1e9 stays finite.
MAX_RADIANCE = 1e9


#: The most pixels of an image read (16384 x 8192): its header is checked before any pixel is read.
MAX_IMAGE_PIXELS = 2 ** 27
#: The largest EXR file read.
MAX_EXR_BYTES = 2 ** 32


def _open_exr(path):
    """The OpenEXR file at ``path``, once it is known to be a regular file with one flat part of a sane size."""
    p = input_file(path, "OpenEXR image")
    size = p.stat().st_size
    if size == 0:
        raise InputError(f"{path}: empty file (expected an OpenEXR image)")
    if size > MAX_EXR_BYTES:
        raise InputError(f"{path}: {size} bytes; an image is at most {MAX_EXR_BYTES} bytes")
    with open(p, "rb") as fh:
        magic = fh.read(4)
    if magic != b"\x76\x2f\x31\x01":
        raise InputError(f"{path}: not an OpenEXR file (no EXR magic number)")
    _check_header(path, _exr_file(path, header_only=True))
    f = _exr_file(path)
    if len(f.parts) != 1:  # the pixels of the part could not be read
        raise InputError(f"{path}: not a readable OpenEXR file, truncated or damaged (its pixel data)")
    return f


def _exr_file(path, header_only: bool = False):
    try:
        with _quiet_output():  # OpenEXR prints its own warnings on damaged files; ours is the one line
            return OpenEXR.File(str(path), header_only=header_only)
    except Exception as exc:  # OpenEXR raises a bare Exception for unreadable files
        raise InputError(f"{path}: not a readable OpenEXR file, truncated or damaged "
                         f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


@contextlib.contextmanager
def _quiet_output():
    """Standard output and error silenced while the block runs: OpenEXR prints its warnings on damaged files
    to file descriptor 1 from C++, which would corrupt ``--json`` output; decorval's one line says it."""
    import os
    import sys
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(null, fd)
        yield
    finally:
        for fd, keep in saved.items():
            os.dup2(keep, fd)
            os.close(keep)
        os.close(null)


def _check_header(path, f) -> None:
    """Refuse what the readers cannot take as a flat image: several parts, deep data, subsampled channels
    and a data window that is empty or larger than :data:`MAX_IMAGE_PIXELS`."""
    if len(f.parts) != 1:
        raise InputError(f"{path}: a multi-part EXR ({len(f.parts)} parts); decorval reads single-part images")
    h = f.header()
    kind = str(h.get("type", "scanlineimage")).rsplit(".", 1)[-1]
    if kind not in ("scanlineimage", "tiledimage"):
        raise InputError(f"{path}: EXR storage {kind}: decorval reads flat scanline or tiled images, not deep data")
    try:
        lo, hi = (np.asarray(v, np.int64) for v in h["dataWindow"])
        W, H = int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: no readable dataWindow in the EXR header") from None
    if W < 1 or H < 1 or W * H > MAX_IMAGE_PIXELS:
        raise InputError(f"{path}: data window {W}x{H}: an image has 1 to {MAX_IMAGE_PIXELS} pixels")
    for c in h.get("channels", []):
        if (getattr(c, "xSampling", 1), getattr(c, "ySampling", 1)) != (1, 1):
            raise InputError(f"{path}: channel {c.name} is subsampled ({c.xSampling}x{c.ySampling}); decorval reads "
                             f"full-resolution channels")


def read_exr_rgb(path) -> np.ndarray:
    """Linear RGB of an EXR file, ``(H, W, 3)`` float32; raises ``InputError`` with one line on failure.

    The file must hold exactly the channels R, G, B (or one interleaved RGB channel), or R, G, B and an
    alpha that is the same everywhere (stitching tools write A = 1), which is then dropped.
    """
    f = _open_exr(path)
    try:
        ch = f.channels()
        chroma = f.header().get("chromaticities")
        names = sorted(ch)
        alpha = None
        if names in (["RGB"], ["RGBA"]):
            px = np.asarray(ch[names[0]].pixels)
            rgb, alpha = (px[..., :3], px[..., 3]) if names == ["RGBA"] else (px, None)
        elif names in (["B", "G", "R"], ["A", "B", "G", "R"]):
            rgb = np.stack([np.asarray(ch[k].pixels) for k in "RGB"], axis=-1)
            alpha = np.asarray(ch["A"].pixels) if "A" in ch else None
        else:
            raise InputError(f"{path}: channels {', '.join(names)}: expected R, G, B (linear radiance), with at most "
                             f"a constant alpha A (no luminance-only or renamed channels)")
        if alpha is not None and alpha.size and not (np.all(alpha == alpha.flat[0]) or np.all(np.isnan(alpha))):
            raise InputError(f"{path}: its alpha channel varies ({float(np.nanmin(alpha)):g} to "
                             f"{float(np.nanmax(alpha)):g}): an env map's alpha must be the same everywhere "
                             f"(a stitched panorama's is 1); decorval reads radiance from R, G, B")
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{path}: not a readable OpenEXR file, truncated or damaged ({exc})") from None
    rgb = np.asarray(rgb, dtype=np.float64)
    if chroma is not None:
        try:
            M = to_rec709_matrix(chroma)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            M = None
        if M is None or not np.all(np.isfinite(M)):
            raise InputError(f"{path}: its chromaticities attribute {np.asarray(chroma).round(4).tolist()} is no "
                             f"colour space (primaries and white in the CIE xy plane, a triangle around the white)")
        if not np.allclose(M, np.eye(3), atol=1e-6):
            rgb = rgb @ M.T
    return np.ascontiguousarray(rgb, dtype=np.float32)


def to_rec709_matrix(chromaticities) -> np.ndarray:
    """3x3 matrix from RGB with the given (rx, ry, gx, gy, bx, by, wx, wy) to Rec.709/D65 (Bradford)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour
        c = np.asarray(chromaticities, dtype=np.float64)
        src = colour.RGB_Colourspace("exr", c[:6].reshape(3, 2), c[6:8])
        return np.asarray(colour.matrix_RGB_to_RGB(src, colour.RGB_COLOURSPACES["sRGB"],
                                                   chromatic_adaptation_transform="Bradford"))


def write_exr_rgb(path, rgb: np.ndarray) -> None:
    """Write ``(H, W, 3)`` linear RGB as a float32 EXR."""
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                      {"RGB": rgb}) as f:
        f.write(str(path))


#: Negative texels no deeper than this fraction of the map's mean luminance are compression noise (a lossy
#: EXR's round trip: -2e-6 after DWAB on the shipped interior.exr, about -0.002 in real captures): set to 0.
NEGATIVE_NOISE_FRACTION = 0.01
#: How the suite says "clamp bad pixels" (the hint of the refusal); commands pass their own option.
SUITE_CLAMP_HINT = "set clamp_bad_pixels = true in its [[envmaps]] table or at the top of the suite"


def clamp_noise(rgb: np.ndarray) -> tuple[np.ndarray, dict | None]:
    """``rgb`` with its negative texels within compression noise set to 0 (:data:`NEGATIVE_NOISE_FRACTION` of
    the map's mean luminance), and what was done: ``{"count", "most_negative", "threshold"}`` or None."""
    finite = np.isfinite(rgb)
    y = rgb[..., 0] * REC709_Y[0] + rgb[..., 1] * REC709_Y[1] + rgb[..., 2] * REC709_Y[2]
    fin = np.isfinite(y)
    threshold = NEGATIVE_NOISE_FRACTION * max(float(np.mean(y[fin])) if fin.any() else 0.0, 0.0)
    noise = finite & (rgb < 0) & (rgb >= -threshold)
    if not noise.any():
        return rgb, None
    stats = {"count": int(noise.any(axis=-1).sum()), "most_negative": float(rgb[noise].min()), "threshold": threshold}
    return np.where(noise, 0.0, rgb).astype(np.float32), stats


#: The file name endings of LDR camera frames (``kind = "ldr"``): 8-bit sRGB-encoded PNG or JPEG.
LDR_SUFFIXES = (".png", ".jpg", ".jpeg")


def read_ldr_frame(path) -> np.ndarray:
    """An 8-bit LDR frame (PNG or JPEG, RGB or RGBA with a constant alpha) as code values V in [0, 1], ``(H, W, 3)``."""
    from PIL import Image, UnidentifiedImageError

    from .files import read_input
    from .png import MAX_PNG_BYTES
    data = read_input(path, "LDR frame", MAX_PNG_BYTES)
    # the PNG header's bit depth (IHDR, byte 24): Pillow would read a 16-bit PNG as 8 bits
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 25 and data[24] != 8:
        raise InputError(f"{path}: a {data[24]}-bit PNG: an LDR frame is 8-bit RGB (sRGB-encoded, as a 360-degree "
                         f"camera writes it); a 16-bit or float map of radiance belongs in an EXR (kind = \"hdr\")")
    try:
        with Image.open(io.BytesIO(data)) as im:
            if im.width * im.height > MAX_IMAGE_PIXELS:
                raise InputError(f"{path}: {im.width}x{im.height} pixels; at most {MAX_IMAGE_PIXELS}")
            mode = im.mode
            a = np.asarray(im.convert("RGBA") if mode in ("RGBA", "LA", "PA") else im)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable PNG or JPEG image ({str(exc).splitlines()[0] if str(exc) else 'damaged'})") \
            from None
    if mode not in ("RGB", "RGBA") or a.dtype != np.uint8:
        raise InputError(f"{path}: {mode} image: an LDR frame is 8-bit RGB (sRGB-encoded, as a 360-degree camera writes it)")
    if a.shape[-1] == 4:
        if not np.all(a[..., 3] == a[0, 0, 3]):
            raise InputError(f"{path}: its alpha channel varies: an LDR frame's alpha must be the same everywhere")
        a = a[..., :3]
    return a.astype(np.float64) / 255.0


def read_envmap(path, clamp_bad_pixels: bool = False, notices: list | None = None,
                hint: str = SUITE_CLAMP_HINT, ldr: tuple | None = None) -> np.ndarray:
    """An environment map: :func:`read_exr_rgb` plus the checks of an equirect radiance map.

    Refused, with one line naming the file: fewer than 8 x 4 texels; width not twice the height; texels
    brighter than :data:`MAX_RADIANCE`;
    NaN, infinite or negative pixels (with their count and the first one's row and column), unless
    ``clamp_bad_pixels`` (a suite's ``clamp_bad_pixels = true``, ``decorval sh --clamp-bad-pixels``;
    ``hint`` says which) -- then NaN and negative values become 0 and +inf the largest finite value
    of the map. Negatives within compression noise (:func:`clamp_noise`) are set to 0 first, always;
    ``notices``, if given, receives what was done (a dict).

    ``ldr``: the map is an 8-bit LDR camera frame (:func:`read_ldr_frame`), lit through the real-time model's
    inverse tone mapping ``(operator, boost, exponent, base)``
    (:func:`realtime_model.inverse_tone_mapping.reconstruct_hdr` with k = 1: radiance in units of the
    sensor's white); GT and model both get this reconstruction.
    """
    if ldr is not None:
        from realtime_model.inverse_tone_mapping import reconstruct_hdr
        V = read_ldr_frame(path)
        rgb = reconstruct_hdr(V, 1.0, *ldr).astype(np.float32)
        _check_envmap_shape(path, rgb)
        return rgb
    rgb, noise = clamp_noise(read_exr_rgb(path))
    if noise is not None and notices is not None:
        notices.append(noise)
    _check_envmap_shape(path, rgb)
    bright = np.isfinite(rgb) & (rgb > MAX_RADIANCE)
    if bright.any():
        r, c = (int(x) for x in np.argwhere(bright.any(axis=-1))[0])
        raise InputError(f"{path}: {int(bright.any(axis=-1).sum())} pixels brighter than {MAX_RADIANCE:g} (first at "
                         f"row {r}, column {c}: {rgb[r, c].tolist()}); radiance is at most {MAX_RADIANCE:g}")
    bad = ~np.isfinite(rgb) | (rgb < 0)
    if bad.any():
        n = int(bad.any(axis=-1).sum())
        r, c = (int(x) for x in np.argwhere(bad.any(axis=-1))[0])
        v = rgb[r, c]
        if not clamp_bad_pixels:
            raise InputError(f"{path}: {n} pixels are NaN, infinite or negative beyond compression noise (first at "
                             f"row {r}, column {c}: {v.tolist()}); radiance must be finite and >= 0 (or {hint})")
        finite = rgb[np.isfinite(rgb)]
        top = float(finite.max()) if finite.size else 0.0
        rgb = np.where(np.isnan(rgb) | (rgb < 0), 0.0, np.where(np.isposinf(rgb), top, rgb)).astype(np.float32)
    return rgb


def _check_envmap_shape(path, rgb) -> None:
    H, W = rgb.shape[:2]
    if W < MIN_ENVMAP[0] or H < MIN_ENVMAP[1]:
        raise InputError(f"{path}: {W}x{H} texels: an env map needs at least {MIN_ENVMAP[0]}x{MIN_ENVMAP[1]}")
    if W != 2 * H:
        raise InputError(f"{path}: {W}x{H} texels: an equirectangular env map is twice as wide as high (2:1)")


def read_exr_any(path) -> np.ndarray:
    """An EXR map as float32: ``(H, W)`` for one channel (Y, or any single one), ``(H, W, 3)`` for RGB."""
    f = _open_exr(path)
    try:
        ch = f.channels()
        if sorted(ch) in (["RGB"], ["B", "G", "R"], ["RGBA"], ["A", "B", "G", "R"]):
            return read_exr_rgb(path)
        if len(ch) == 1:
            return np.ascontiguousarray(np.asarray(next(iter(ch.values())).pixels), dtype=np.float32)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{path}: not a readable OpenEXR file, truncated or damaged ({exc})") from None
    raise InputError(f"{path}: channels {', '.join(sorted(ch))}: a map needs one channel or R, G, B")
