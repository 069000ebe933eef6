"""The typed record of an image case: a decor under an environment from a named view, GT against real time.

Like the angle records (:mod:`.angle`), :class:`ImageRecord` is a frozen dataclass whose ``to_json()``
is the table written under ``images`` in ``results.json`` (and to ``images.jsonl``) and whose
``from_json(d)`` rebuilds it; its layout is the ``image`` ``$def`` of ``results.schema.json``.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass


@dataclass(frozen=True)
class ImageRecord:
    """One image case.

    ``light`` is the view's flashlight (position, target, intensity, cutoff_angle, beam_width) or None;
    ``metrics`` those of :func:`validation.analysis.image_metrics.image_metrics` (real time against GT),
    ``noise_floor`` the same metrics of a second, independent GT against the first; ``physical`` the
    physical counterpart (bsdf, conductor, ``model_error`` and ``total_error`` metrics) or None;
    ``files`` the paths, relative to the results directory, of the EXRs and PNGs the case wrote.
    """

    decor: str
    envmap: str
    view: str
    eye: tuple
    light: dict | None
    width: int
    height: int
    spp: int
    seed: int
    exposure: float
    gt_seconds: float
    rt_seconds: float
    gt_cached: bool
    metrics: dict
    noise_floor: dict
    physical: dict | None
    files: dict
    stages: dict | None = None  # what the case ran (as an angle case's ``stages``); None before schema version 5

    def to_json(self) -> dict:
        return {"decor": self.decor, "envmap": self.envmap, "view": self.view, "eye": list(self.eye),
                "light": copy.deepcopy(self.light), "width": self.width, "height": self.height, "spp": self.spp,
                "seed": self.seed, "exposure": self.exposure, "gt_seconds": self.gt_seconds,
                "rt_seconds": self.rt_seconds, "gt_cached": self.gt_cached, "metrics": dict(self.metrics),
                "noise_floor": dict(self.noise_floor), "physical": copy.deepcopy(self.physical),
                "files": dict(self.files), **({} if self.stages is None else {"stages": copy.deepcopy(self.stages)})}

    @classmethod
    def from_json(cls, d: dict) -> "ImageRecord":
        return cls(d["decor"], d["envmap"], d["view"], tuple(d["eye"]), copy.deepcopy(d["light"]), d["width"],
                   d["height"], d["spp"], d["seed"], d["exposure"], d["gt_seconds"], d["rt_seconds"],
                   d["gt_cached"], dict(d["metrics"]), dict(d["noise_floor"]), copy.deepcopy(d["physical"]),
                   dict(d["files"]), copy.deepcopy(d.get("stages")))
