"""The suite records: what :func:`~validation.config.load_suite` gives, and its error.

Frozen dataclasses, built only from values that the parsers have checked; nothing here reads a
file or checks a value.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from realtime_model.pipeline import Material, RealtimeSettings

from ..io.errors import InputError


class SuiteError(InputError):
    """A bad suite file; the message is one line naming file, key and what is allowed."""


@dataclass(frozen=True)
class PhysicalSpec:
    """The physical counterpart of one material (:mod:`validation.gt.physical`).

    ``ior`` is the coating's index (dielectric part); ``conductor`` a Mitsuba material name, or
    ``eta``/``k`` RGB triples, for the metallic part (required when metallic > 0).
    """

    ior: float = 1.5
    conductor: str | None = None
    eta: tuple | None = None
    k: tuple | None = None

    @property
    def has_conductor(self) -> bool:
        return self.conductor is not None or self.eta is not None


@dataclass(frozen=True)
class EnvmapSpec:
    """An environment: the captured map and the virtual lights that shine with it."""

    name: str
    file: Path
    rotation_deg: float = 0.0
    lights: tuple = ()
    clamp_bad_pixels: bool = False  # NaN/inf/negative pixels clamped instead of refused
    engine: object = None  # engine-made SH and dual paraboloid (validation.config.engine.EngineData), or None
    #: negatives within compression noise set to 0 when the map was read: (count, most negative, threshold)
    noise_clamped: tuple | None = None
    #: an 8-bit LDR camera frame (``kind = "ldr"``): the inverse tone mapping (operator, boost, exponent, base)
    #: both GT and model are lit through; None for an HDR map
    ldr: tuple | None = None


@dataclass(frozen=True)
class Case:
    material: Material
    envmap: EnvmapSpec
    theta_deg: float
    phi_deg: float

    @property
    def key(self) -> tuple:
        return (self.material.name, self.envmap.name, float(self.theta_deg), float(self.phi_deg))


@dataclass(frozen=True)
class DecorSpec:
    """A decor of maps: procedural (``procedural`` name, ``resolution``, ``seed``) or a ``maps`` folder."""

    name: str
    procedural: str | None = None
    resolution: int = 256
    seed: int = 1
    maps: Path | None = None
    repeat_m: tuple = (0.3, 0.3)
    height_scale_m: float | None = None
    uniform: tuple = ()  # ((key, value), ...) fallbacks for absent maps
    conductor: str | None = None  # the measured conductor of the metal parts (physical counterpart)

    @property
    def physical_conductor(self) -> str | None:
        """The conductor of the physical counterpart: the given one, or chromium for the procedural rust."""
        return self.conductor or ("Cr" if self.procedural == "rusted_metal" else None)


@dataclass(frozen=True)
class ViewSpec:
    """A ``[[views]]`` table: a tracked eye position (metres, table frame: the table's centre at the origin, Z
    up) and, optionally, a light of the suite's ``[[lights]]`` that shines with it (a flashlight)."""

    name: str
    eye: tuple
    light: object = None  # a realtime_model.lights PointLight or SpotLight, or None


@dataclass(frozen=True)
class ImagesSpec:
    decors: tuple
    envmaps: tuple
    views: tuple
    width: int = 96
    spp: int = 256
    table_size_m: tuple = (1.2, 0.7)
    noise_target: float = 0.05
    custom_views: tuple = ()  # the ViewSpecs of the suite's [[views]] among ``views``


#: Film side of a GT render, in pixels, where a suite gives no ``gt_pixels``: P = GT_PIXELS**2 independent estimates.
GT_PIXELS = 32


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    spp: int
    gt_pixels: int
    envmaps: tuple
    materials: tuple
    theta_deg: tuple
    phi_deg: tuple
    settings: RealtimeSettings = field(default_factory=RealtimeSettings)
    ladder: bool = True
    cross_check: bool = True
    pareto: tuple = ()
    physical: bool = True
    physical_specs: tuple = ()  # ((material name, PhysicalSpec or None), ...)
    images: ImagesSpec | None = None
    stability: bool = False
    techniques: bool = False  # the specular techniques side by side on the run's GT (validation.analysis.techniques)
    gt_seed: int = 0
    gate: dict | None = None  # the [gate] table, checked (validation.config.gate)
    engine_lut: object = None  # an engine's BRDF LUT (validation.config.engine.EngineLUT), or None

    def seed_key(self, *key) -> tuple:
        """What a GT seed of this suite is hashed from: the suite's name, ``gt_seed`` unless 0, and ``key``.

        ``gt_seed = 0`` keeps the seeds (and cached GT renders) of suites written before it existed; any
        other value gives every GT render of the suite independent random numbers."""
        return (self.name, *key) if not self.gt_seed else (self.name, "gt_seed", self.gt_seed, *key)

    @property
    def engine_data(self) -> bool:
        """Whether the suite scores any engine-made precomputation (validation.config.engine)."""
        return self.engine_lut is not None or any(e.engine is not None for e in self.envmaps)

    @property
    def exact(self) -> bool:
        """Whether every case gets its exact reference: the ladder needs it, the GT cross-check is it."""
        return self.ladder or self.cross_check

    def physical_spec(self, material_name: str):
        """The physical counterpart of a material, or None (no conductor given for a metal, or physical off)."""
        if not self.physical:
            return None
        return dict(self.physical_specs).get(material_name)

    def cases(self) -> list[Case]:
        """All cases, envmap-major (so that each map's precomputation is reused)."""
        return [Case(m, e, t, p) for e in self.envmaps for m in self.materials
                for t in self.theta_deg for p in self.phi_deg]
