r"""The real-time shader, composed from its stages, with every knob in one settings record.

Outgoing radiance towards the viewer ``wo`` at a point of the decor plane
(normal n = +Z, world frame Z up):

.. math::

    L_o = \underbrace{(1-m)\frac{c}{\pi}\,E(n)}_{\text{SH irradiance}}
        + \underbrace{\tilde L(R, r)\,\big(F_0\,A(n\cdot v, r) + B(n\cdot v, r)\big)}_{\text{split sum}}
        + \sum_{\text{lights}} L_{o,\text{light}}

with :math:`E(n)` from the 4x4 matrix form of the order-3 SH projection
(:mod:`.sh_irradiance`), :math:`\tilde L` the first sum around
:math:`R = 2(n\cdot v)n - v` -- by filtered importance sampling of the
dual-paraboloid mip chain per pixel (``specular.method = "fis_dp"``, :mod:`.split_sum`)
or looked up in the chain prefiltered once per frame (``"prefiltered"``,
:mod:`.prefiltered`) -- and (A, B) from the 2D BRDF LUT. ``r`` is the perceptual roughness.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import dp_resampling as _dpr
from . import dual_paraboloid as _dp
from . import envmap as _envmap
from . import importance_sampling as _is
from . import lights as _lights
from . import prefiltered as _pf
from . import sh_irradiance as _sh
from . import split_sum as _ss
from ._dr import Array3f, Float, dr, opaque
from .microfacet import base_color_to_F0, diffuse
from .settings import RealtimeSettings  # noqa: F401  (re-exported: the knobs live there)


@dataclass(frozen=True)
class Material:
    """A uniform metalness-roughness material; ``base_color`` is linear Rec.709 RGB."""

    name: str
    base_color: tuple
    roughness: float
    metallic: float
    #: False: no specular lobe, a Lambertian material (glTF ``KHR_materials_specular`` with
    #: ``specularFactor`` 0); it needs metallic 0.
    specular: bool = True


#: The stages of the shader, in order: the SH irradiance (projection per map, evaluation per pixel),
#: the dual paraboloid (operator and mips per map, filtered importance sampling per pixel), the BRDF
#: LUT (built once, looked up per pixel) and the punctual lights (per pixel only).
STAGES = ("sh", "dual_paraboloid", "lut", "lights")
#: The stages with a per-map (or, for the LUT, once per settings) precomputation.
PRECOMPUTED_STAGES = ("sh", "dual_paraboloid", "lut")


def material_stages(material: Material, lights=()) -> tuple:
    """The stages that shading ``material`` needs (a subset of :data:`STAGES`, in its order).

    The diffuse lobe (1 - m) c / pi needs the SH irradiance unless the material is a pure metal; the
    specular lobe needs the dual paraboloid and the LUT unless the material has none
    (``specular = False``); ``lights`` need the light code. A stage left out would add exactly zero."""
    need = {"sh": float(material.metallic) < 1.0, "dual_paraboloid": bool(material.specular),
            "lut": bool(material.specular), "lights": bool(lights)}
    return tuple(k for k in STAGES if need[k])


def stages_for(materials, lights=()) -> tuple:
    """The union of :func:`material_stages` over ``materials`` (what one map's precomputation must serve)."""
    got = set()
    for m in materials:
        got.update(material_stages(m, lights))
    return tuple(k for k in STAGES if k in got)


@dataclass
class Precomputed:
    """Everything the shader precomputes per environment map (and the LUT, once).

    ``stages``: the stages of :data:`PRECOMPUTED_STAGES` that were computed; the fields of the others
    are None (``sh_coeffs``, ``irradiance_sh`` and ``irradiance_matrices`` for ``sh``; ``dp``; ``lut``).
    ``prefiltered``: with ``specular.method = "prefiltered"``, the chain prefiltered from ``dp``
    (:class:`realtime_model.prefiltered.PrefilteredChain`, part of the ``dual_paraboloid`` stage), else None."""

    env: _envmap.Equirect
    sh_coeffs: np.ndarray | None  # (order^2, 3) L_lm
    irradiance_sh: np.ndarray | None  # (order^2, 3) E_lm = w_l A_l L_lm
    irradiance_matrices: np.ndarray | None  # (3, 4, 4) for order 3, else None
    dp: _dp.DualParaboloid | None
    lut: np.ndarray | None
    settings: RealtimeSettings
    seconds: dict = field(default_factory=dict)
    stages: tuple = PRECOMPUTED_STAGES
    prefiltered: object = None

    def require(self, stage: str) -> None:
        """Raise ValueError unless ``stage`` was precomputed."""
        if stage not in self.stages:
            raise ValueError(f"the shading needs the {stage!r} stage, which this precomputation left out "
                             f"(it computed {', '.join(self.stages) or 'nothing'})")


def build_lut(settings: RealtimeSettings) -> np.ndarray:
    """The BRDF LUT as the shader stores it (built, then quantised to ``lut.precision``)."""
    lut = _ss.brdf_lut(settings.lut.size, settings.lut.samples, settings.lut.g_term)
    return _ss.quantize_lut(lut, settings.lut.precision)


def precompute(env: _envmap.Equirect, settings: RealtimeSettings = RealtimeSettings(),
               lut: np.ndarray | None = None, operators=None, stages=PRECOMPUTED_STAGES) -> Precomputed:
    """SH projection (and the 4x4 matrices at order 3), dual-paraboloid mips, and (unless given) the LUT.

    ``stages``: which of :data:`PRECOMPUTED_STAGES` to compute (:func:`stages_for` gives what a set of
    materials needs); the others are left out, and their ``seconds`` are 0.

    Level 0 of the dual paraboloid is the precomputed resampling operator applied to the map
    (:mod:`realtime_model.dp_resampling`; :func:`realtime_model.dual_paraboloid.build` is its
    lookup-by-lookup reference). The operator is made once per map size and settings (kept in memory,
    and by ``operators``, a store with ``load(key)`` and ``save(op)``, if given); ``seconds`` has
    ``dp_operator_build``, 0 when it was not built here, and ``prefilter``, the prefiltered chain's
    time (0 unless ``specular.method = "prefiltered"``)."""
    unknown = set(stages) - set(PRECOMPUTED_STAGES)
    if unknown:
        raise ValueError(f"stages {sorted(unknown)}: allowed are {', '.join(PRECOMPUTED_STAGES)}")
    sh, dpset = settings.sh, settings.dp
    seconds = dict.fromkeys(("sh", "dual_paraboloid", "dp_operator_build", "prefilter", "lut"), 0.0)
    L_lm = E_lm = M = dp = chain = None
    t0 = time.perf_counter()
    if "sh" in stages:
        L_lm = _sh.sh_project(_envmap.downsample_box(env, sh.downsample), sh.order)
        E_lm = _sh.sh_convolve(L_lm, sh.window)
        if sh.order == 3:
            # RH01's matrix constants contain A_l; a window scales each band of L first
            w = _sh.sh_window(3, sh.window)
            M = _sh.irradiance_matrices(L_lm * np.array([w[l] for l, _ in _sh.sh_index(3)])[:, None])
        seconds["sh"] = time.perf_counter() - t0
    if "dual_paraboloid" in stages:
        t1 = time.perf_counter()
        op, built = _dpr.operator_for(env.width, env.height, dpset.resolution, dpset.supersample, dpset.border,
                                      env.rotation_deg, operators)
        t_op = time.perf_counter()
        dp = dual_paraboloid(env, op, dpset)
        dr.sync_thread()  # drjit's CPU kernels run asynchronously: the time is the work's, not its launch's
        seconds["dual_paraboloid"] = time.perf_counter() - t_op
        seconds["dp_operator_build"] = t_op - t1 if built else 0.0
        if settings.specular.method == "prefiltered":
            t3 = time.perf_counter()
            chain = prefilter(dp, settings)
            dr.sync_thread()
            seconds["prefilter"] = time.perf_counter() - t3
    if "lut" in stages:
        t2 = time.perf_counter()
        if lut is None:
            lut = build_lut(settings)
        seconds["lut"] = time.perf_counter() - t2
    else:
        lut = None
    return Precomputed(env, L_lm, E_lm, M, dp, lut, settings, seconds,
                       tuple(k for k in PRECOMPUTED_STAGES if k in stages), chain)


def prefilter(dp: _dp.DualParaboloid, settings: RealtimeSettings, near=None) -> _pf.PrefilteredChain:
    """The chain of ``specular.method = "prefiltered"`` from the dual paraboloid ``dp``, with the ``specular``
    knobs (:func:`realtime_model.prefiltered.prefilter`; ``near``: only the texels near those directions)."""
    sp = settings.specular
    return _pf.prefilter(dp, sp.storage, sp.prefilter_levels, sp.lod_mapping, sp.prefilter_samples, sp.lod_bias,
                         sp.sequence, sp.prefilter_min_size, settings.dp.border, sp.lod_formula, near=near)


def first_sum(pre: Precomputed, R, roughness) -> Array3f:
    """The split sum's first sum :math:`\tilde L(R, r)` as the settings' ``specular.method`` computes it per pixel:
    filtered importance sampling of the dual paraboloid, or one lookup of the prefiltered chain."""
    sp = pre.settings.specular
    if sp.method == "prefiltered":
        if pre.prefiltered is None:
            raise ValueError("specular.method = 'prefiltered', but this precomputation has no prefiltered chain")
        return _pf.lookup(pre.prefiltered, R, roughness)
    return _ss.prefiltered_radiance(pre.dp, R, roughness, sp.samples, sp.lod_bias, sp.sequence, sp.lod_formula)


def dual_paraboloid(env: _envmap.Equirect, op, dp_settings) -> _dp.DualParaboloid:
    """The dual paraboloid with its mips: level 0 by the resampling operator ``op``, then the mip chain."""
    R, levels = dp_settings.resolution, dp_settings.mip_levels or None
    level0 = _dpr.apply_operator(op, env)
    dp = _dp.build_mips(level0, _dp.pack_level0(level0, R, levels), R, levels, dp_settings.mip_filter)
    dr.eval(dp.rgba)
    return dp


def irradiance(pre: Precomputed, n) -> Array3f:
    """E(n) from the SH stage: RH01's matrix form at order 3, the convolved SH sum otherwise."""
    pre.require("sh")
    if pre.irradiance_matrices is not None:
        return _sh.eval_irradiance_matrix(pre.irradiance_matrices, n)
    return _sh.eval_sh(pre.irradiance_sh, n)


def shade_plane_terms(pre: Precomputed, material: Material, wo, lights=(), p=None) -> dict:
    """The terms of :func:`shade_plane` separately: ``diffuse``, ``specular`` and ``lights`` (Array3f each).

    :func:`shade_terms` on the plane's normal +Z with the material's uniform parameters.
    """
    return shade_terms(pre, None, wo, tuple(material.base_color), float(material.roughness),
                       float(material.metallic), lights, p, material.specular)


def _direction(v):
    """``v`` normalised, and whether that is a direction: a zero vector (a camera ray that missed the decor),
    a NaN or an infinite one is not, and every index a lookup made from it would be NaN's, read anywhere."""
    u = dr.normalize(Array3f(v))
    return u, dr.isfinite(u.x) & dr.isfinite(u.y) & dr.isfinite(u.z)


def shade_terms(pre: Precomputed, n, wo, base_color, roughness, metallic, lights=(), p=None,
                specular_lobe=True) -> dict:
    """The shader at general shading points: per-lane normal ``n``, view ``wo``, material parameters.

    ``base_color`` (Array3f), ``roughness`` and ``metallic`` (Float) may vary per lane (textured decor);
    ``n`` is the shading normal (a normal map's), or None for the plane's +Z (the lights then take the
    plane's own frame, :func:`realtime_model.lights.radiance_from_light`); ``p`` the world positions (for
    the lights); ``specular_lobe`` False for a Lambertian material. Returns ``diffuse``, ``specular``,
    ``lights`` (Array3f), zero where the view is below the shading normal, and where ``n`` or ``wo`` is no
    direction (zero, NaN or infinite: such a lane is shaded at +Z, so that its lookups read inside their
    textures, and its terms are set to 0).

    Only the stages the material needs run (:func:`material_stages`): no SH for a uniform pure metal
    (``metallic`` the number 1), no dual paraboloid or LUT without a specular lobe; their terms are 0.
    """
    s = pre.settings
    plane = n is None
    z = Array3f(0.0, 0.0, 1.0)
    wo, ok = _direction(wo)
    if not plane:
        n, ok_n = _direction(n)
        ok = ok & ok_n
    n, wo = (z if plane else dr.select(ok, n, z)), dr.select(ok, wo, z)
    width = dr.width(wo)
    # uniform parameters are opaque kernel inputs (one kernel for every material), per-lane ones Floats
    c = Array3f(opaque(base_color))
    r, m = Float(opaque(roughness)), Float(opaque(metallic))
    pure_metal = not dr.is_array_v(metallic) and float(metallic) >= 1.0
    L_d = dr.zeros(Array3f, width) if pure_metal else diffuse(c, m) * irradiance(pre, n)
    L_s = dr.zeros(Array3f, width)
    if specular_lobe:
        pre.require("dual_paraboloid")
        pre.require("lut")
        NoV = dr.maximum(dr.dot(n, wo), 1e-4)
        R = _is.reflect(wo, n)
        pre_L = first_sum(pre, R, r)
        A, B = _ss.lut_lookup(pre.lut, NoV, r, s.lut.filter)
        L_s = pre_L * (base_color_to_F0(c, m) * A + B)
    L_l = dr.zeros(Array3f, width)
    if lights:
        p = Array3f(0.0, 0.0, 0.0) if p is None else Array3f(p)
        for light in lights:
            L_l = L_l + _lights.radiance_from_light(light, p, wo, c, r, m, None if plane else n, specular_lobe)
    above = ok & (dr.dot(wo, n) > 0)
    return {"diffuse": dr.select(above, L_d, 0.0), "specular": dr.select(above, L_s, 0.0),
            "lights": dr.select(above, L_l, 0.0)}


def shade_plane(pre: Precomputed, material: Material, wo, lights=(), p=None) -> Array3f:
    """Radiance towards unit view direction(s) ``wo`` from the plane z=0 (normal +Z).

    ``lights`` are :class:`realtime_model.lights.PointLight` /
    :class:`~realtime_model.lights.SpotLight`; ``p`` the shaded points
    (needed only with lights; default the origin). Zero for views below the plane.
    """
    t = shade_plane_terms(pre, material, wo, lights, p)
    return t["diffuse"] + t["specular"] + t["lights"]


def view_direction(theta_deg, phi_deg):
    r"""World direction towards the viewer: :math:`(\sin\theta\cos\phi, \sin\theta\sin\phi, \cos\theta)`."""
    th, ph = np.radians(np.asarray(theta_deg, float)), np.radians(np.asarray(phi_deg, float))
    return np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
