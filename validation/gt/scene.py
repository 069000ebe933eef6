r"""Ground truth: Mitsuba 3 renders of one angle case, reduced to a mean radiance and its standard error.

Scene of an angle case (world Z up, see ``docs/conventions.md``):

- the decor: a 20 x 20 ``rectangle`` in the plane z = 0, normal +Z, with the
  ``decor_ggx`` BSDF (:mod:`validation.gt.decor_ggx`) or any Mitsuba BSDF dict;
- the room: Mitsuba's ``envmap`` with
  ``to_world = rotate_z(rotation_deg) @ rotate([1, 0, 0], 90)``;
- the eye: an ``orthographic`` camera looking at the origin from the view
  direction :math:`\omega_o(\theta_o, \phi_o)` with a ``pixels x pixels``
  film, ``box`` reconstruction filter and the ``independent`` sampler. Its
  film is :math:`2a \times 2a\cos\theta_o` (:data:`PATCH_HALF_SIZE` a), the
  short side along the tilt axis, so that its footprint on the table is the
  square :math:`2a \times 2a` around the patch centre at every
  :math:`\theta_o` up to 89.9 degrees (an unscaled film would see a strip
  :math:`2a/\cos\theta_o` long); the camera sits :data:`CAMERA_DISTANCE` from
  the patch, close enough that float32 ray origins stay well inside the
  footprint at grazing views;
- the integrator: ``direct`` (emitter + BSDF sampling with MIS). For a lone
  convex plane under distant light this is exact: no light path has more than
  one bounce.

The material is uniform and the map distant, so every pixel has the same
expectation under the map alone; a punctual light at finite distance varies
across the footprint, which is why the footprint is kept a small square
(:func:`validation.reference.lights.footprint_light_stats` measures what is
left: the footprint's mean against the centre value the model computes). With
a box filter and independent sampling the pixels are independent estimates of
the footprint's mean radiance. The GT is their mean,

.. math:: \hat L = \frac1P\sum_p L_p, \qquad \mathrm{SE}(\hat L) = \frac{s_L}{\sqrt P}

with :math:`s_L` the sample standard deviation over the P pixels, per
channel and for the Rec.709 luminance.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from realtime_model.pipeline import view_direction
from realtime_model.tone_mapping import luminance

from ..io.files import file_digest
from ..records.angle import GTRecord
from .cache import plain, through
from . import passes
from .plugins import load, load_scene
from .variant import mi

#: Film side of a GT render, in pixels (where a suite gives none): P = GT_PIXELS**2 independent estimates.
from ..config.specs import GT_PIXELS  # noqa: E402  (one definition, with the suite's other defaults)
#: Half-side of the GT's square footprint on the table, in metres (the plane is 20 x 20 m): 1 um, so that a
#: light 0.2 m away changes the radiance of a matte finish across it by ~3e-5 of its value (max - min), and
#: the footprint's mean differs from the centre value by ~1e-11 (module docstring).
PATCH_HALF_SIZE = 1e-6
#: Distance of the GT camera from the patch centre along the view, in metres: float32 ray origins are then
#: resolved to ~5e-10 m across the view, ~3e-7 m on the table at 89.9 degrees (x 1/cos theta).
CAMERA_DISTANCE = 0.005


_BITMAPS: dict = {}


def env_bitmap(path, clamp_bad_pixels: bool = False, ldr: tuple | None = None) -> "mi.Bitmap":
    """The env map as decorval reads it (:func:`validation.io.exr.read_envmap`; an LDR frame through the model's
    inverse tone mapping ``ldr``), as a Mitsuba Bitmap (cached)."""
    key = (str(path), bool(clamp_bad_pixels), ldr)
    if key not in _BITMAPS:
        from ..io.exr import read_envmap
        if len(_BITMAPS) > 8:
            _BITMAPS.clear()
        _BITMAPS[key] = mi.Bitmap(read_envmap(path, clamp_bad_pixels, ldr=ldr))
    return _BITMAPS[key]


def envmap_dict(path: str, rotation_deg: float = 0.0, clamp_bad_pixels: bool = False, ldr: tuple | None = None) -> dict:
    """Mitsuba ``envmap`` emitter placed by the project's convention, fed the same array as the real-time side."""
    T = mi.ScalarTransform4f
    return {"type": "envmap", "bitmap": env_bitmap(path, clamp_bad_pixels, ldr),
            "to_world": T().rotate([0, 0, 1], rotation_deg) @ T().rotate([1, 0, 0], 90)}


def decor_bsdf_dict(base_color, roughness, metallic, specular_lobe: bool = True) -> dict:
    """The model's material as a ``decor_ggx`` BSDF dict; a Lambertian one (no ``specular_lobe``) as Mitsuba's
    built-in ``diffuse``, which is the same BRDF c / pi exactly, and cheaper to sample and evaluate."""
    if not specular_lobe:
        if metallic != 0.0:
            raise ValueError(f"a material without a specular lobe is Lambertian: metallic must be 0, got {metallic}")
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": [float(c) for c in base_color]}}
    return {"type": "decor_ggx", "base_color": {"type": "rgb", "value": [float(c) for c in base_color]},
            "roughness": float(roughness), "metallic": float(metallic)}


def sensor_dict(theta_deg: float, phi_deg: float, spp: int, pixels: int = GT_PIXELS, seed: int = 0) -> dict:
    """Orthographic camera whose footprint on the table is the square of half-side :data:`PATCH_HALF_SIZE`
    around the origin, seen from (theta, phi): the film's y axis (the tilt axis: ``up`` projects onto it) is
    scaled by cos(theta), which undoes the 1/cos(theta) stretch of its projection onto the table."""
    if not 0.0 <= theta_deg < 90.0:
        raise ValueError(f"theta_deg must be in [0, 90), got {theta_deg}")
    T = mi.ScalarTransform4f
    d = view_direction(theta_deg, phi_deg)
    origin = [CAMERA_DISTANCE * float(x) for x in d]
    up = [0.0, 0.0, 1.0] if theta_deg > 1.0 else [-math.cos(math.radians(phi_deg)), -math.sin(math.radians(phi_deg)), 0.0]
    a = PATCH_HALF_SIZE
    # the film's lower edge is cos(theta) (D - a sin(theta)) above the table: keep it well above
    if CAMERA_DISTANCE < 10.0 * a:
        raise ValueError(f"GT camera {CAMERA_DISTANCE} m from the patch is too close for a footprint of half-side {a} m")
    return {
        "type": "orthographic",
        "near_clip": 0.01 * CAMERA_DISTANCE,
        "far_clip": 10.0 * CAMERA_DISTANCE,
        "to_world": T().look_at(origin=origin, target=[0, 0, 0], up=up) @ T().scale([a, a * float(d[2]), 1.0]),
        "film": {"type": "hdrfilm", "width": pixels, "height": pixels, "rfilter": {"type": "box"},
                 "pixel_format": "rgb", "component_format": "float32"},
        "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)},
    }


def gt_settings(pixels: int) -> dict:
    """How an angle case's GT is rendered, for ``results.json``: the integrator, film, sampler, BSDF and
    the camera, with the footprint it sees on the table (a square of side ``footprint_m`` metres at every
    theta; ``patch_half_size`` is half of it)."""
    return {"integrator": "direct", "pixels": int(pixels), "sampler": "independent", "bsdf": "decor_ggx",
            "patch_half_size": PATCH_HALF_SIZE, "footprint_m": 2.0 * PATCH_HALF_SIZE,
            "camera": (f"orthographic at {CAMERA_DISTANCE:g} m, film {2 * PATCH_HALF_SIZE:g} m x "
                       f"{2 * PATCH_HALF_SIZE:g} m cos(theta) (short side along the tilt): a "
                       f"{2 * PATCH_HALF_SIZE:g} m square on the table at every theta")}


def case_seed(*key) -> int:
    """Deterministic 31-bit seed of a case, from its identifying values."""
    h = hashlib.sha256(repr(key).encode()).digest()
    return int.from_bytes(h[:4], "little") & 0x7FFFFFFF


def light_dict(light) -> dict:
    """Mitsuba ``point`` or ``spot`` emitter of a :mod:`realtime_model.lights` light."""
    from realtime_model.lights import SpotLight
    T = mi.ScalarTransform4f
    I = {"type": "rgb", "value": [float(x) for x in light.intensity]}
    if isinstance(light, SpotLight):
        d = {"type": "spot", "intensity": I, "cutoff_angle": float(light.cutoff_angle),
             "to_world": T().look_at(origin=[float(x) for x in light.position],
                                     target=[float(x) for x in light.target],
                                     up=[0, 1, 0] if abs(light.position[0] - light.target[0]) +
                                     abs(light.position[1] - light.target[1]) < 1e-9 else [0, 0, 1])}
        if light.beam_width is not None:
            d["beam_width"] = float(light.beam_width)
        return d
    return {"type": "point", "position": [float(x) for x in light.position], "intensity": I}


def world_dict(emitter: dict, bsdf: dict, lights=()) -> dict:
    """An angle case's scene without its camera: the direct integrator, the env map, the decor plane and
    the punctual ``lights`` (what :func:`loaded_world` reuses across views)."""
    T = mi.ScalarTransform4f
    scene = {
        "type": "scene",
        "integrator": {"type": "direct"},
        "emitter": emitter,
        "decor": {"type": "rectangle", "to_world": T().scale([10.0, 10.0, 1.0]), "bsdf": bsdf},
    }
    for i, light in enumerate(lights):
        scene[f"light_{i}"] = light_dict(light)
    return scene


def scene_dict(emitter: dict, bsdf: dict, theta_deg: float, phi_deg: float, spp: int,
               pixels: int = GT_PIXELS, seed: int = 0, lights=()) -> dict:
    """The whole scene of an angle case: :func:`world_dict` and its camera (:func:`sensor_dict`)."""
    return {**world_dict(emitter, bsdf, lights), "sensor": sensor_dict(theta_deg, phi_deg, spp, pixels, seed)}


#: Loaded scenes kept for reuse (env map x BSDF x lights): between the views of a material only the camera
#: changes. One at a time: every Mitsuba object alive is in the virtual calls of every kernel traced while it
#: lives, so a second live world puts its BSDF into the first one's kernels, and makes their hashes depend
#: on what else is loaded (a kernel compiled per material, and none found again in drjit's disk cache).
#: Alone, a world's kernel is its structure's: one serves every material of a BSDF type under every map
#: (:func:`render_world_major` orders renders so).
WORLD_CACHE_SIZE = 1
_WORLDS: dict = {}


def clear_worlds() -> None:
    """Forget the loaded worlds (a run starts with none, so nothing carries over between runs of a process;
    the image cases start with none, so that their kernels hold their own scenes only)."""
    _WORLDS.clear()


def loaded_world(emitter: dict, bsdf: dict, lights=(), key=None):
    """:func:`world_dict` loaded, or the scene loaded before under ``key`` (None: always load).

    Reusing it skips the scene's load and the env map emitter's sampling distribution, about a fifth of
    a 1024-spp render. A render through a loaded world and a separately loaded camera
    (``mi.render(scene, sensor=...)``) is the same to the bit as one of the whole scene
    (``tests/validation/gt/test_scene.py``)."""
    if key is None:
        return load_scene(world_dict(emitter, bsdf, lights))
    if key not in _WORLDS:
        while len(_WORLDS) >= WORLD_CACHE_SIZE:
            _WORLDS.pop(next(iter(_WORLDS)))
        _WORLDS[key] = load_scene(world_dict(emitter, bsdf, lights))
    else:
        _WORLDS[key] = _WORLDS.pop(key)  # most recently used last
    return _WORLDS[key]


def reduce_image(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(mean RGB, SE RGB, mean Y, SE Y) over the pixels of an (H, W, 3) image."""
    px = img.reshape(-1, 3).astype(np.float64)
    P = px.shape[0]
    y = luminance(px)
    return (px.mean(axis=0), px.std(axis=0, ddof=1) / math.sqrt(P),
            float(y.mean()), float(y.std(ddof=1) / math.sqrt(P)))


def render_case(emitter: dict, bsdf: dict, theta_deg: float, phi_deg: float, spp: int,
                pixels: int = GT_PIXELS, seed: int = 0, lights=(), world_key=None) -> GTRecord:
    """Render one angle case (env map plus optional punctual ``lights``) and reduce it (module docstring).

    ``world_key``: reuse the scene loaded under that key (:func:`loaded_world`); only the camera is loaded."""
    t0 = time.perf_counter()
    scene = loaded_world(emitter, bsdf, lights, world_key)
    sensor = load(sensor_dict(theta_deg, phi_deg, spp, pixels, seed))
    img = passes.render(scene, spp, seed, sensor=sensor)
    if not np.all(np.isfinite(img)):
        raise FloatingPointError(f"GT render has non-finite pixels at theta={theta_deg}, phi={phi_deg}")
    mean, se, y, se_y = reduce_image(img)
    return GTRecord(tuple(float(v) for v in mean), tuple(float(v) for v in se), y, se_y, int(spp), pixels * pixels,
                    time.perf_counter() - t0, int(seed), cached=False)


@dataclass(frozen=True)
class AngleRender:
    """Everything that determines the GT of an angle case, as plain data (cached by content, shippable).

    ``envmap`` is the map's file (its bytes are keyed, not its path); ``bsdf`` a Mitsuba BSDF dict of
    plain values (:func:`decor_bsdf_dict`, :func:`validation.gt.physical.bsdf_dict`).
    """

    envmap: str
    rotation_deg: float
    bsdf: dict
    theta_deg: float
    phi_deg: float
    spp: int
    pixels: int
    seed: int
    lights: tuple = ()
    clamp_bad_pixels: bool = field(default=False)
    ldr: tuple | None = None  # an LDR frame's inverse tone mapping (validation.io.exr.read_envmap), or None

    def key_doc(self) -> dict:
        """The cache document of this render (:func:`validation.gt.cache.through`)."""
        doc = {"kind": "angle", "envmap": file_digest(self.envmap), "rotation_deg": float(self.rotation_deg),
               "clamp_bad_pixels": bool(self.clamp_bad_pixels), "bsdf": self.bsdf,
               "theta_deg": float(self.theta_deg), "phi_deg": float(self.phi_deg), "spp": int(self.spp),
               "pixels": int(self.pixels), "seed": int(self.seed), "lights": list(self.lights)}
        if self.ldr is not None:
            doc["ldr"] = list(self.ldr)
        return doc

    def render(self) -> GTRecord:
        """Render it (:func:`render_case`)."""
        return render_case(envmap_dict(self.envmap, self.rotation_deg, self.clamp_bad_pixels, self.ldr), self.bsdf,
                           self.theta_deg, self.phi_deg, self.spp, self.pixels, self.seed, self.lights,
                           self.world_key())

    def world_key(self) -> str:
        """What determines the loaded world (:func:`loaded_world`): the map's bytes, rotation and clamping, the
        BSDF and the Mitsuba dicts of the lights as they are made now; the camera and seed are not in it."""
        doc = {k: v for k, v in self.key_doc().items() if k not in ("theta_deg", "phi_deg", "spp", "pixels", "seed")}
        doc["lights"] = [repr(light_dict(light)) for light in self.lights]
        return json.dumps(plain(doc), sort_keys=True)


def render_cached(cache, req: AngleRender):
    """``req`` rendered through the GT cache ``cache`` (None: always render); ``(GTRecord, cached)``."""
    return through(cache, req.key_doc(), req.render, GTRecord)


def render_world_major(cache, requests) -> list:
    """``[render_cached(cache, r) for r in requests]``, rendered world by world: the requests of one world
    (:meth:`AngleRender.world_key`) one after the other, in the order their worlds first appear, so that each
    world is loaded once and alone (:data:`WORLD_CACHE_SIZE`). Each result is what a render on its own gives,
    to the bit: a world's renders depend on their camera and seed only."""
    requests = list(requests)
    order = {}
    for i, r in enumerate(requests):
        order.setdefault(r.world_key(), []).append(i)
    out = [None] * len(requests)
    for indices in order.values():
        for i in indices:
            out[i] = render_cached(cache, requests[i])
    return out
