"""PNG encoding of 8-bit images (Pillow): the one encoder of every picture decorval writes."""
from __future__ import annotations

import io

import numpy as np


def png_bytes(a8: np.ndarray) -> bytes:
    """PNG file bytes of an ``(H, W)``, ``(H, W, 3)`` or ``(H, W, 4)`` uint8 array."""
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(a8, np.uint8)).save(buf, format="PNG")
    return buf.getvalue()
