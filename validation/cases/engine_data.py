"""An engine's precomputation in place of the model's own: what the run then scores, through the same ladder.

:func:`with_engine_data` replaces, in a map's :class:`realtime_model.pipeline.Precomputed`:

- the SH stage by the engine's irradiance coefficients E (:mod:`validation.engine.sh`, read when the
  suite was parsed): ``irradiance_sh`` = E, ``sh_coeffs`` = E / A_l, and no 4x4 matrices, so the
  shading evaluates :math:`\\sum_k E_k y_k(n)` exactly (the model's own export, read back, gives its
  own irradiance to float32 rounding);
- the dual paraboloid by the engine's levels (:func:`realtime_model.dual_paraboloid.from_levels`), at
  their own resolution;
- the LUT by the engine's image, as stored (no ``lut.precision`` rounding on top).

The ladder's ``sh_diffuse``, ``dp_filtered``/``split_sum`` and ``lut_storage`` steps then show the error
each engine stage causes. :func:`engine_record` is what ``results.json`` says was used.
"""
from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from realtime_model import dual_paraboloid as _dp
from realtime_model import pipeline as _pipe

from ..engine import images as _images
from ..engine import sh as _sh
from ..io.files import file_digest


def with_engine_data(pre, engine, lut):
    """``pre`` with the SH and dual paraboloid of ``engine`` (:class:`validation.config.engine.EngineData`, or
    None) and the LUT ``lut`` (:class:`validation.config.engine.EngineLUT`, or None) in place of its own;
    stages ``pre`` left out stay out. With ``specular.method = "prefiltered"`` the chain is prefiltered again
    from the engine's dual paraboloid."""
    changes = {}
    if engine is not None and engine.sh is not None and "sh" in pre.stages:
        E = np.array(engine.sh.E, dtype=np.float64)
        changes.update(irradiance_sh=E, sh_coeffs=E / _sh.A_K[:, None], irradiance_matrices=None)
    if engine is not None and engine.dp_levels is not None and "dual_paraboloid" in pre.stages:
        changes["dp"] = _dp.from_levels(_images.read_dp_levels(engine.dp_levels))
        if pre.prefiltered is not None:  # the prefiltered technique filters the engine's chain, not decorval's
            changes["prefiltered"] = _pipe.prefilter(changes["dp"], pre.settings)
    if lut is not None and "lut" in pre.stages:
        changes["lut"] = _images.read_lut(lut.file, lut.axes)
    return dataclasses.replace(pre, **changes) if changes else pre


def engine_digest(engine) -> str:
    """SHA-256 over the files of an env map's engine data (``""`` for none): part of a run's signature."""
    if engine is None:
        return ""
    parts = [file_digest(engine.sh.file)] if engine.sh is not None else []
    if engine.dp_levels is not None:
        parts += [f"{p.name}:{file_digest(p)}" for p in sorted(Path(engine.dp_levels).glob("level*_*.exr"))]
    return hashlib.sha256(" ".join(parts).encode()).hexdigest()


def engine_record(engine, lut, dp=None) -> dict | None:
    """``envmaps[].engine`` of ``results.json``: the files scored instead of decorval's own, or None; ``dp``: the
    dual paraboloid the harness built from the engine's levels (its size, without reading them again)."""
    out = {}
    if engine is not None and engine.sh is not None:
        out["sh"] = {"file": engine.sh.file, "format": engine.sh.format, "sha256": file_digest(engine.sh.file)}
    if engine is not None and engine.dp_levels is not None:
        if dp is None:
            levels = _images.read_dp_levels(engine.dp_levels)
            resolution, n = int(levels[0].shape[1]), len(levels)
        else:
            resolution, n = int(dp.resolution), int(dp.levels)
        out["dual_paraboloid"] = {"folder": engine.dp_levels, "resolution": resolution, "levels": n}
    if lut is not None:
        out["lut"] = {"file": lut.file, "axes": lut.axes, "sha256": file_digest(lut.file)}
    return out or None
