"""Angle cases: one material seen from one direction under one environment, as GT and as the real-time model.

:class:`AngleCases` turns a :class:`validation.config.Case` into its results record
(:class:`validation.records.angle.CaseRecord`): the GT of the patch
(:class:`validation.gt.scene.AngleRender`, through the GT cache), the real-time value at the patch
centre (:class:`validation.cases.harness.RealtimeHarness`), the errors
(:mod:`validation.analysis.scoring`), the exact diffuse term, the exact reference and its check of
the GT (:func:`validation.cases.ladder.exact_reference`, :mod:`validation.analysis.gt_check`), what
the lights do across the GT's footprint (:meth:`AngleCases.footprint`), the physical counterpart
(:mod:`validation.gt.physical`) and the approximation ladder (:mod:`validation.cases.ladder`). It
holds what is computed once per env map: the precomputation, the exact irradiance, the Monte Carlo
sampler, the display exposure and the env map's record. A run that says which cases it will score
(:meth:`AngleCases.plan`) has their GT rendered world by world, a group of cases (one map, one
material) at a time: the model's renders, then its physical counterpart's, each world loaded once and
alone (:func:`validation.gt.scene.render_world_major`).
"""
from __future__ import annotations

import base64
import dataclasses
import json
import math

import numpy as np

from realtime_model import envmap as _envmap
from realtime_model import pipeline as _pipe
from realtime_model.pipeline import view_direction
from realtime_model.tone_mapping import key_exposure, luminance

from ..analysis.gt_check import FOOTPRINT_TOLERANCE, is_suspect
from ..analysis.ladder import marginal
from ..analysis.scoring import Z_RESOLVED, display_record, error_record
from ..config import Case, Suite
from ..gt import physical as _phys
from ..gt.cache import plain
from ..gt.scene import (PATCH_HALF_SIZE, AngleRender, case_seed, decor_bsdf_dict, render_cached,
                        render_world_major)
from ..records.angle import CaseRecord, EnvmapRecord, GTRecord, MaterialParams
from ..reference.fresnel import grazing_fresnel_table, model_error_causes
from ..reference.lights import footprint_light_stats
from ..reference.monte_carlo import EnvSampler
from ..reference.quadrature import exact_irradiance_up
from .harness import RealtimeHarness, precompute_ms, shading_ms_per_mpx, stage_costs
from .operators import store_beside
from .engine_data import engine_record
from .image import envmap_thumbnail_png
from .views import light_json
from .ladder import MC_MAX_PAIRS, exact_reference, ladder_steps

#: The independent second check of an outlier (:meth:`AngleCases.confirmation`) has this many times the GT
#: samples (and Monte Carlo pairs) of the first.
CONFIRM_SPP_FACTOR = 4
#: View zeniths of the report's Fresnel table (Schlick against exact, per material).
GRAZING_THETAS = (80.0, 85.0, 89.0, 89.9)


def gt_request(suite: Suite, case: Case, seed: int, spp: int | None = None, bsdf: dict | None = None) -> AngleRender:
    """The GT render of ``case`` (the model's ``decor_ggx`` unless ``bsdf``), at the suite's spp unless ``spp``."""
    m, env = case.material, case.envmap
    bsdf = bsdf or decor_bsdf_dict(m.base_color, m.roughness, m.metallic, m.specular)
    return AngleRender(str(env.file), env.rotation_deg, bsdf,
                       case.theta_deg, case.phi_deg, int(spp or suite.spp), suite.gt_pixels, int(seed),
                       tuple(env.lights), env.clamp_bad_pixels, env.ldr)


def _request_id(req: AngleRender) -> str:
    """What identifies a render (its cache document, as text)."""
    return json.dumps(plain(req.key_doc()), sort_keys=True)


def display_exposure_of(env, exposure_ev: float) -> float:
    """Display exposure k of a map (:class:`realtime_model.envmap.Equirect`): its solid-angle-weighted
    log-average luminance metered to the key, shifted by ``exposure_ev`` (``display.exposure_ev``)."""
    rgb = _channels(env).reshape(-1, 3)
    _, w = _envmap.texel_directions_and_weights(env.width, env.height)
    return key_exposure(rgb, np.asarray(w, np.float64), exposure_ev)


def ldr_frame_record(ldr) -> dict | None:
    """``envmaps[].ldr_frame`` of an 8-bit camera frame: the inverse tone mapping both GT and model are lit
    through (:func:`validation.io.exr.read_envmap`), or None for an HDR map."""
    if ldr is None:
        return None
    return {"bits": 8, "exposure": 1.0, **dict(zip(("itmo", "boost", "exponent", "base"), ldr))}


def precompute_stages(suite: Suite) -> tuple:
    """The precomputed stages a suite's env maps need: all of them when it has image cases (textured
    decors), else those its materials need (:func:`realtime_model.pipeline.stages_for`)."""
    if suite.images is not None:
        return _pipe.PRECOMPUTED_STAGES
    need = _pipe.stages_for(suite.materials)
    return tuple(k for k in _pipe.PRECOMPUTED_STAGES if k in need)


def _channels(env) -> np.ndarray:
    """The (H, W, 3) float64 texels of an :class:`realtime_model.envmap.Equirect`."""
    return np.stack([np.asarray(c, np.float64) for c in env.channels], -1).reshape(env.height, env.width, 3)


class AngleCases:
    """Scores the angle cases of a suite (module docstring); ``envmaps`` collects one record per env map seen."""

    def __init__(self, suite: Suite, gt_cache=None):
        self.suite = suite
        self.gt_cache = gt_cache
        self.harness = RealtimeHarness(suite.settings, store_beside(gt_cache), precompute_stages(suite),
                                       suite.engine_lut)
        self.envmaps: list = []
        self._exact_E: dict = {}
        self._display_k: dict = {}
        self._samplers: dict = {}
        self._group_of: dict = {}   # case key -> its group's cases (:meth:`plan`), until the group is rendered
        self._rendered: dict = {}   # a planned render's request -> (GTRecord, cached), until its case takes it

    def plan(self, cases) -> None:
        """The cases about to be scored: when the first case of a group (one map, one material) is scored,
        the GT of the group's cases is rendered world by world (module docstring)."""
        groups: dict = {}
        for c in cases:
            groups.setdefault((c.envmap.name, c.material.name), []).append(c)
        self._group_of = {c.key: g for g in groups.values() for c in g}

    def _requests(self, case: Case) -> list:
        """The GT renders a case needs: the model's, and its physical counterpart's if it has one."""
        m = case.material
        seed = case_seed(*self.suite.seed_key(*case.key))
        reqs = [gt_request(self.suite, case, seed)]
        spec = self.suite.physical_spec(m.name)
        if spec is not None:
            reqs.append(gt_request(self.suite, case, seed, bsdf=_phys.bsdf_dict(spec, m.base_color, m.roughness,
                                                                              m.metallic)))
        return reqs

    def _gt(self, case: Case, req: AngleRender):
        """``(GTRecord, cached)`` of ``req``, a render of ``case``: its group's, rendered world by world on the
        group's first case if the case was planned, else rendered (or read from the cache) here."""
        group = self._group_of.get(case.key)
        if group is not None:
            reqs = [r for c in group for r in self._requests(c)]
            for c in group:
                self._group_of.pop(c.key, None)
            for r, got in zip(reqs, render_world_major(self.gt_cache, reqs)):
                self._rendered[_request_id(r)] = got
        got = self._rendered.pop(_request_id(req), None)
        return got if got is not None else render_cached(self.gt_cache, req)

    @property
    def with_ldr(self) -> bool:
        """The ladder's ``ldr_capture`` step: with the ladder and ``ldr.capture``, no engine data in the suite
        (an engine's precomputation is of the map as given, not of its LDR capture) and no LDR frame among its
        maps (which is a capture already)."""
        return (self.suite.ladder and self.suite.settings.ldr.capture and not self.suite.engine_data
                and not any(e.ldr is not None for e in self.suite.envmaps))

    def display_exposure(self, env) -> float:
        """Display exposure k of an env map: its log-average luminance metered to the key."""
        if env.name not in self._display_k:
            self._display_k[env.name] = display_exposure_of(self.harness.precomputed(env).env,
                                                            self.suite.settings.display.exposure_ev)
        return self._display_k[env.name]

    def ensure_env(self, env):
        """The env map's precomputation, and on first sight its exact irradiance, sampler and record."""
        pre = self.harness.precomputed(env)
        if env.name not in self._exact_E:
            self._exact_E[env.name] = exact_irradiance_up(pre.env)
            specular = any(m.specular for m in self.suite.materials)
            self._samplers = {env.name: EnvSampler.build(pre.env)} if self.suite.exact and specular else {}
            ldr = dataclasses.asdict(self.harness.ldr_precomputed(env)[1]) if self.with_ldr else None
            self.envmaps.append(EnvmapRecord(
                env.name, str(env.file), env.rotation_deg, pre.env.width, pre.env.height, pre.seconds,
                self.display_exposure(env),
                base64.b64encode(envmap_thumbnail_png(_channels(pre.env), self.display_exposure(env),
                                                      self.suite.settings.display)).decode(),
                ldr, tuple(light_json(light) for light in env.lights), pre.stages,
                engine_record(env.engine, self.suite.engine_lut, pre.dp),
                dict(zip(("count", "most_negative", "threshold"), env.noise_clamped)) if env.noise_clamped
                else None, ldr_frame_record(env.ldr)).to_json())
        return pre

    def record(self, case: Case) -> dict:
        """GT, real-time value and errors of one case, as its results table (:meth:`case_record`'s JSON)."""
        return self.case_record(case).to_json()

    def case_record(self, case: Case) -> CaseRecord:
        """GT, real-time value and errors of one case, with its physical counterpart and ladder as the suite asks."""
        env, m = case.envmap, case.material
        pre = self.ensure_env(env)
        s = self.suite.settings
        seed = case_seed(*self.suite.seed_key(*case.key))
        gt, cached = self._gt(case, gt_request(self.suite, case, seed))
        rt = self.harness.shade(pre, m, case.theta_deg, case.phi_deg, env.lights)
        err = error_record(rt.rgb, gt.rgb, gt.stderr_luminance)
        err["display"] = display_record(rt.rgb, gt.rgb, err["gt_rel_stderr"], self.display_exposure(env),
                                        s.display.operator, s.display.white)
        # the diffuse term has an exact reference (it does not depend on the view): its share of the error
        diffuse_exact = [(1.0 - m.metallic) * c / np.pi * e for c, e in zip(m.base_color, self._exact_E[env.name])]
        err["sh_diffuse_rel"] = (float(luminance(np.subtract(rt.diffuse, diffuse_exact)) / gt.luminance)
                                 if gt.luminance > 0 else None)
        spec = self.suite.physical_spec(m.name)
        physical = self._physical(case, spec, gt, rt, seed) if spec is not None else None
        exact = self.exact(case, gt, diffuse_exact, seed) if self.suite.exact else None
        ladder = self._ladder(case, pre, gt, exact, rt) if self.suite.ladder else None
        if ladder is not None:
            err["marginal"] = marginal([st.to_json() for st in ladder])
        suspect = exact is not None and is_suspect(exact.z, (exact.confirm or {}).get("z"))
        return CaseRecord(m.name, MaterialParams(tuple(m.base_color), m.roughness, m.metallic, m.specular), env.name,
                          case.theta_deg, case.phi_deg, GTRecord.of(gt, cached), rt,
                          {"diffuse_rgb": diffuse_exact}, err, physical, ladder, exact, suspect,
                          self.footprint(case, gt) if env.lights else None, self.stages(case))

    def stages(self, case: Case) -> dict:
        """What the case ran (``stages`` of its record): the real-time model's stages
        (:func:`realtime_model.pipeline.material_stages`, and ``ldr`` where the LDR capture was scored) and
        the BSDF its GT was rendered with."""
        m = case.material
        model = list(_pipe.material_stages(m, case.envmap.lights))
        if self.with_ldr:
            model.append("ldr")
        return {"model": model, "gt_bsdf": decor_bsdf_dict(m.base_color, m.roughness, m.metallic, m.specular)["type"]}

    def exact(self, case: Case, gt, diffuse_exact, seed: int):
        """The case's exact reference (:func:`~validation.cases.ladder.exact_reference`), with an
        independent GT (:meth:`confirmation`) when its z is an outlier."""
        env = case.envmap
        ex = exact_reference(self._samplers.get(env.name), case.material, case.theta_deg, case.phi_deg, gt,
                             diffuse_exact, env.lights, seed)
        confirm = self.confirmation(case, diffuse_exact) if ex.z is not None and abs(ex.z) > Z_RESOLVED else None
        return ex if confirm is None else dataclasses.replace(ex, confirm=confirm)

    def footprint(self, case: Case, gt) -> dict:
        """What the env map's lights do across the GT's square footprint (half-side
        :data:`~validation.gt.scene.PATCH_HALF_SIZE`): the luminance of the footprint's mean minus the
        centre value the model computes (``light_bias``), its spread (max - min, ``light_spread``), and
        whether that spread is within :data:`FOOTPRINT_TOLERANCE` of the GT's standard error (``ok``)."""
        m = case.material
        wo = view_direction(case.theta_deg, case.phi_deg)
        st = footprint_light_stats(case.envmap.lights, wo, m.base_color, m.roughness, m.metallic,
                                   PATCH_HALF_SIZE, case.phi_deg, specular_lobe=m.specular)
        return {"half_size_m": PATCH_HALF_SIZE, "light_bias": float(luminance(st["mean"] - st["centre"])),
                "light_spread": st["spread_luminance"],
                "ok": bool(st["spread_luminance"] <= FOOTPRINT_TOLERANCE * gt.stderr_luminance)}

    def _ladder(self, case: Case, pre, gt, exact, rt) -> tuple:
        """The case's approximation ladder, from its exact reference."""
        env, m = case.envmap, case.material
        rt_ldr = None
        if self.with_ldr:
            rt_ldr = self.harness.shade(self.harness.ldr_precomputed(env)[0], m, case.theta_deg, case.phi_deg,
                                        env.lights)
        return tuple(ladder_steps(pre, m, case.theta_deg, case.phi_deg, gt, exact, rt, rt_ldr))

    def _physical(self, case: Case, spec, gt, rt, seed: int) -> dict:
        """GT of the physical counterpart (same seed as the model's GT), and the model error against it.

        ``model_error`` is the model under exact lighting (its GT) against physics; ``total_error``
        the real-time value against physics. z uses the two GTs' standard errors as if independent
        (they share the seed, so the true noise of the difference is smaller: z is conservative).
        """
        m = case.material
        bsdf = _phys.bsdf_dict(spec, m.base_color, m.roughness, m.metallic)
        g, cached = self._gt(case, gt_request(self.suite, case, seed, bsdf=bsdf))
        y = g.luminance
        se = float(np.hypot(gt.stderr_luminance, g.stderr_luminance))
        rec = {"bsdf": bsdf["type"], "spec": dataclasses.asdict(spec),
               "gt": {"rgb": g.rgb, "stderr": g.stderr, "luminance": y, "stderr_luminance": g.stderr_luminance,
                      "seconds": g.seconds, "cached": cached},
               "model_error": {"rel": (gt.luminance - y) / y if y > 0 else None,
                               "z": (gt.luminance - y) / se if se > 0 else None},
               "total_error": {"rel": (float(luminance(rt.rgb)) - y) / y if y > 0 else None}}
        eta = k = None
        if spec.has_conductor:
            eta, k = _phys.conductor_ior(spec)
            rec["conductor_rgb"] = {"eta": [float(x) for x in eta], "k": [float(x) for x in k]}
        rec["causes"] = model_error_causes(math.cos(math.radians(case.theta_deg)), rt.diffuse, rt.specular,
                                           m.base_color, m.metallic, y, spec.ior, eta, k)
        rec["fresnel_grazing"] = grazing_fresnel_table([math.cos(math.radians(t)) for t in GRAZING_THETAS],
                                                       m.base_color, m.metallic, spec.ior, eta, k)
        return rec

    def confirmation(self, case: Case, diffuse_exact) -> dict:
        """The check of a case whose exact reference is beyond Z_RESOLVED, done again independently: a GT with
        its own seed and :data:`CONFIRM_SPP_FACTOR` times the samples, against an exact reference with its
        own Monte Carlo seed.

        Among hundreds of cases a few |z| > 3 are expected from noise alone (0.27 % each); a convention
        or estimator bug shows up again in an independent check, noise does not. Both sides are drawn
        again, so that an outlier of either first estimate cannot carry over; and with more samples, as
        the heavy tails of small, very bright lights (a street lamp at night) make a render's standard
        error itself noisy and skewed (fewer rare hits than average: a low mean *and* a small error),
        which more samples even out while a bias stays. The check is recorded beside the first
        (``exact.confirm``), never in its place. A case whose second check is an outlier too is
        GT-suspect (:func:`validation.analysis.gt_check.is_suspect`).
        """
        env = case.envmap
        seed = case_seed("confirm", *self.suite.seed_key(*case.key))
        g, _ = render_cached(self.gt_cache, gt_request(self.suite, case, seed, spp=CONFIRM_SPP_FACTOR * self.suite.spp))
        ex = exact_reference(self._samplers.get(env.name), case.material, case.theta_deg, case.phi_deg, g,
                             diffuse_exact, env.lights, seed, max_pairs=CONFIRM_SPP_FACTOR * MC_MAX_PAIRS)
        return {"seed": seed, "spp": int(g.spp), "gt_luminance": g.luminance, "gt_stderr_luminance": g.stderr_luminance,
                "exact_luminance": float(luminance(ex.rgb)), "exact_stderr_luminance": float(luminance(ex.stderr)),
                "pairs": ex.pairs, "z": ex.z}

    def stage_costs(self) -> dict:
        """What each stage the suite runs costs (:func:`validation.cases.harness.stage_costs`), measured on its
        first env map with lights (its last one if none has lights)."""
        envs = self.suite.envmaps
        env = next((e for e in envs if e.lights), envs[-1])
        return stage_costs(self.harness.precomputed(env), env.lights)

    def cost(self, case: Case) -> dict:
        """The measured cost of the real-time model on a case's env map: precompute and shading 1 Mpx (ms)."""
        pre = self.harness.precomputed(case.envmap)
        pre_ms = precompute_ms(pre)
        shade = shading_ms_per_mpx(pre, case.material)
        return {"precompute_ms": float(pre_ms), "shade_ms_per_mpx": shade, "frame_ms": float(pre_ms + shade)}
