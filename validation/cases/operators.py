"""The dual paraboloid's resampling operators on disk, with the GT cache (``<GT cache>/dp-operators``).

An operator (:mod:`realtime_model.dp_resampling`) depends only on the map's size and rotation and the
``dp`` settings; building one takes seconds, applying it milliseconds. :class:`OperatorStore` keeps them
as ``.npz`` files named by a hash of their key, so a second run (or process) builds none. A file that
does not read back as the operator of its key (damaged, cut short, another version) is built again.
``DECORVAL_OPERATOR_CACHE`` names another folder for them (shared by runs whose GT caches differ: an
operator is the same whatever the renders).
"""
from __future__ import annotations

import hashlib
import io
from pathlib import Path

import numpy as np

from realtime_model.dp_resampling import ResamplingOperator

from ..io.files import atomic_write, read_input, source_digest

#: The sources an operator is made by: part of its file's name.
OPERATOR_SOURCES = ("realtime_model/dp_resampling.py", "realtime_model/dual_paraboloid.py", "realtime_model/envmap.py",
                    "realtime_model/_dr.py")
_CODE: list = []
#: The environment variable naming the operators' folder (default: ``dp-operators`` beside the GT cache).
ENV_VAR = "DECORVAL_OPERATOR_CACHE"
#: The largest operator file read back (a 512^2 paraboloid at 16^2 lookups is about 60 MB).
MAX_OPERATOR_BYTES = 2 ** 30


class OperatorStore:
    """Operators as ``.npz`` files in ``root`` (module docstring): ``load(key)`` and ``save(op)``."""

    def __init__(self, root):
        self.root = Path(root)

    def _path(self, key: tuple) -> Path:
        """The file of ``key``, named by a hash of the key and of the sources that build an operator, so that a
        change to how operators are made (or where a lookup reads) never reads an old one back."""
        if not _CODE:
            _CODE.append(source_digest(*OPERATOR_SOURCES))
        return self.root / f"{hashlib.sha256((repr(key) + _CODE[0]).encode()).hexdigest()[:32]}.npz"

    def load(self, key: tuple):
        """The stored operator of ``key``, or None (none stored, or not readable as that operator)."""
        p = self._path(key)
        if not p.is_file():
            return None
        try:
            with np.load(io.BytesIO(read_input(p, "operator", MAX_OPERATOR_BYTES)), allow_pickle=False) as z:
                return ResamplingOperator.from_arrays(z, key)
        except Exception:  # whatever keeps it from reading back as this operator: it is built again
            return None

    def save(self, op: ResamplingOperator) -> None:
        """Store ``op`` (atomically; a folder that cannot be written only costs a rebuild next time)."""
        buf = io.BytesIO()
        np.savez(buf, **op.to_arrays())
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            atomic_write(self._path(op.key), buf.getvalue())
        except OSError:
            pass


def store_beside(gt_cache) -> OperatorStore:
    """The operator store in the folder of a :class:`validation.gt.cache.GTCache` (its entries live in
    two-hex-digit sub-folders, so ``dp-operators`` is apart from them), or in the default GT cache's
    folder when a run has none (``--no-gt-cache`` turns off reusing renders; an operator is no render,
    only a function of the settings, and keeping it spares every later run the build)."""
    import os

    from ..gt.cache import default_dir
    if os.environ.get(ENV_VAR):
        return OperatorStore(Path(os.environ[ENV_VAR]).expanduser())
    root = Path(gt_cache.root) if gt_cache is not None else default_dir()
    return OperatorStore(root / "dp-operators")
