r"""Mitsuba integrator ``decor_rt``: the real-time shader, rendered through the GT's own sensor and film.

For an image case both sides render the same pixels with the same sensor,
film, reconstruction filter, sampler and seed, so their difference is shading
only. Per camera sample this integrator

1. intersects the primary ray with the scene (the decor rectangle);
2. reads the decor's maps with the *same* Mitsuba textures the GT's
   ``decor_ggx`` BSDF uses (base colour, roughness, metallic, normal map), and
   builds the shading normal with :func:`validation.gt.decor_ggx.perturbed_frame`;
3. calls :func:`realtime_model.pipeline.shade_terms` at the hit point (SH
   irradiance, filtered importance sampling of the dual-paraboloid mips, split
   sum, analytic lights);
4. returns the environment's radiance where the ray misses the decor, as the
   GT does.

The textures and the precomputation are attached after loading with
:func:`attach` (a Mitsuba property cannot hold Python objects).
"""
from __future__ import annotations

import drjit as dr

from realtime_model import pipeline as _pipe

from .decor_ggx import perturbed_frame
from .variant import mi

PLUGIN_NAME = "decor_rt"


class RealtimeIntegrator(mi.SamplingIntegrator):
    """See module docstring."""

    def __init__(self, props):
        mi.SamplingIntegrator.__init__(self, props)
        self.pre = None
        self.textures = None
        self.lights = ()

    def attach(self, pre: _pipe.Precomputed, textures: dict, lights=()) -> None:
        """``textures``: Mitsuba textures ``base_color``, ``roughness``, ``metallic`` and optionally ``normal_map``."""
        self.pre, self.textures, self.lights = pre, textures, tuple(lights)

    def sample(self, scene, sampler, ray, medium=None, active=True):
        if self.pre is None:
            raise RuntimeError("decor_rt: attach() the precomputation and textures before rendering")
        si = scene.ray_intersect(mi.Ray3f(ray), active)
        hit = active & si.is_valid()
        tx = self.textures
        c = tx["base_color"].eval(si, hit)
        r = tx["roughness"].eval_1(si, hit)
        m = tx["metallic"].eval_1(si, hit)
        if tx.get("normal_map") is not None:
            _, _, n_local = perturbed_frame(tx["normal_map"].eval(si, hit))
            n = si.sh_frame.to_world(n_local)
        else:
            n = si.sh_frame.n
        wo = -mi.Vector3f(ray.d)
        t = _pipe.shade_terms(self.pre, n, wo, c, r, m, self.lights, si.p)
        L = mi.Color3f(t["diffuse"] + t["specular"] + t["lights"])
        L = dr.select(hit & (dr.dot(wo, si.n) > 0), L, 0.0)
        env = scene.environment()
        bg = env.eval(si, active & ~hit) if env is not None else mi.Color3f(0.0)
        return dr.select(hit, L, bg), active, []

    def aov_names(self):
        return []

    def to_string(self):
        return "RealtimeIntegrator[decor_rt]"


def register() -> None:
    """Register ``decor_rt`` with Mitsuba (:func:`validation.gt.plugins.register` calls it)."""
    mi.register_integrator(PLUGIN_NAME, lambda props: RealtimeIntegrator(props))
