"""Every knob of the real-time model, grouped by stage, with the pipeline's defaults.

Keys are dotted, ``stage.knob`` (e.g. ``specular.samples``); they are the
names of a suite's ``[settings]`` table (TOML dotted keys or sub-tables) and
of ``decorval run --set KEY=VALUE``, and they are recorded in every case's
``rt.settings``.

=========================  =========  ==============================================================
key                        default    meaning
=========================  =========  ==============================================================
``sh.order``               3          SH bands, 1-5 (9 coefficients at 3; RH01)
``sh.window``              none       ``none``, ``hanning`` or ``lanczos`` (Sloan 2017) per band
``sh.downsample``          1          solid-angle box filter of the equirect by this factor before the transform
``dp.resolution``          256        texels per side of each paraboloid (power of two)
``dp.border``              true       texels outside the unit disk hold beyond-horizon directions
``dp.mip_levels``          0          mip levels; 0 = the full chain down to 1x1
``dp.mip_filter``          solid_angle  ``solid_angle`` (weighted 2x2) or ``box`` (plain 2x2 mean)
``dp.supersample``         16         lookups of L per texel side when building level 0 (its resampling
                                     operator: built once, the per-frame cost bounded by its entries)
``specular.samples``       32         filtered importance samples per shading point (N)
``specular.sequence``      hammersley ``hammersley`` or ``hammersley_rotated`` (per-point rotation)
``specular.lod_bias``      1.0        added to the lod (Colbert & Krivanek 2007: +1)
``specular.lod_formula``   colbert_krivanek  ``colbert_krivanek`` (eq. 13) or ``none`` (lod 0)
``specular.method``        fis_dp     ``fis_dp``: filtered importance sampling of the dual paraboloid per pixel
                                      (the seed's); ``prefiltered``: the first sum prefiltered once per frame
                                      into a roughness chain, one lookup per pixel (:mod:`.prefiltered`)
``specular.storage``       dp         where ``prefiltered`` keeps its chain: ``dp`` (dual paraboloid) or ``cube``
``specular.lod_mapping``   quadratic  roughness to level: ``linear`` (glTF), ``sqrt`` (Filament < 1.9) or
                                      ``quadratic`` (Filament, r (2 - r))
``specular.prefilter_samples`` 64     filtered importance samples per texel of the prefilter, 1-2^20
``specular.prefilter_levels``  5      roughness levels of the chain (Filament's 5), 1-32
``specular.prefilter_min_size`` 16    level k has side max(dp.resolution >> k, this), at most dp.resolution (a
                                      cube's faces half that): 16 is the engines' smallest mip; dp.resolution
                                      keeps every level at full size
``lut.size``               64         side of the 2D BRDF LUT
``lut.samples``            1024       Hammersley samples per LUT texel (Karis 2013)
``lut.precision``          float32    storage: ``float32``, ``float16`` or ``unorm8``
``lut.g_term``             separable  ``separable`` (the model), ``schlick_ggx`` (Karis, k = alpha/2),
                                      ``height_correlated``, ``masking_only``
``lut.filter``             bilinear   ``bilinear`` or ``nearest``
``ldr.capture``            true       add the LDR camera path as the ladder's ``ldr_capture`` step
``ldr.exposure_ev``        0.0        camera exposure in stops above the map's key metering (0.18)
``ldr.bits``               8          bits per channel of the captured frame
``ldr.itmo``               iorns_rhee ``iorns_rhee`` (Iorns & Rhee 2016) or ``none`` (decode only)
``ldr.boost``              10.0       alpha of the iorns_rhee gain alpha*Y^n + beta
``ldr.exponent``           10.0       n of that gain
``ldr.base``               1.8        beta of that gain
``display.operator``       reinhard   ``reinhard`` (Reinhard 2002, on luminance) or ``clamp``
``display.exposure_ev``    0.0        display exposure in stops above the map's key metering (0.18)
``display.white``          0.0        Reinhard's L_white (eq. 4); 0 = eq. 3, L/(1+L)
=========================  =========  ==============================================================

The ``ldr`` and ``display`` groups are described in :mod:`.inverse_tone_mapping`
and :mod:`.tone_mapping`.

Every value is checked when the settings are built, with bounds from what the code can compute: the
integers have the ranges their errors name, and every float is finite, the two exposures in
[-40, 40] EV (:data:`EV_RANGE`: 2^EV stays far inside float32), ``specular.lod_bias`` in [-16, 16],
``ldr.boost`` in [0, 1e6], ``ldr.exponent`` in (0, 100], ``ldr.base`` in (0, 1e6] and
``display.white`` in [0, 1e12].
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

SH_WINDOWS = ("none", "hanning", "lanczos")
MIP_FILTERS = ("solid_angle", "box")
SEQUENCES = ("hammersley", "hammersley_rotated")
LOD_FORMULAS = ("colbert_krivanek", "none")
SPECULAR_METHODS = ("fis_dp", "prefiltered")
STORAGES = ("dp", "cube")
LOD_MAPPINGS = ("linear", "sqrt", "quadratic")
LUT_PRECISIONS = ("float32", "float16", "unorm8")
LUT_G_TERMS = ("separable", "schlick_ggx", "height_correlated", "masking_only")
LUT_FILTERS = ("bilinear", "nearest")
ITMO_OPERATORS = ("iorns_rhee", "none")
#: Most SH bands the model implements (l <= 4).
SH_MAX_ORDER = 5
DISPLAY_OPERATORS = ("reinhard", "clamp")


#: The most lanes of one precomputation array (the LUT's samples, the paraboloids' level-0 lookups): 2^30,
#: a quarter of drjit's 2^32 limit and about 12 GB of float32 x 3.
MAX_LANES = 2 ** 30
#: Most filtered samples per texel of the prefilter (``specular.prefilter_samples``): its accurate end, where
#: the chain converges to the split-sum limit at roughness 0.2 (2^18 on the shipped maps).
MAX_PREFILTER_SAMPLES = 2 ** 20


def _choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"{name} = {value!r}: allowed: {', '.join(allowed)}")


def _int_range(name, value, lo, hi=None):
    if isinstance(value, bool) or not isinstance(value, int) or value < lo or (hi is not None and value > hi):
        rng = f"{lo}..{hi}" if hi is not None else f">= {lo}"
        raise ValueError(f"{name} = {value!r}: an integer {rng}")


@dataclass(frozen=True)
class SHSettings:
    order: int = 3
    window: str = "none"
    downsample: int = 1

    def __post_init__(self):
        _int_range("sh.order", self.order, 1, SH_MAX_ORDER)
        _choice("sh.window", self.window, SH_WINDOWS)
        _int_range("sh.downsample", self.downsample, 1, 64)


@dataclass(frozen=True)
class DPSettings:
    resolution: int = 256
    border: bool = True
    mip_levels: int = 0
    mip_filter: str = "solid_angle"
    supersample: int = 16

    def __post_init__(self):
        _int_range("dp.resolution", self.resolution, 1, 8192)
        if self.resolution & (self.resolution - 1):
            raise ValueError(f"dp.resolution = {self.resolution}: a power of two")
        if not isinstance(self.border, bool):
            raise ValueError(f"dp.border = {self.border!r}: true or false")
        max_levels = self.resolution.bit_length()
        _int_range("dp.mip_levels", self.mip_levels, 0, max_levels)
        _choice("dp.mip_filter", self.mip_filter, MIP_FILTERS)
        _int_range("dp.supersample", self.supersample, 1, 16)
        if 2 * (self.resolution * self.supersample) ** 2 > MAX_LANES:
            raise ValueError(f"dp.resolution = {self.resolution} with dp.supersample = {self.supersample}: "
                             f"2 x (resolution x supersample)^2 must be at most {MAX_LANES} (the level-0 lookups)")


@dataclass(frozen=True)
class SpecularSettings:
    samples: int = 32
    sequence: str = "hammersley"
    lod_bias: float = 1.0
    lod_formula: str = "colbert_krivanek"
    method: str = "fis_dp"
    storage: str = "dp"
    lod_mapping: str = "quadratic"
    prefilter_samples: int = 64
    prefilter_levels: int = 5
    prefilter_min_size: int = 16

    def __post_init__(self):
        _int_range("specular.samples", self.samples, 1, 65536)
        _choice("specular.sequence", self.sequence, SEQUENCES)
        object.__setattr__(self, "lod_bias", _number("specular.lod_bias", self.lod_bias, *LOD_BIAS_RANGE))
        _choice("specular.lod_formula", self.lod_formula, LOD_FORMULAS)
        _choice("specular.method", self.method, SPECULAR_METHODS)
        _choice("specular.storage", self.storage, STORAGES)
        _choice("specular.lod_mapping", self.lod_mapping, LOD_MAPPINGS)
        _int_range("specular.prefilter_samples", self.prefilter_samples, 1, MAX_PREFILTER_SAMPLES)
        _int_range("specular.prefilter_levels", self.prefilter_levels, 1, MAX_PREFILTER_LEVELS)
        _int_range("specular.prefilter_min_size", self.prefilter_min_size, 1, 8192)


@dataclass(frozen=True)
class LUTSettings:
    size: int = 64
    samples: int = 1024
    precision: str = "float32"
    g_term: str = "separable"
    filter: str = "bilinear"

    def __post_init__(self):
        _int_range("lut.size", self.size, 2, 4096)
        _int_range("lut.samples", self.samples, 1, 1 << 20)
        if self.size * self.size * self.samples > MAX_LANES:
            raise ValueError(f"lut.size = {self.size} with lut.samples = {self.samples}: size^2 x samples must be at "
                             f"most {MAX_LANES} (one drjit array of the LUT's samples)")
        _choice("lut.precision", self.precision, LUT_PRECISIONS)
        _choice("lut.g_term", self.g_term, LUT_G_TERMS)
        _choice("lut.filter", self.filter, LUT_FILTERS)


def _number(name, value, lo, hi, lo_open=False):
    """``value`` as a float if it is a finite number in ``[lo, hi]`` (``(lo, hi]`` if ``lo_open``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    if value > hi or value < lo or (lo_open and value == lo):
        raise ValueError(f"{name} = {value!r}: a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    return float(value)


#: The most roughness levels of a prefiltered chain.
MAX_PREFILTER_LEVELS = 32

#: Bounds of the float knobs: beyond them no display or capture is meant, and 2^EV or Y^n leave float32.
EV_RANGE = (-40.0, 40.0)
LOD_BIAS_RANGE = (-16.0, 16.0)


@dataclass(frozen=True)
class LDRSettings:
    capture: bool = True
    exposure_ev: float = 0.0
    bits: int = 8
    itmo: str = "iorns_rhee"
    boost: float = 10.0
    exponent: float = 10.0
    base: float = 1.8

    def __post_init__(self):
        if not isinstance(self.capture, bool):
            raise ValueError(f"ldr.capture = {self.capture!r}: true or false")
        object.__setattr__(self, "exposure_ev", _number("ldr.exposure_ev", self.exposure_ev, *EV_RANGE))
        _int_range("ldr.bits", self.bits, 1, 16)
        _choice("ldr.itmo", self.itmo, ITMO_OPERATORS)
        object.__setattr__(self, "boost", _number("ldr.boost", self.boost, 0.0, 1e6))
        object.__setattr__(self, "exponent", _number("ldr.exponent", self.exponent, 0.0, 100.0, lo_open=True))
        object.__setattr__(self, "base", _number("ldr.base", self.base, 0.0, 1e6, lo_open=True))


@dataclass(frozen=True)
class DisplaySettings:
    operator: str = "reinhard"
    exposure_ev: float = 0.0
    white: float = 0.0

    def __post_init__(self):
        _choice("display.operator", self.operator, DISPLAY_OPERATORS)
        object.__setattr__(self, "exposure_ev", _number("display.exposure_ev", self.exposure_ev, *EV_RANGE))
        object.__setattr__(self, "white", _number("display.white", self.white, 0.0, 1e12))


@dataclass(frozen=True)
class RealtimeSettings:
    """All knobs; build with :meth:`from_dict` / :meth:`with_overrides` to get checked, typed values."""

    sh: SHSettings = field(default_factory=SHSettings)
    dp: DPSettings = field(default_factory=DPSettings)
    specular: SpecularSettings = field(default_factory=SpecularSettings)
    lut: LUTSettings = field(default_factory=LUTSettings)
    ldr: LDRSettings = field(default_factory=LDRSettings)
    display: DisplaySettings = field(default_factory=DisplaySettings)

    def as_dict(self) -> dict:
        """Nested plain dict, ``{"sh": {...}, "dp": {...}, ...}``."""
        return dataclasses.asdict(self)

    def flat(self) -> dict:
        """``{"sh.order": 3, ...}``."""
        return {f"{g}.{k}": v for g, sub in self.as_dict().items() for k, v in sub.items()}

    @staticmethod
    def keys() -> list[str]:
        return list(RealtimeSettings().flat())

    @classmethod
    def from_dict(cls, nested: dict) -> "RealtimeSettings":
        """From a nested dict as TOML gives it (``{"specular": {"samples": 64}}``); raises ValueError."""
        return cls().with_overrides(flatten(nested))

    def with_overrides(self, flat: dict) -> "RealtimeSettings":
        """A copy with dotted ``key: value`` overrides; raises ValueError naming the key."""
        groups = {g: dict(sub) for g, sub in self.as_dict().items()}
        for key, value in flat.items():
            group, _, knob = key.partition(".")
            if group not in groups or knob not in groups[group]:
                raise ValueError(f"{key}: unknown setting (known: {', '.join(self.keys())})")
            groups[group][knob] = value
        types = {f.name: f.default_factory for f in dataclasses.fields(self)}
        return RealtimeSettings(**{g: types[g](**v) for g, v in groups.items()})


def flatten(nested: dict, prefix: str = "") -> dict:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}`` (without recursion: a table may be nested thousands deep)."""
    out = {}
    stack = [(prefix, nested)]
    while stack:
        pre, table = stack.pop()
        for k, v in table.items():
            if isinstance(v, dict):
                stack.append((f"{pre}{k}.", v))
            else:
                out[f"{pre}{k}"] = v
    return out


def parse_value(key: str, text: str):
    """Parse the VALUE of ``--set KEY=VALUE`` to the type of the knob's default."""
    default = RealtimeSettings().flat().get(key)
    if default is None and key not in RealtimeSettings().flat():
        raise ValueError(f"{key}: unknown setting (known: {', '.join(RealtimeSettings.keys())})")
    if isinstance(default, bool):
        if text.lower() in ("true", "1", "yes", "on"):
            return True
        if text.lower() in ("false", "0", "no", "off"):
            return False
        raise ValueError(f"{key} = {text!r}: true or false")
    if isinstance(default, int):
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"{key} = {text!r}: an integer") from None
    if isinstance(default, float):
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"{key} = {text!r}: a number") from None
    return text
