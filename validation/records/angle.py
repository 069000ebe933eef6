"""Typed records of the angle cases: a case's GT, real-time values, ladder steps, the case, its env map.

Each record is a frozen dataclass; ``to_json()`` is the table written to ``results.json`` and
``cases.jsonl`` and ``from_json(d)`` rebuilds the record from that table, so that
``from_json(r.to_json()).to_json() == r.to_json()``. Their layouts are the ``$defs`` of
``results.schema.json`` of the same names (``gt``, ``rt``, ``exact``, ``ladder_step``, ``case``,
``envmap``).

Tables that are read by name but not worth a class (the ``error`` table, ``physical``, the real-time
settings) stay plain dicts inside the records; ``to_json`` hands out copies of them, so that a caller
that edits the JSON never edits the record.
"""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

from .vocabulary import LADDER_STEPS


def _opt_tuple(v):
    return None if v is None else tuple(v)


@dataclass(frozen=True)
class GTRecord:
    """The GT of an angle case: the mean radiance of the patch with its standard error (per channel and of
    the luminance), its samples and seed (:func:`validation.gt.scene.render_case`), and whether it came
    from the GT cache."""

    rgb: tuple
    stderr: tuple
    luminance: float
    stderr_luminance: float
    spp: int
    pixels: int
    seconds: float
    seed: int
    cached: bool

    @classmethod
    def of(cls, gt, cached: bool) -> "GTRecord":
        """``gt`` with ``cached`` set."""
        return dataclasses.replace(gt, cached=cached)

    def to_json(self) -> dict:
        return {"rgb": list(self.rgb), "stderr": list(self.stderr), "luminance": self.luminance,
                "stderr_luminance": self.stderr_luminance, "spp": self.spp, "pixels": self.pixels,
                "seconds": self.seconds, "seed": self.seed, "cached": self.cached}

    @classmethod
    def from_json(cls, d: dict) -> "GTRecord":
        return cls(tuple(d["rgb"]), tuple(d["stderr"]), d["luminance"], d["stderr_luminance"], d["spp"],
                   d["pixels"], d["seconds"], d["seed"], d["cached"])


@dataclass(frozen=True)
class RTRecord:
    """The real-time value at the patch centre, its terms (env diffuse, env specular, punctual lights),
    the time it took and the settings (``realtime_model.settings.RealtimeSettings.as_dict``)."""

    rgb: tuple
    diffuse: tuple
    specular: tuple
    lights: tuple
    seconds: float
    settings: dict

    def to_json(self) -> dict:
        return {"rgb": list(self.rgb), "diffuse": list(self.diffuse), "specular": list(self.specular),
                "lights": list(self.lights), "seconds": self.seconds, "settings": copy.deepcopy(self.settings)}

    @classmethod
    def from_json(cls, d: dict) -> "RTRecord":
        return cls(tuple(d["rgb"]), tuple(d["diffuse"]), tuple(d["specular"]), tuple(d["lights"]), d["seconds"],
                   copy.deepcopy(d["settings"]))


@dataclass(frozen=True)
class ExactRecord:
    """The exact reference of an angle case and its check of the GT (:func:`validation.cases.ladder.exact_reference`).

    ``rgb``: exact diffuse + exact punctual lights + the Monte Carlo ``specular``, whose standard error
    ``stderr`` comes from ``pairs`` sample pairs; ``z``: (Y_exact - Y_gt) over the two standard errors
    combined; ``confirm``: the independent second check (new GT and Monte Carlo seeds, more samples) of a
    case whose z was an outlier
    (:meth:`validation.cases.angle.AngleCases.confirmation`), None when it was not needed.
    """

    rgb: tuple
    specular: tuple
    stderr: tuple
    pairs: int
    z: float | None
    confirm: dict | None = None

    def to_json(self) -> dict:
        out = {"rgb": list(self.rgb), "specular": list(self.specular), "stderr": list(self.stderr),
               "pairs": self.pairs, "z": self.z}
        if self.confirm is not None:
            out["confirm"] = dict(self.confirm)
        return out

    @classmethod
    def from_json(cls, d: dict) -> "ExactRecord":
        return cls(tuple(d["rgb"]), tuple(d["specular"]), tuple(d["stderr"]), d["pairs"], d["z"],
                   dict(d["confirm"]) if "confirm" in d else None)


@dataclass(frozen=True)
class LadderStep:
    """One step of the approximation ladder (:mod:`validation.cases.ladder`).

    ``rel_error`` is None where the GT luminance is zero. Since schema version 3 the Monte Carlo data
    of the ``exact`` step are in the case's :class:`ExactRecord`; files of versions 1 and 2 have them
    here: its standard error, sample pairs and z against the GT, and ``confirm``.
    """

    step: str
    rgb: tuple
    rel_error: float | None
    stderr: tuple | None = None
    pairs: int | None = None
    z: float | None = None
    confirm: dict | None = None

    def __post_init__(self):
        if self.step not in LADDER_STEPS:
            raise ValueError(f"ladder step {self.step!r}: allowed: {', '.join(LADDER_STEPS)}")

    def to_json(self) -> dict:
        out = {"step": self.step, "rgb": list(self.rgb), "rel_error": self.rel_error}
        if self.stderr is not None:  # the Monte Carlo data come together
            out.update(stderr=list(self.stderr), pairs=self.pairs, z=self.z)
        if self.confirm is not None:
            out["confirm"] = dict(self.confirm)
        return out

    @classmethod
    def from_json(cls, d: dict) -> "LadderStep":
        return cls(d["step"], tuple(d["rgb"]), d["rel_error"], _opt_tuple(d.get("stderr")), d.get("pairs"),
                   d.get("z"), dict(d["confirm"]) if "confirm" in d else None)


@dataclass(frozen=True)
class MaterialParams:
    """The model's parameters of a case's material."""

    base_color: tuple
    roughness: float
    metallic: float
    specular: bool = True  # False: a Lambertian material (no specular lobe); absent before schema version 5

    def to_json(self) -> dict:
        return {"base_color": list(self.base_color), "roughness": self.roughness, "metallic": self.metallic,
                "specular": bool(self.specular)}

    @classmethod
    def from_json(cls, d: dict) -> "MaterialParams":
        return cls(tuple(d["base_color"]), d["roughness"], d["metallic"], bool(d.get("specular", True)))


@dataclass(frozen=True)
class CaseRecord:
    """An angle case: one material seen from (theta, phi) under one env map, GT against real time.

    ``reference`` holds the exact diffuse term (``diffuse_rgb``); ``error`` the scores
    (:func:`validation.analysis.scoring.error_record` and the parts :mod:`validation.cases.angle`
    adds); ``physical`` the physical counterpart (suites with ``physical``); ``ladder`` the
    approximation ladder (suites with ``ladder``); ``exact`` the exact reference and its check of the
    GT (suites with the ladder or ``cross_check``); ``gt_suspect`` whether that check failed twice,
    independently (:func:`validation.analysis.gt_check.is_suspect`); ``footprint`` what the
    env map's lights do across the GT's footprint (cases with lights:
    :meth:`validation.cases.angle.AngleCases.footprint`). The optional ones are left out when None.
    """

    material: str
    material_params: MaterialParams
    envmap: str
    theta_deg: float
    phi_deg: float
    gt: GTRecord
    rt: RTRecord
    reference: dict
    error: dict
    physical: dict | None = None
    ladder: tuple | None = None
    exact: ExactRecord | None = None
    gt_suspect: bool = False
    footprint: dict | None = None
    stages: dict | None = None

    def to_json(self) -> dict:
        out = {"material": self.material, "material_params": self.material_params.to_json(),
               "envmap": self.envmap, "theta_deg": self.theta_deg, "phi_deg": self.phi_deg,
               "gt": self.gt.to_json(), "rt": self.rt.to_json(), "reference": copy.deepcopy(self.reference),
               "error": copy.deepcopy(self.error), "gt_suspect": bool(self.gt_suspect)}
        if self.physical is not None:
            out["physical"] = copy.deepcopy(self.physical)
        if self.ladder is not None:
            out["ladder"] = [s.to_json() for s in self.ladder]
        if self.exact is not None:
            out["exact"] = self.exact.to_json()
        if self.footprint is not None:
            out["footprint"] = copy.deepcopy(self.footprint)
        if self.stages is not None:
            out["stages"] = copy.deepcopy(self.stages)
        return out

    @classmethod
    def from_json(cls, d: dict) -> "CaseRecord":
        ladder, exact = d.get("ladder"), d.get("exact")
        return cls(d["material"], MaterialParams.from_json(d["material_params"]), d["envmap"], d["theta_deg"],
                   d["phi_deg"], GTRecord.from_json(d["gt"]), RTRecord.from_json(d["rt"]),
                   copy.deepcopy(d["reference"]), copy.deepcopy(d["error"]), copy.deepcopy(d.get("physical")),
                   None if ladder is None else tuple(LadderStep.from_json(s) for s in ladder),
                   None if exact is None else ExactRecord.from_json(exact), bool(d.get("gt_suspect", False)),
                   copy.deepcopy(d.get("footprint")), copy.deepcopy(d.get("stages")))


@dataclass(frozen=True)
class EnvmapRecord:
    """An env map as a run saw it: its file, size, precomputation times (s), display exposure, a PNG
    thumbnail (base64; None in schema version 1 files), with ``ldr.capture`` what the LDR capture
    kept (``realtime_model.inverse_tone_mapping.CaptureStats``), and the virtual lights that shine with
    it (tables of :func:`validation.cases.views.light_json`; None in schema version 1 files)."""

    name: str
    file: str
    rotation_deg: float
    width: int
    height: int
    precompute_seconds: dict
    display_exposure: float
    thumbnail_png: str | None = None
    ldr_capture: dict | None = None
    lights: tuple | None = None
    stages: tuple | None = None  # the precomputed stages; None in files before schema version 5
    engine: dict | None = None  # engine-made data scored instead of the model's (validation.cases.engine_data)
    negatives_clamped: dict | None = None  # texels within compression noise set to 0 (validation.io.exr.clamp_noise)
    ldr_frame: dict | None = None  # an 8-bit camera frame's inverse tone mapping (validation.cases.angle)

    def to_json(self) -> dict:
        out = {"name": self.name, "file": self.file, "rotation_deg": self.rotation_deg, "width": self.width,
               "height": self.height, "precompute_seconds": dict(self.precompute_seconds),
               "display_exposure": self.display_exposure}
        if self.thumbnail_png is not None:
            out["thumbnail_png"] = self.thumbnail_png
        if self.ldr_capture is not None:
            out["ldr_capture"] = dict(self.ldr_capture)
        if self.lights is not None:
            out["lights"] = [copy.deepcopy(x) for x in self.lights]
        if self.stages is not None:
            out["stages"] = list(self.stages)
        if self.engine is not None:
            out["engine"] = copy.deepcopy(self.engine)
        if self.negatives_clamped is not None:
            out["negatives_clamped"] = dict(self.negatives_clamped)
        if self.ldr_frame is not None:
            out["ldr_frame"] = dict(self.ldr_frame)
        return out

    @classmethod
    def from_json(cls, d: dict) -> "EnvmapRecord":
        ldr = d.get("ldr_capture")
        return cls(d["name"], d["file"], d["rotation_deg"], d["width"], d["height"], dict(d["precompute_seconds"]),
                   d["display_exposure"], d.get("thumbnail_png"), None if ldr is None else dict(ldr),
                   None if d.get("lights") is None else tuple(copy.deepcopy(x) for x in d["lights"]),
                   None if d.get("stages") is None else tuple(d["stages"]))
