"""``results.json``: the raw, versioned record of a run, written after every finished case.

Its layout is the JSON Schema (draft 2020-12) ``results.schema.json`` beside this module; the
records in it are typed by :mod:`.angle` (``cases``, ``envmaps``) and :mod:`.image` (``images``).
In short: the suite, the versions of the code and libraries, the real-time and GT settings, one
record per env map, the start and end times, one record per angle case (GT, real-time value and
terms, exact diffuse term, errors, and with the suite's options the physical counterpart and the
approximation ladder), one per image case, and the summaries (accuracy and cost, GT noise, image
noise, the Pareto sweep, the stability checks). ``finished`` is null until the run is complete.

Beside it, ``cases.jsonl`` (and ``images.jsonl``) gets one line per case the moment the case is
finished (append-only, so a long run loses nothing), while ``results.json`` is rewritten atomically
(:func:`validation.io.files.write_json`) every few seconds and at the end; an interrupted run leaves
the last complete state of both on disk.

Versions: 2 added the env maps' ``thumbnail_png`` and ``lights``, the image cases' ``files.gt_png``,
``rt_png`` and ``error_png`` and the angle cases' ``physical.fresnel_grazing``. 3 changed the GT of the
angle cases (its footprint on the table is a small square at every theta, ``gt_settings.footprint_m``
and ``camera``), and added the suite's ``cross_check``, the cases' ``gt_suspect``, ``exact`` (the exact
reference, whose Monte Carlo data were in the ladder's ``exact`` step before) and ``footprint``, and the
run's ``gt_check``. 4 added the suite's ``sha256`` (of the suite file), ``gt_seed`` and ``gate`` (its
``[gate]`` table, optional), which ``decorval compare`` reads. 5 added the stages each case ran (its
``stages``: the model's and the GT's BSDF) and each env map's precomputation built (``stages``), the
materials' ``specular`` (false: Lambertian) and the kernel counts' ``unaligned``. :func:`read_results` reads all five
(gzipped too, as baselines keep them): an older file is validated against the same schema with the
keys added since optional, its ladder's ``exact`` step holding the Monte Carlo data (and its
``schema_version``), and returned as it is.
"""
from __future__ import annotations

import gzip
import json
import math
import zlib
from functools import lru_cache
from importlib import resources
from pathlib import Path

from ..io.errors import InputError
from ..io.files import read_input

SCHEMA_VERSION = 5
#: The version of ``sweep.json`` (:mod:`validation.run.sweep`), which has its own layout.
SWEEP_SCHEMA_VERSION = 1
#: The versions :func:`read_results` reads.
READABLE_VERSIONS = (1, 2, 3, 4, 5)
#: The required keys each ``$def`` of the schema gained in a version (optional when reading older files).
ADDED_IN = {
    2: {"envmap": ("thumbnail_png", "lights"), "image_files": ("gt_png", "rt_png", "error_png"),
        "physical": ("fresnel_grazing",)},
    3: {"suite": ("cross_check",), "gt_settings": ("footprint_m", "camera"), "case": ("gt_suspect",)},
    4: {"suite": ("sha256", "gt_seed")},
    5: {"envmap": ("stages",), "case": ("stages",), "image": ("stages",), "material_params": ("specular",),
        "kernel_counts": ("unaligned",)},
}
#: Longest message of a schema error in :func:`read_results`'s one line (the instance can be a whole table).
MESSAGE_CHARS = 200


@lru_cache(maxsize=None)
def _schema_text() -> str:
    return resources.files(__package__).joinpath("results.schema.json").read_text()


def results_schema(version: int = SCHEMA_VERSION) -> dict:
    """The JSON Schema of ``results.json`` of ``version`` (a fresh copy): for an older version, the keys of
    :data:`ADDED_IN` since are optional, ``schema_version`` is that version and (before 3) the ladder's
    ``exact`` step holds the Monte Carlo data."""
    if version not in READABLE_VERSIONS:
        raise ValueError(f"results schema version {version!r}: allowed: {READABLE_VERSIONS}")
    schema = json.loads(_schema_text())
    schema["properties"]["schema_version"] = {"const": version}
    for added, defs in ADDED_IN.items():
        if version < added:
            for name, keys in defs.items():
                d = schema["$defs"][name]
                d["required"] = [k for k in d["required"] if k not in keys]
    if version < 3:
        step = schema["$defs"]["ladder_step"]
        del step["not"]
        step["if"] = {"required": ["step"], "properties": {"step": {"const": "exact"}}}
        step["then"] = {"required": ["stderr", "pairs", "z"]}
    return schema


@lru_cache(maxsize=None)
def _validator(version: int):
    from jsonschema import Draft202012Validator
    return Draft202012Validator(results_schema(version))


@lru_cache(maxsize=None)
def _record_validator(kind: str):
    from jsonschema import Draft202012Validator
    schema = results_schema(SCHEMA_VERSION)
    return Draft202012Validator({"$ref": f"#/$defs/{kind}", "$defs": schema["$defs"]})


def record_error(record, kind: str) -> str | None:
    """The first schema error of one journal record (``kind`` ``"case"`` or ``"image"``), or None if valid:
    what a resumed run checks before it takes a record as finished."""
    error = next(iter(_record_validator(kind).iter_errors(record)), None)
    return None if error is None else f"{_json_path(error)}: {' '.join(error.message.split())[:MESSAGE_CHARS]}"


def _json_path(error) -> str:
    return "$" + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)


def schema_error(data, version: int = SCHEMA_VERSION) -> str | None:
    """``"<JSON path>: <message>"`` of the first error (jsonschema's best match) of ``data`` against the
    schema of ``version``, or None if it is valid.
    """
    from jsonschema.exceptions import best_match
    error = best_match(_validator(version).iter_errors(data))
    if error is None:
        return None
    msg = " ".join(error.message.split())
    if len(msg) > MESSAGE_CHARS:  # the instance comes first, what is wrong with it last: keep both ends
        msg = msg[:MESSAGE_CHARS // 3] + " ... " + msg[-(2 * MESSAGE_CHARS // 3):]
    return f"{_json_path(error)}: {msg}"


def _not_json(name: str):
    raise ValueError(f"{name} is not a JSON number: decorval writes NaN and infinity as null and lists them")


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(f"{text[:40]} is beyond float64 (read as infinity): not a number decorval writes")
    return v


#: The largest results file read, as stored and once unzipped (a nightly run writes about 20 MB).
MAX_RESULTS_BYTES = 2 ** 30


def _gunzip(raw: bytes, limit: int) -> bytes:
    """``gzip.decompress(raw)``, refusing more than ``limit`` bytes of output (a gzip bomb) with a ValueError."""
    d = zlib.decompressobj(16 + zlib.MAX_WBITS)
    out = d.decompress(raw, limit + 1)
    if len(out) > limit or d.unconsumed_tail:
        raise ValueError(f"more than {limit} bytes once unzipped")
    if not d.eof:
        raise EOFError("the gzip stream is cut short")
    return out


def read_results(path) -> dict:
    """Read a results file (``.json``, or gzipped ``.json.gz`` as baselines keep it) of a schema version in
    :data:`READABLE_VERSIONS`; raise
    :class:`~validation.io.errors.InputError`, one line naming the file, if it is not one (with the JSON path
    and message of the first schema error)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a directory without results.json")
    raw = read_input(path, "results file", MAX_RESULTS_BYTES)
    try:
        data = json.loads(_gunzip(raw, MAX_RESULTS_BYTES) if path.suffix == ".gz" else raw, parse_constant=_not_json,
                          parse_float=_finite_float)
    except RecursionError:
        raise InputError(f"{path}: not a results file (JSON nested too deeply)") from None
    except (json.JSONDecodeError, UnicodeDecodeError, gzip.BadGzipFile, EOFError, zlib.error, ValueError) as exc:
        raise InputError(f"{path}: not valid {'gzipped ' if path.suffix == '.gz' else ''}JSON "
                         f"({' '.join(str(exc).split())})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: not a results file (a JSON object with schema_version expected, "
                         f"got a {type(data).__name__})")
    if data.get("kind") == "sweep":
        raise InputError(f"{path}: a sweep (sweep.json), not the results of a run")
    version = data.get("schema_version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        raise InputError(f"{path}: schema_version {version!r}: this decorval reads results of schema version "
                         f"{', '.join(map(str, READABLE_VERSIONS[:-1]))} or {READABLE_VERSIONS[-1]}")
    error = schema_error(data, version)
    if error is not None and data.get("non_finite"):
        bad = data["non_finite"]
        raise InputError(f"{path}: the run that wrote it produced {len(bad)}{'+' if len(bad) >= 100 else ''} NaN or "
                         f"infinite values (first: {bad[0]}; all under non_finite), written as null where numbers "
                         f"belong: a bug to find, not results to report ({error})")
    if error is not None:
        raise InputError(f"{path}: not a valid results file (schema version {version}): {error}")
    return data
