"""Mitsuba in the one variant decorval uses.

``from .variant import mi`` gives Mitsuba with :data:`VARIANT` set, after the libLLVM check of
:mod:`realtime_model._dr` (which must precede drjit's first import). decorval's plugins are
registered by :func:`validation.gt.plugins.register`, not by importing anything.
"""
import os

import realtime_model._dr  # noqa: F401  (libLLVM check; must precede the first drjit import)
import mitsuba as mi

#: The Mitsuba variant of all GT renders (CPU, LLVM JIT, RGB).
VARIANT = "llvm_ad_rgb"

mi.set_variant(VARIANT)
# the measured conductor spectra (data/ior/*.spd) ship inside the mitsuba package
mi.file_resolver().append(os.path.dirname(mi.__file__))
