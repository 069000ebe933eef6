r"""The scene of an image case, rendered by GT and by the real-time shader through the same sensor.

An image case is a decor (:class:`validation.io.maps.DecorMaps`) covering the table's display
rectangle, an environment (map and lights) and a tracked eye (with the flashlight, if any). Both
sides render the same scene description with the same Kooima sensor (:mod:`.sensors`), box-filtered
film, independent sampler and seed:

- GT: Mitsuba's ``direct`` integrator inside ``moment`` (per-pixel second moments give each pixel's
  standard error, :math:`\sigma^2 = (m_2 - m_1^2)/(n-1)`) on the textured ``decor_ggx`` BSDF;
- real-time: the ``decor_rt`` integrator (:mod:`.decor_rt`).

Physical counterpart (:func:`physical_bsdf_dict`): the same maps on Mitsuba's ``principled`` BSDF
with metallic 0 (exact dielectric Fresnel of index 1.5, the model's F0 = 0.04, and a Disney diffuse)
wherever the decor is not metal, blended (weight: the metallic map) with ``roughconductor`` of the
decor's measured conductor, all inside Mitsuba's ``normalmap`` with the decor's normal map (its frame
is the one of :func:`validation.gt.decor_ggx.perturbed_frame` on the table, whose dp/du is +X).

:class:`ImageRender` is everything that determines a GT image, as plain data: it is the GT cache's
key (:meth:`ImageRender.key_doc`) and what :func:`render_gt` renders.
"""
from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass

import numpy as np

from realtime_model.microfacet import ALPHA_MIN
from realtime_model.off_axis import Screen

from ..io.files import file_digest
from ..io.maps import DecorMaps
from .cache import through
from .scene import envmap_dict, light_dict
from .sensors import sensor_dict
from . import passes
from .plugins import load, load_scene
from .variant import mi

#: The textures of the model's ``decor_ggx`` (``alpha`` is there for the physical counterpart).
MODEL_TEXTURES = ("base_color", "roughness", "metallic", "normal_map")


@dataclass(frozen=True)
class ImageRender:
    """One image of a decor on the table, seen from ``eye``, lit by the env map and ``lights``.

    ``physical``: the physical counterpart (:func:`physical_bsdf_dict`, metal ``conductor``) instead of
    the model's ``decor_ggx``.
    """

    decor: DecorMaps
    envmap: str
    rotation_deg: float
    lights: tuple
    eye: tuple
    screen: Screen
    width_px: int
    spp: int
    seed: int
    physical: bool = False
    conductor: str | None = None
    clamp_bad_pixels: bool = False
    ldr: tuple | None = None  # an LDR frame's inverse tone mapping, or None

    def key_doc(self) -> dict:
        """The cache document: the maps' bytes, the table, the eye and lights, the BSDF, spp, film, seed."""
        h = hashlib.sha256()
        for a in (self.decor.base_color, self.decor.roughness, self.decor.metallic, self.decor.normal):
            h.update(np.ascontiguousarray(a, np.float32).tobytes())
        s = self.screen
        return {"kind": "image", "decor": h.hexdigest(), **({"normal_map": False} if self.decor.flat else {}),
                "repeat": list(self.decor.repeat_m),
                "envmap": file_digest(self.envmap), "rotation_deg": float(self.rotation_deg),
                "clamp_bad_pixels": bool(self.clamp_bad_pixels), "lights": list(self.lights),
                "screen": [list(map(float, p)) for p in (s.pa, s.pb, s.pc)], "eye": list(map(float, self.eye)),
                "bsdf": f"physical:{self.conductor}" if self.physical else "model", "spp": int(self.spp),
                "width": int(self.width_px), "seed": int(self.seed), **({"ldr": list(self.ldr)} if self.ldr else {})}

    def with_seed(self, seed: int) -> "ImageRender":
        return dataclasses.replace(self, seed=int(seed))

    def as_physical(self) -> "ImageRender":
        return dataclasses.replace(self, physical=True)


def texture_dicts(maps: DecorMaps, table_size) -> dict:
    """Mitsuba ``bitmap`` textures of the maps, repeated over the table (u along +X, v along +Y).

    ``alpha`` (GGX alpha = max(roughness^2, ALPHA_MIN), per texel) is there for the physical counterpart.
    A flat decor (:attr:`validation.io.maps.DecorMaps.flat`) has no ``normal_map``: both sides then shade
    at the surface's normal, and the physical counterpart is not wrapped in Mitsuba's ``normalmap``.
    """
    T = mi.ScalarTransform4f
    uv = T().scale([table_size[0] / maps.repeat_m[0], table_size[1] / maps.repeat_m[1], 1.0])

    def tex(a):
        a = np.ascontiguousarray(a if a.ndim == 3 else a[..., None], np.float32)
        return {"type": "bitmap", "bitmap": mi.Bitmap(a), "raw": True, "filter_type": "bilinear",
                "wrap_mode": "repeat", "to_uv": uv}
    out = {"base_color": tex(maps.base_color), "roughness": tex(maps.roughness), "metallic": tex(maps.metallic),
           "alpha": tex(np.maximum(maps.roughness.astype(np.float64) ** 2, ALPHA_MIN))}
    if not maps.flat:
        out["normal_map"] = tex((maps.normal + 1.0) * 0.5)
    return out


def scene_dict(r: ImageRender, integrator: dict, textures: dict, bsdf: dict | None = None) -> dict:
    """The scene of an image; ``bsdf`` defaults to the model's ``decor_ggx`` on ``textures``."""
    screen = r.screen
    vr, vu, vn = screen.basis()
    w, h = screen.size
    c = (np.asarray(screen.pa) + screen.pd) * 0.5
    to_world = np.eye(4)
    to_world[:3, 0], to_world[:3, 1], to_world[:3, 2], to_world[:3, 3] = vr * w / 2, vu * h / 2, vn, c
    scene = {"type": "scene", "integrator": integrator,
             "sensor": sensor_dict(screen, r.eye, r.width_px, r.spp, r.seed),
             "emitter": envmap_dict(r.envmap, r.rotation_deg, r.clamp_bad_pixels, r.ldr),
             "decor": {"type": "rectangle", "to_world": mi.ScalarTransform4f(to_world),
                       "bsdf": bsdf or {"type": "decor_ggx",
                                        **{k: textures[k] for k in MODEL_TEXTURES if k in textures}}}}
    for i, light in enumerate(r.lights):
        scene[f"light_{i}"] = light_dict(light)
    return scene


def physical_bsdf_dict(textures: dict, conductor: str | None, metallic_max: float) -> dict:
    """The physical counterpart of a decor (module docstring) on its Mitsuba texture dicts."""
    dielectric = {"type": "principled", "base_color": textures["base_color"], "roughness": textures["roughness"],
                  "metallic": 0.0, "specular": 0.5, "spec_tint": 0.0}
    inner = dielectric
    if metallic_max > 0.0:
        if conductor is None:
            raise ValueError("a decor with metal needs a conductor for its physical counterpart")
        metal = {"type": "roughconductor", "distribution": "ggx", "material": conductor, "alpha": textures["alpha"]}
        inner = {"type": "blendbsdf", "weight": textures["metallic"], "bsdf_0": dielectric, "bsdf_1": metal}
    if "normal_map" not in textures:
        return inner
    return {"type": "normalmap", "normalmap": textures["normal_map"], "bsdf": inner}


def render_gt(r: ImageRender) -> dict:
    """GT image ``gt`` (H, W, 3) and the per-pixel standard error of its luminance ``gt_stderr`` (H, W)."""
    tex = texture_dicts(r.decor, r.screen.size)
    bsdf = physical_bsdf_dict(tex, r.conductor, float(r.decor.metallic.max())) if r.physical else None
    scene = load_scene(scene_dict(r, {"type": "moment", "nested": {"type": "direct"}}, tex, bsdf))
    img = np.asarray(passes.render(scene, r.spp, r.seed), np.float64)
    m1, m2 = img[..., 4], img[..., 7]  # nested.Y and m2_nested.Y (XYZ; Y is Rec.709 luminance)
    var = np.maximum(m2 - m1 * m1, 0.0) / max(int(r.spp) - 1, 1)
    return {"gt": img[..., :3], "gt_stderr": np.sqrt(var)}


def render_gt_cached(cache, r: ImageRender):
    """:func:`render_gt` through the GT cache (None: always render); ``(arrays, cached)``."""
    return through(cache, r.key_doc(), lambda: render_gt(r))


def render_rt(r: ImageRender, pre) -> np.ndarray:
    """The real-time shader's image, through the same sensor, film and samples as :func:`render_gt`."""
    tex = texture_dicts(r.decor, r.screen.size)
    scene = load_scene(scene_dict(r, {"type": "decor_rt"}, tex))
    scene.integrator().attach(pre, {k: load(tex[k]) for k in MODEL_TEXTURES if k in tex}, r.lights)
    return np.asarray(passes.render(scene, r.spp, r.seed), np.float64)[..., :3]
