r"""The approximation ladder of a case: from GT to the full real-time pipeline, one approximation per step.

==============  =================================================================================
step            value (RGB radiance towards the viewer)
==============  =================================================================================
``gt``          Mitsuba 3 GT of the case
``exact``       exact diffuse (float64 quadrature of the irradiance) + exact punctual lights at the
                patch centre (:mod:`validation.reference.lights`) + specular by MIS Monte Carlo from
                the equirect map (:mod:`validation.reference.monte_carlo`): :func:`exact_reference`,
                which must agree with ``gt`` (:mod:`validation.analysis.gt_check`)
``sh_diffuse``  the diffuse term from SH irradiance (order and window as set); specular exact
``dp_filtered`` specular by filtered importance sampling of the dual-paraboloid mips, without the
                split sum (:func:`realtime_model.split_sum.specular_filtered_is`)
``split_sum``   prefiltered radiance (first sum) times the exact directional albedo (second sum); with
                ``specular.method = "prefiltered"``, the first sum is the prefilter's own estimate at R
                (``specular.prefilter_samples``), before it is stored
``prefiltered_storage``  only with ``prefiltered``: the first sum read from the prefiltered chain (its levels,
                texel resampling and lod mapping) times the exact albedo; ``fis_dp`` has ``dp_filtered``
                instead (:func:`realtime_model.split_sum.specular_filtered_is` has no prefiltered counterpart)
``lut_storage`` the second sum from the BRDF LUT as stored (size, precision, G term, filter):
                the real-time model's value lit by the true HDR map
``ldr_capture`` the same model lit by the map as the 360-degree LDR camera captures it, boosted back
                to HDR (:mod:`realtime_model.inverse_tone_mapping`; only with ``ldr.capture``)
==============  =================================================================================

``rel_error`` of a step is (Y_step - Y_gt)/Y_gt of Rec.709 luminance; the *marginal* error of a
step is its rel_error minus that of the step before it (:func:`validation.analysis.ladder.marginal`);
the steps' names are :data:`validation.records.vocabulary.LADDER_STEPS`. Steps a case does not need are left out:
``sh_diffuse`` for a pure metal (no diffuse lobe); ``dp_filtered``, ``split_sum`` and ``lut_storage`` for a
Lambertian material (no specular lobe: its real-time value is the ``sh_diffuse`` step's, and its exact
reference needs no Monte Carlo).
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model import pipeline as _pipe
from realtime_model import split_sum as _ss
from realtime_model._dr import dr, opaque
from realtime_model.microfacet import base_color_to_F0
from realtime_model.tone_mapping import luminance

from ..records.angle import ExactRecord, LadderStep
from ..reference.lights import lights_radiance_float64
from ..reference.monte_carlo import EnvSampler, specular_mc
from ..reference.quadrature import specular_albedo_quadrature

#: The exact step's Monte Carlo error is driven below this fraction of the GT standard error.
MC_NOISE_FRACTION = 0.5
#: Bounds on the Monte Carlo sample pairs of the exact step.
MC_MIN_PAIRS, MC_MAX_PAIRS = 1 << 18, 1 << 22


def _rgb(v) -> np.ndarray:
    dr.eval(v)  # its three channels in one kernel (one at a time, each would run the samples' loop again)
    return np.array([float(np.asarray(v[k])[0]) for k in range(3)])


def exact_specular(sampler: EnvSampler, wo, material: _pipe.Material, gt_stderr_luminance: float, seed: int,
                   max_pairs: int = MC_MAX_PAIRS):
    """MIS Monte Carlo specular with noise below :data:`MC_NOISE_FRACTION` of the GT's (within the bounds).

    A first estimate with :data:`MC_MIN_PAIRS` pairs gives the noise per pair; if it is not enough,
    one more estimate is made with the pairs it says are needed (a multiple of :data:`MC_MIN_PAIRS`, at
    most ``max_pairs``), with its own random numbers."""
    if not material.specular:
        return np.zeros(3), np.zeros(3), 0
    pairs = MC_MIN_PAIRS
    mean, se = specular_mc(sampler, wo, material.base_color, material.roughness, material.metallic, pairs, seed)
    target = MC_NOISE_FRACTION * gt_stderr_luminance
    se_y = float(luminance(se))
    if se_y <= target:
        return mean, se, pairs
    need = pairs * (se_y / target) ** 2 if target > 0 else max_pairs
    pairs = int(min(max_pairs, max(2 * MC_MIN_PAIRS, math.ceil(need / MC_MIN_PAIRS) * MC_MIN_PAIRS)))
    mean, se = specular_mc(sampler, wo, material.base_color, material.roughness, material.metallic, pairs,
                           seed + 7919)
    return mean, se, pairs


#: The least standard error of an exact-vs-GT difference, relative to the larger value: float32's resolution.
EXACT_SE_FLOOR = 1e-6


def exact_reference(sampler: EnvSampler, material: _pipe.Material, theta_deg: float, phi_deg: float, gt,
                    diffuse_exact, lights=(), seed: int = 0, max_pairs: int = MC_MAX_PAIRS) -> ExactRecord:
    """The exact value of a case at the patch centre and its z against the GT (module docstring's ``exact``).

    ``diffuse_exact``: the exact diffuse term (RGB); ``lights``: the env map's punctual lights, added
    by their float64 reference. ``confirm`` is left to the caller, who can render the GT again.
    """
    wo = _pipe.view_direction(theta_deg, phi_deg)
    spec, spec_se, pairs = exact_specular(sampler, wo, material, gt.stderr_luminance, seed, max_pairs)
    rgb = (np.asarray(diffuse_exact, float) + spec
           + lights_radiance_float64(lights, wo, material.base_color, material.roughness, material.metallic,
                                     specular_lobe=material.specular))
    # luminance of the channel errors: an upper bound of the luminance's error (triangle inequality)
    se = float(np.hypot(float(luminance(spec_se)), gt.stderr_luminance))
    # a noiseless GT (every pixel equal, e.g. 0 when its sampler never finds the light) is still compared:
    # its error is at least float32's resolution of the larger value, so a GT of 0 against a lit exact
    # value is a huge z, not an undefined one
    se = max(se, EXACT_SE_FLOOR * max(abs(float(luminance(rgb))), abs(float(gt.luminance))))
    z = (float(luminance(rgb)) - float(gt.luminance)) / se if se > 0 else None
    return ExactRecord(tuple(float(x) for x in rgb), tuple(float(x) for x in spec), tuple(float(x) for x in spec_se),
                       int(pairs), z)


def ladder_steps(pre: _pipe.Precomputed, material: _pipe.Material, theta_deg: float, phi_deg: float, gt,
                 exact: ExactRecord, rt, rt_ldr=None) -> list:
    """The :class:`~validation.records.angle.LadderStep` records of one case, from its GT, exact reference
    (:func:`exact_reference`) and real-time value.

    ``rt_ldr`` is the real-time result lit by the LDR-captured map (the ``ldr_capture`` step), or None.
    """
    s = pre.settings
    wo = _pipe.view_direction(theta_deg, phi_deg)
    wo_d = opaque(wo)
    m, r = material.metallic, material.roughness
    c = np.asarray(material.base_color, float)
    # punctual lights are analytic in the model, the same in every step after the exact one
    rt_diffuse = np.asarray(rt.diffuse, float) + np.asarray(rt.lights, float)
    spec_exact = np.asarray(exact.specular, float)
    values = [("gt", np.asarray(gt.rgb, float)), ("exact", np.asarray(exact.rgb, float))]
    if m < 1.0:
        values.append(("sh_diffuse", rt_diffuse + spec_exact))
    if material.specular:
        sp = s.specular
        R = opaque((-float(wo[0]), -float(wo[1]), float(wo[2])))
        albedo = specular_albedo_quadrature(float(wo[2]), r, base_color_to_F0(c, m))
        if sp.method == "prefiltered":
            first = _rgb(_ss.prefiltered_radiance(pre.dp, R, r, sp.prefilter_samples, sp.lod_bias, sp.sequence,
                                                  sp.lod_formula))
            values += [("split_sum", rt_diffuse + first * albedo),
                       ("prefiltered_storage", rt_diffuse + _rgb(_pipe.first_sum(pre, R, r)) * albedo)]
        else:
            fis = _rgb(_ss.specular_filtered_is(pre.dp, wo_d, material.base_color, r, m, sp.samples, sp.lod_bias,
                                                sp.sequence, sp.lod_formula))
            first = _rgb(_ss.prefiltered_radiance(pre.dp, R, r, sp.samples, sp.lod_bias, sp.sequence, sp.lod_formula))
            values += [("dp_filtered", rt_diffuse + fis), ("split_sum", rt_diffuse + first * albedo)]
        values.append(("lut_storage", np.asarray(rt.rgb, float)))
    if rt_ldr is not None:
        values.append(("ldr_capture", np.asarray(rt_ldr.rgb, float)))
    y_gt = float(gt.luminance)
    return [LadderStep(name, tuple(float(x) for x in rgb),
                       (float(luminance(rgb)) - y_gt) / y_gt if y_gt > 0 else None) for name, rgb in values]
