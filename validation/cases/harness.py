"""Runs the real-time model (:mod:`realtime_model`) on the cases of a suite.

Precomputation (SH, dual-paraboloid mips) happens once per environment map and
the BRDF LUT once per settings; shading is timed per case.
"""
from __future__ import annotations

import math
import time
import numpy as np

from realtime_model import envmap as _envmap
from realtime_model import inverse_tone_mapping as _itm
from realtime_model import pipeline as _pipe
from realtime_model._dr import Array3f, dr, opaque

from ..io.exr import read_envmap
from ..records.angle import RTRecord


#: Pixels shaded to time the shader (scaled to one million).
TIMING_PIXELS = 1 << 16


def _timing_views(n: int, seed: int = 0) -> Array3f:
    rng = np.random.default_rng(seed)
    u1, u2 = rng.random(n), rng.random(n)
    z = 0.05 + 0.95 * u1
    r = np.sqrt(1 - z * z)
    return Array3f(*(a.astype(np.float32) for a in (r * np.cos(2 * math.pi * u2), r * np.sin(2 * math.pi * u2), z)))


def shading_ms_per_mpx(pre, material) -> float:
    """Measured milliseconds to shade one million pixels (random views), after a warm-up call."""
    views = _timing_views(TIMING_PIXELS)
    for _ in range(2):  # first call compiles the kernels
        t0 = time.perf_counter()
        L = _pipe.shade_plane(pre, material, views)
        dr.eval(L)
        dr.sync_thread()
        dt = time.perf_counter() - t0
    return dt * 1000.0 * (1_000_000 / TIMING_PIXELS)


def precompute_ms(pre) -> float:
    """Measured milliseconds of the per-map precomputation (SH + dual-paraboloid mips), warm.

    Repeats the precomputation of ``pre`` on its own map and settings so that, as for
    :func:`shading_ms_per_mpx`, JIT compilation of first calls is not counted.
    """
    again = _pipe.precompute(pre.env, pre.settings, pre.lut)
    return 1000.0 * (again.seconds["sh"] + again.seconds["dual_paraboloid"])


class RealtimeHarness:
    """Caches the per-map precomputation of the real-time model across cases."""

    def __init__(self, settings: _pipe.RealtimeSettings, operators=None):
        """``operators``: where the dual paraboloid's resampling operators are kept between runs
        (:class:`validation.cases.operators.OperatorStore`), or None (in memory only)."""
        self.settings = settings
        self.operators = operators
        self._lut = None
        self._pre: dict = {}
        self._ldr: dict = {}

    def precomputed(self, env_spec) -> _pipe.Precomputed:
        """The per-map precomputation of a :class:`validation.config.EnvmapSpec` (cached for the current map)."""
        key = (env_spec.name, str(env_spec.file), env_spec.rotation_deg)
        if key not in self._pre:
            rgb = read_envmap(env_spec.file, env_spec.clamp_bad_pixels)
            env = _envmap.Equirect.from_array(rgb, env_spec.rotation_deg)
            pre = _pipe.precompute(env, self.settings, self._lut, self.operators)
            self._lut = pre.lut
            self._pre = {key: pre}  # keep one map in memory at a time
        return self._pre[key]

    def ldr_precomputed(self, env_spec):
        """The precomputation of the map as the LDR camera delivers it, ``(Precomputed, CaptureStats)``.

        The map goes through :func:`realtime_model.inverse_tone_mapping.ldr_round_trip` with the
        ``ldr`` settings, then through the same precomputation as the HDR map.
        """
        key = (env_spec.name, str(env_spec.file), env_spec.rotation_deg)
        if key not in self._ldr:
            hdr = self.precomputed(env_spec)
            ld = self.settings.ldr
            env, stats = _itm.ldr_round_trip(hdr.env, ld.exposure_ev, ld.bits, ld.itmo, ld.boost, ld.exponent,
                                             ld.base)
            self._ldr = {key: (_pipe.precompute(env, self.settings, self._lut, self.operators), stats)}
        return self._ldr[key]

    def shade(self, pre: _pipe.Precomputed, material: _pipe.Material, theta_deg: float, phi_deg: float,
              lights=()) -> RTRecord:
        """Shade the centre of the patch (the origin) towards (theta, phi), env map plus ``lights``: the value,
        its terms, the time it took and the settings of ``pre``."""
        t0 = time.perf_counter()
        wo = _pipe.view_direction(theta_deg, phi_deg)
        terms = _pipe.shade_plane_terms(pre, material, opaque(wo), lights)
        L = terms["diffuse"] + terms["specular"] + terms["lights"]
        dr.eval(L, terms)
        seconds = time.perf_counter() - t0

        def rgb(v):
            return tuple(float(np.asarray(v[c])[0]) for c in range(3))
        return RTRecord(rgb(L), rgb(terms["diffuse"]), rgb(terms["specular"]), rgb(terms["lights"]), seconds,
                        pre.settings.as_dict())
