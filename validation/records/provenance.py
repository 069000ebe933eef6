"""The versions a run or a bench was made with, read from the installed distributions (nothing imported)."""
from __future__ import annotations

import platform
from importlib import metadata

from .. import __version__


def versions() -> dict:
    """decorval, mitsuba, drjit, numpy and Python versions."""
    def v(dist):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return None
    return {"decorval": __version__, "mitsuba": v("mitsuba"), "drjit": v("drjit"), "numpy": v("numpy"),
            "python": platform.python_version()}
