"""Ten small, plausible bugs of the real-time model, each a monkeypatch: what the regression gate must catch.

``INJECTIONS`` maps a name to ``apply(monkeypatch)``. Each changes the shader only (the GT plugin shares
:mod:`realtime_model.microfacet`, so the runs that use them must take their GT from the baseline's cache).
"""
import math

from realtime_model import dp_resampling as _dpr
from realtime_model import dual_paraboloid as _dp
from realtime_model import envmap as _env
from realtime_model import microfacet as _mf
from realtime_model import sh_irradiance as _sh
from realtime_model import split_sum as _ss
from realtime_model._dr import dr


def _lod_bias_off_by_one(mp):
    orig = _ss._sample_lod
    mp.setattr(_ss, "_sample_lod", lambda dp, pdf, l, n, bias, formula: orig(dp, pdf, l, n, bias + 1.0, formula))


def _lut_axes_swapped(mp):
    orig = _ss.lut_lookup
    mp.setattr(_ss, "lut_lookup", lambda lut, NoV, roughness, filter="bilinear": orig(lut, roughness, NoV, filter))


def _rh01_constant_typo(mp):
    mp.setattr(_sh, "C4", 0.886327)  # 0.886227: the fourth digit


def _dielectric_f0(mp):
    mp.setattr(_mf, "DIELECTRIC_F0", 0.05)


def _dp_hemispheres_swapped(mp):
    orig = _dp.direction_to_st

    def swapped(d):
        s, t, upper = orig(d)
        return s, t, ~upper
    mp.setattr(_dp, "direction_to_st", swapped)


def _mip_filter_without_solid_angles(mp):
    orig = _dp._mip_tables
    mp.setattr(_dp, "_mip_tables", lambda res, mip_filter: orig(res, "box"))


def _specular_samples_halved(mp):
    orig = _ss.prefiltered_radiance
    mp.setattr(_ss, "prefiltered_radiance",
               lambda dp, R, roughness, n_samples=_ss.SPECULAR_SAMPLES, *a, **k: orig(dp, R, roughness, n_samples // 2, *a, **k))


def _sh_window_where_none_is_set(mp):
    # "the SH window applied twice" is the identity under the suites' window = "none" (w = 1); the same
    # slip in its other form: the Hann window applied although none is set
    orig = _sh.sh_window
    mp.setattr(_sh, "sh_window", lambda order, window="none": orig(order, "hanning"))


def _schlick_exponent_4(mp):
    def F(VoH, F0):
        c = dr.clip(1.0 - VoH, 0.0, 1.0)
        return F0 + (1.0 - F0) * (c * c * c * c)
    mp.setattr(_mf, "F_Schlick", F)


def _env_lookup_half_texel(mp):
    orig = _env.texel_coords

    def shifted(width, height, rotation_deg, d):  # x = u W instead of u W - 0.5: half a texel in phi
        a = math.pi / width
        c, s = math.cos(a), math.sin(a)
        d = _env.Array3f(d)
        return orig(width, height, rotation_deg, _env.Array3f(c * d.x + s * d.y, -s * d.x + c * d.y, d.z))
    mp.setattr(_env, "texel_coords", shifted)
    # the dual paraboloid's resampling operator is made from the lookup: one made before must not be reused
    mp.setattr(_dpr, "OPERATOR_VERSION", "injected")


INJECTIONS = {
    "lod_bias_off_by_one": _lod_bias_off_by_one,
    "lut_axes_swapped": _lut_axes_swapped,
    "rh01_c4_fourth_digit": _rh01_constant_typo,
    "dielectric_f0_0.05": _dielectric_f0,
    "dp_hemispheres_swapped": _dp_hemispheres_swapped,
    "mip_filter_without_solid_angles": _mip_filter_without_solid_angles,
    "specular_samples_halved": _specular_samples_halved,
    "sh_hann_window_where_none_is_set": _sh_window_where_none_is_set,
    "schlick_exponent_4": _schlick_exponent_4,
    "env_lookup_half_texel": _env_lookup_half_texel,
}
