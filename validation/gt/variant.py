"""Mitsuba in the one variant decorval uses, and the explicit registration of decorval's plugins.

``from .variant import mi`` gives Mitsuba with :data:`VARIANT` set (after the libLLVM check of
:mod:`realtime_model._dr`, which must precede drjit's first import). The plugins ``decor_ggx``
(:mod:`.decor_ggx`) and ``decor_rt`` (:mod:`.decor_rt`) are registered by :func:`register`, which
:func:`load` calls before it builds any scene: nothing depends on the order of imports.
"""
import os

import realtime_model._dr  # noqa: F401  (libLLVM check; must precede the first drjit import)
import mitsuba as mi

#: The Mitsuba variant of all GT renders (CPU, LLVM JIT, RGB).
VARIANT = "llvm_ad_rgb"

mi.set_variant(VARIANT)
# the measured conductor spectra (data/ior/*.spd) ship inside the mitsuba package
mi.file_resolver().append(os.path.dirname(mi.__file__))

_registered = False


def register() -> None:
    """Register the ``decor_ggx`` BSDF and the ``decor_rt`` integrator with Mitsuba (once; idempotent)."""
    global _registered
    if _registered:
        return
    from . import decor_ggx, decor_rt
    decor_ggx.register()
    decor_rt.register()
    _registered = True


def load(scene: dict):
    """``mi.load_dict`` of a scene or plugin dict, with decorval's plugins registered first."""
    register()
    return mi.load_dict(scene)
