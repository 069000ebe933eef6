"""``results.json``: the raw, versioned record of a run, written after every finished case.

Layout (``schema_version`` 1)::

    {
      "schema_version": 1,
      "suite": {"name", "file", "spp", "gt_pixels"},
      "versions": {"decorval", "mitsuba", "drjit", "numpy", "python"},
      "settings": {... real-time settings ...},
      "gt_settings": {"integrator", "pixels", "patch_half_size", "sampler"},
      "envmaps": [{"name", "file", "rotation_deg", "width", "height", "precompute_seconds"}],
      "started": ISO time, "finished": ISO time or null,
      "cases": [{
          "material": name, "material_params": {"base_color", "roughness", "metallic"},
          "envmap": name, "theta_deg", "phi_deg",
          "gt": {"rgb", "stderr", "luminance", "stderr_luminance", "spp", "pixels", "seconds", "seed"},
          "rt": {"rgb", "diffuse", "specular", "seconds", "settings"},
          "reference": {"diffuse_rgb"},      # exact diffuse term (float64 quadrature of E)
          "error": {"rel": {"luminance", "rgb"}, "abs": {"luminance", "rgb"}, "z", "gt_rel_stderr",
                    "sh_diffuse_rel",      # part of rel.luminance due to the SH diffuse term
                    "marginal": {step: change of rel error}},   # with the ladder
          "ladder": [{"step", "rgb", "rel_error"}, ...]      # suites with ladder = true;
                    # steps gt, exact (+ stderr, pairs, z), sh_diffuse, dp_filtered, split_sum, lut_storage
      }, ...]
    }

Beside it, ``cases.jsonl`` gets one line per case the moment the case is
finished (append-only, so a long run loses nothing), while ``results.json`` is
rewritten atomically (:func:`validation.io.files.write_json`) every few seconds and at the
end; an interrupted run leaves the last complete state of both on disk.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..io.errors import InputError

SCHEMA_VERSION = 1


def read_results(path) -> dict:
    """Read a results file; raise ``ValueError`` (one line) if it is not a results file of this schema."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such results file") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("schema_version") != SCHEMA_VERSION:
        raise InputError(f"{path}: schema_version: expected {SCHEMA_VERSION}, got "
                         f"{data.get('schema_version') if isinstance(data, dict) else None!r}")
    return data
