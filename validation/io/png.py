"""PNG files: 8-bit images through Pillow (every picture decorval shows), 16-bit ones and reading through pypng."""
from __future__ import annotations

import io

import numpy as np


def png_bytes(a8: np.ndarray) -> bytes:
    """PNG file bytes of an ``(H, W)``, ``(H, W, 3)`` or ``(H, W, 4)`` uint8 array."""
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(a8, np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


#: The largest PNG file read.
MAX_PNG_BYTES = 2 ** 28


def png16_bytes(a16: np.ndarray) -> bytes:
    """PNG file bytes of an ``(H, W, 3)`` uint16 array: 16 bits per channel (pypng; Pillow writes only 8-bit RGB)."""
    import png
    a16 = np.ascontiguousarray(a16, np.uint16)
    H, W, C = a16.shape
    buf = io.BytesIO()
    png.Writer(W, H, greyscale=False, alpha=C == 4, bitdepth=16).write(buf, a16.reshape(H, W * C).tolist())
    return buf.getvalue()


def read_png(path) -> tuple[np.ndarray, int]:
    """The pixels of a PNG file as ``(H, W, C)`` uint (C = 1..4), and its bit depth; one-line errors."""
    import png

    from .errors import InputError
    from .files import read_input
    data = read_input(path, "PNG image", MAX_PNG_BYTES)
    try:
        W, H, rows, info = png.Reader(bytes=data).asDirect()
        a = np.array([np.asarray(r) for r in rows])
    except Exception as exc:  # pypng raises its own FormatError and ValueError on damaged files
        raise InputError(f"{path}: not a readable PNG file ({str(exc).splitlines()[0] if str(exc) else 'damaged'})") \
            from None
    return a.reshape(H, W, info["planes"]), int(info["bitdepth"])
