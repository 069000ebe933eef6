r"""Renders of many samples per pixel, split into passes that Mitsuba can hold.

Mitsuba renders one pass as a single wavefront of ``pixels x spp`` lanes. A wavefront beyond about
:math:`2^{32}` lanes raises its wavefront-size error or crashes inside its own pass splitting, and one
of :math:`2^{26}` lanes already takes gigabytes. decorval therefore never hands Mitsuba more than
:data:`MAX_PASS_SAMPLES` lanes: a larger render is split into passes of near-equal spp, pass ``k`` with
the seed :func:`pass_seed` ``(seed, k)``, and their images are averaged with their spp as weights.
With a box filter every pass image is the mean of its samples, so that average is the mean of all
:math:`\sum_k spp_k` samples, exactly as one pass of that spp would be (a test checks it). Pass 0 keeps
the render's seed, so a render that fits one pass is the same as before.
"""
from __future__ import annotations

import numpy as np

from .variant import mi

#: The most lanes (film pixels x spp) of one Mitsuba pass.
MAX_PASS_SAMPLES = 2 ** 24


def split_spp(spp: int, pixels: int, max_samples: int = MAX_PASS_SAMPLES) -> list[int]:
    """The spp of each pass: near-equal parts of ``spp``, each with ``pixels * part <= max_samples``."""
    per_pass = max(1, max_samples // max(1, int(pixels)))
    n = -(-int(spp) // per_pass)
    q, r = divmod(int(spp), n)
    return [q + 1] * r + [q] * (n - r)


def pass_seed(seed: int, k: int) -> int:
    """The seed of pass ``k``: ``seed`` for pass 0, else a 32-bit hash of (seed, k) (Mitsuba's seed is 32-bit)."""
    if k == 0:
        return int(seed)
    x = (int(seed) * 0x9E3779B97F4A7C15 + k * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return (x ^ (x >> 31)) & 0xFFFFFFFF


def render(scene, spp: int, seed: int, max_samples: int = MAX_PASS_SAMPLES, sensor=None) -> np.ndarray:
    """``mi.render(scene, sensor=sensor, spp=spp, seed=seed)`` as an array, in passes of at most
    ``max_samples`` lanes; ``sensor`` defaults to the scene's first."""
    sensor = scene.sensors()[0] if sensor is None else sensor
    size = sensor.film().crop_size()
    parts = split_spp(spp, int(size[0]) * int(size[1]), max_samples)
    if len(parts) == 1:
        return np.array(mi.render(scene, sensor=sensor, spp=int(spp), seed=int(seed)))
    acc = None
    for k, n in enumerate(parts):
        img = np.array(mi.render(scene, sensor=sensor, spp=int(n), seed=pass_seed(seed, k)), np.float64) * n
        acc = img if acc is None else acc + img
    return acc / float(spp)
