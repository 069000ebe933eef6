"""The versions a run or a bench was made with, read from the installed distributions, and drjit's CPU target."""
from __future__ import annotations

import platform
from importlib import metadata

from .. import __version__


def versions() -> dict:
    """decorval, mitsuba, drjit, numpy and Python versions, and the code drjit's CPU backend compiles
    (:func:`llvm_target`)."""
    def v(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return None
    return {"decorval": __version__, "mitsuba": v("mitsuba"), "drjit": v("drjit"), "numpy": v("numpy"),
            "python": platform.python_version(), "llvm_target": llvm_target()}


def llvm_target() -> str | None:
    """``DECORVAL_LLVM_TARGET`` as drjit's CPU backend compiles it, e.g. ``native: icelake-server, 16 lanes``
    (a kernel's last float32 bits depend on it: :mod:`realtime_model._dr`); ``None`` without that backend. The one
    thing here that imports: the backend's module, which every run and bench has loaded already."""
    from realtime_model import _dr
    if not _dr.backend_available("llvm"):
        return None
    cpu, lanes = _dr.llvm_target()
    return f"{_dr.LLVM_TARGET}: {cpu}, {lanes} lanes"
