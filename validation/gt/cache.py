"""GT renders cached on disk by a content hash of everything that determines them.

The key of a render is the SHA-256 of a canonical JSON document holding the render's own plain data
(:meth:`validation.gt.scene.AngleRender.key_doc`, :func:`validation.gt.image_scene.image_key_doc`:
the env map's *content* hash and rotation, BSDF, lights, view, spp, film, seed), the Mitsuba variant
(:data:`validation.gt.variant.VARIANT`: a GPU's GT is not the CPU's to the bit) and the GT code
(:func:`code_digest`: the sources of :mod:`validation.gt`, the EXR reader, the
:data:`GT_MODEL_MODULES` of :mod:`realtime_model` that the GT imports, and the mitsuba, drjit and
numpy versions).

An entry is ``<key[:2]>/<key>.json`` (an angle case's :class:`~validation.records.angle.GTRecord`) or
``<key[:2]>/<key>.npz`` with a ``.npz.json`` beside it (an image's arrays), written atomically with a
SHA-256 of its payload; an entry that does not parse, has the wrong key or checksum, or the wrong
format version is reported as damaged, ignored and rewritten by the next render. :func:`through` is
the one cache-through of both kinds.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

from ..io.files import atomic_write, read_input, source_digest

FORMAT_VERSION = 3
#: Environment variable naming the cache directory (default ``~/.cache/decorval/gt``).
ENV_VAR = "DECORVAL_GT_CACHE"
#: The modules of :mod:`realtime_model` that :mod:`validation.gt` imports (a test holds the list to the
#: imports): their sources are part of every key.
GT_MODEL_MODULES = ("realtime_model/microfacet.py", "realtime_model/importance_sampling.py",
                    "realtime_model/lights.py", "realtime_model/off_axis.py", "realtime_model/pipeline.py",
                    "realtime_model/tone_mapping.py", "realtime_model/_dr.py")


def default_dir() -> Path:
    return Path(os.environ.get(ENV_VAR) or Path.home() / ".cache" / "decorval" / "gt")


_CODE: list = []


def code_digest() -> str:
    """SHA-256 over the GT sources (module docstring) and the versions of mitsuba, drjit and numpy."""
    if not _CODE:
        h = hashlib.sha256(source_digest("validation/gt", "validation/io/exr.py", *GT_MODEL_MODULES).encode())
        h.update(" ".join(f"{d} {metadata.version(d)}" for d in ("mitsuba", "drjit", "numpy")).encode())
        _CODE.append(h.hexdigest())
    return _CODE[0]


def plain(v):
    """A JSON-able copy of ``v`` (dataclasses become tables with their type's name)."""
    if dataclasses.is_dataclass(v):
        return {"__type__": type(v).__name__, **{k: plain(x) for k, x in dataclasses.asdict(v).items()}}
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, (str, bool, int, float)) or v is None:
        return v
    raise TypeError(f"cannot key a GT render on a {type(v).__name__}")


def _sha(b: bytes) -> str:
    return hashlib.sha256(b).hexdigest()


#: The largest cache entry read (an image case's arrays at 4096 pixels wide are ~100 MB).
MAX_ENTRY_BYTES = 2 ** 31


class GTCache:
    """A directory of cached GT renders (module docstring); counts its hits, misses and damaged entries."""

    def __init__(self, root=None, progress=sys.stderr):
        self.root = Path(root) if root is not None else default_dir()
        self.progress = progress
        self.hits = self.misses = self.damaged = self.unwritable = 0

    def key(self, doc: dict) -> str:
        """The key of a render described by the plain document ``doc``, with the GT code's digest."""
        from .variant import VARIANT  # a GPU's GT is not the CPU's to the bit
        full = {"format": FORMAT_VERSION, "code": code_digest(), "variant": VARIANT, **plain(doc)}
        return _sha(json.dumps(full, sort_keys=True).encode())

    def _path(self, key: str, suffix: str) -> Path:
        return self.root / key[:2] / f"{key}{suffix}"

    def _damaged(self, p: Path) -> None:
        self.damaged += 1
        if self.progress is not None:
            print(f"decorval: GT cache entry {p} is damaged; rendering it again", file=self.progress, flush=True)

    def get(self, key: str):
        """The payload (a table) of a cached angle render, or None (absent or damaged)."""
        p = self._path(key, ".json")
        if not p.exists():
            return None
        try:
            doc = json.loads(read_input(p, "GT cache entry", MAX_ENTRY_BYTES))
            payload = doc["result"]
            if (doc.get("format") == FORMAT_VERSION and doc.get("key") == key
                    and doc.get("sha256") == _sha(json.dumps(payload, sort_keys=True).encode())):
                return payload
        except (ValueError, KeyError, TypeError, OSError):
            pass
        self._damaged(p)
        return None

    def put(self, key: str, payload: dict) -> None:
        doc = {"format": FORMAT_VERSION, "key": key, "result": payload,
               "sha256": _sha(json.dumps(payload, sort_keys=True).encode())}
        self._write(self._path(key, ".json"), json.dumps(doc).encode())

    def get_arrays(self, key: str):
        """Cached arrays of an image render (``{name: ndarray}``), or None (absent or damaged)."""
        p, meta = self._path(key, ".npz"), self._path(key, ".npz.json")
        if not p.exists():
            return None
        try:
            raw = read_input(p, "GT cache entry", MAX_ENTRY_BYTES)
            doc = json.loads(read_input(meta, "GT cache entry", MAX_ENTRY_BYTES))
            if doc.get("key") == key and doc.get("sha256") == _sha(raw):
                with np.load(io.BytesIO(raw)) as z:
                    return {k: z[k] for k in z.files}
        except (ValueError, OSError, KeyError):
            pass
        self._damaged(p)
        return None

    def put_arrays(self, key: str, arrays: dict) -> None:
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        raw = buf.getvalue()
        self._write(self._path(key, ".npz"), raw)
        self._write(self._path(key, ".npz.json"),
                    json.dumps({"format": FORMAT_VERSION, "key": key, "sha256": _sha(raw)}).encode())

    def _write(self, p: Path, data: bytes) -> None:
        """Store an entry; one that cannot be stored (a folder or a full disk in its place) is said and skipped:
        the render it holds is in the run's results either way."""
        try:
            atomic_write(p, data)
        except OSError as exc:
            self.unwritable += 1
            if self.progress is not None and self.unwritable == 1:
                print(f"decorval: GT cache entry {p} cannot be written ({exc.strerror or exc}); going on without "
                      f"it", file=self.progress, flush=True)


def through(cache: GTCache | None, doc: dict, render, result_type=None):
    """``render()`` through ``cache`` (None: always render), keyed on the plain document ``doc``.

    ``result_type``: the record type that ``render`` returns (an angle render's
    :class:`~validation.records.angle.GTRecord`, stored as its JSON); None: ``render`` returns the
    ``{name: ndarray}`` of an image. Returns ``(result, cached)``.
    """
    if cache is None:
        return render(), False
    key = cache.key(doc)
    hit = _usable(cache, key, result_type)
    if hit is not None:
        cache.hits += 1
        return hit, True
    cache.misses += 1
    result = render()
    if result_type is None:
        cache.put_arrays(key, result)
    else:
        cache.put(key, result.to_json())
    return result, False


def _usable(cache: GTCache, key: str, result_type):
    """The cached result of ``key`` if it is one of ``result_type`` (or arrays) with finite numbers, else None;
    an entry that passes its checksum but is not such a result (written by other code, or by hand) counts as
    damaged and is rendered again."""
    hit = cache.get_arrays(key) if result_type is None else cache.get(key)
    if hit is None:
        return None
    try:
        value = hit if result_type is None else result_type.from_json(hit)
        numbers = (list(hit.values()) if result_type is None
                   else [np.asarray(v, np.float64) for v in dataclasses.astuple(value)
                         if isinstance(v, (int, float, tuple)) and not isinstance(v, bool)])
        if all(np.all(np.isfinite(np.asarray(a, np.float64))) for a in numbers):
            return value
    except (KeyError, TypeError, ValueError, AttributeError):
        pass
    cache._damaged(cache._path(key, ".json" if result_type is not None else ".npz"))
    return None
