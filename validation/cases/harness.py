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
from realtime_model import lights as _lights
from realtime_model import pipeline as _pipe
from realtime_model import split_sum as _ss
from realtime_model._dr import Array3f, Float, dr, from_numpy, opaque

from ..io.exr import read_envmap
from ..records.angle import RTRecord


#: Pixels shaded to time the shader (scaled to one million).
TIMING_PIXELS = 1 << 16


def _timing_views(n: int, seed: int = 0) -> Array3f:
    rng = np.random.default_rng(seed)
    u1, u2 = rng.random(n), rng.random(n)
    z = 0.05 + 0.95 * u1
    r = np.sqrt(1 - z * z)
    return Array3f(*(from_numpy(a) for a in (r * np.cos(2 * math.pi * u2), r * np.sin(2 * math.pi * u2), z)))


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
    """Measured milliseconds of the per-map precomputation (SH + dual-paraboloid mips, and the prefiltered chain
    with ``specular.method = "prefiltered"``), warm.

    Repeats the precomputation of ``pre`` on its own map and settings so that, as for
    :func:`shading_ms_per_mpx`, JIT compilation of first calls is not counted.
    """
    again = _pipe.precompute(pre.env, pre.settings, pre.lut, stages=pre.stages)
    return 1000.0 * (again.seconds["sh"] + again.seconds["dual_paraboloid"] + again.seconds["prefilter"])


def _ms_per_mpx(fn) -> float:
    """Milliseconds per million pixels of ``fn()`` (an array over :data:`TIMING_PIXELS` lanes), warm."""
    for _ in range(2):  # the first call compiles
        t0 = time.perf_counter()
        dr.eval(fn())
        dr.sync_thread()
        dt = time.perf_counter() - t0
    return dt * 1000.0 * (1_000_000 / TIMING_PIXELS)


#: The material parameters the per-stage costs are timed with (opaque inputs: the kernels do not depend on them).
STAGE_TIMING_MATERIAL = ((0.45, 0.30, 0.18), 0.45, 0.0)


def stage_costs(pre, lights=()) -> dict:
    """What each stage of :data:`realtime_model.pipeline.STAGES` that ``pre`` serves costs, measured warm:
    ``precompute_ms`` (per frame for ``sh`` and ``dual_paraboloid``; the LUT's is once per settings, and
    the lights have none) and ``shade_ms_per_mpx``, the stage's own part of the forward pass over a
    million random views (the views doubling as normals, as a normal-mapped decor has them)."""
    views = _timing_views(TIMING_PIXELS)
    c, r, m = STAGE_TIMING_MATERIAL
    s = pre.settings
    again = _pipe.precompute(pre.env, s, None, stages=pre.stages)
    again = _pipe.precompute(pre.env, s, None, stages=pre.stages)  # the first call compiles
    out = {}
    if "sh" in pre.stages:
        out["sh"] = {"precompute_ms": 1000.0 * again.seconds["sh"],
                     "shade_ms_per_mpx": _ms_per_mpx(lambda: _pipe.irradiance(pre, views))}
    if "dual_paraboloid" in pre.stages:  # with its technique's per-pixel first sum (and the prefilter, per frame)
        out["dual_paraboloid"] = {
            "precompute_ms": 1000.0 * (again.seconds["dual_paraboloid"] + again.seconds["prefilter"]),
            "prefilter_ms": 1000.0 * again.seconds["prefilter"], "method": s.specular.method,
            "shade_ms_per_mpx": _ms_per_mpx(lambda: _pipe.first_sum(pre, views, Float(opaque(r))))}
    if "lut" in pre.stages:
        out["lut"] = {"precompute_ms": 1000.0 * again.seconds["lut"], "per": "settings",
                      "shade_ms_per_mpx": _ms_per_mpx(lambda: _ss.lut_lookup(pre.lut, views.z, Float(opaque(r)),
                                                                            s.lut.filter)[0])}
    if lights:
        p0 = Array3f(0.0, 0.0, 0.0)
        cc, rr, mm = Array3f(opaque(c)), Float(opaque(r)), Float(opaque(m))
        out["lights"] = {"precompute_ms": 0.0, "shade_ms_per_mpx": _ms_per_mpx(
            lambda: sum((_lights.radiance_from_light(light, p0, views, cc, rr, mm) for light in lights),
                        dr.zeros(Array3f, TIMING_PIXELS)))}
    for v in out.values():
        v.setdefault("per", "frame")
    return out


class RealtimeHarness:
    """Caches the per-map precomputation of the real-time model across cases."""

    def __init__(self, settings: _pipe.RealtimeSettings, operators=None, stages=_pipe.PRECOMPUTED_STAGES,
                 engine_lut=None):
        """``operators``: where the dual paraboloid's resampling operators are kept between runs
        (:class:`validation.cases.operators.OperatorStore`), or None (in memory only); ``stages``: the
        precomputed stages the cases need (:func:`realtime_model.pipeline.stages_for`), the others are
        left out; ``engine_lut``: an engine's LUT (:class:`validation.config.engine.EngineLUT`) used instead
        of the model's, and an env map's ``engine`` data replace its SH and dual paraboloid
        (:mod:`validation.cases.engine_data`)."""
        self.settings = settings
        self.engine_lut = engine_lut
        self.operators = operators
        self.stages = tuple(k for k in _pipe.PRECOMPUTED_STAGES if k in stages)
        self._lut = None
        self._pre: dict = {}
        self._ldr: dict = {}

    def precomputed(self, env_spec) -> _pipe.Precomputed:
        """The per-map precomputation of a :class:`validation.config.EnvmapSpec` (cached for the current map)."""
        key = (env_spec.name, str(env_spec.file), env_spec.rotation_deg)
        if key not in self._pre:
            rgb = read_envmap(env_spec.file, env_spec.clamp_bad_pixels, ldr=env_spec.ldr)
            env = _envmap.Equirect.from_array(rgb, env_spec.rotation_deg)
            pre = _pipe.precompute(env, self.settings, self._lut, self.operators, self.stages)
            self._lut = pre.lut
            if env_spec.engine is not None or self.engine_lut is not None:
                from .engine_data import with_engine_data
                pre = with_engine_data(pre, env_spec.engine, self.engine_lut)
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
            self._ldr = {key: (_pipe.precompute(env, self.settings, self._lut, self.operators, self.stages), stats)}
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
