"""decorval's Mitsuba plugins, registered explicitly: the ``decor_ggx`` BSDF and the ``decor_rt`` integrator.

:func:`load` registers them (once) before it builds any scene or plugin, so that nothing depends on the
order of imports.
"""
import gc

from . import decor_ggx, decor_rt
from .variant import mi

_registered = []


def register() -> None:
    """Register ``decor_ggx`` (:mod:`.decor_ggx`) and ``decor_rt`` (:mod:`.decor_rt`) with Mitsuba (idempotent)."""
    if not _registered:
        decor_ggx.register()
        decor_rt.register()
        _registered.append(True)


def load(scene: dict):
    """``mi.load_dict`` of a scene or plugin dict, with decorval's plugins registered first.

    Loaded on the calling thread (``parallel=False``): Mitsuba's parallel loading instantiated the
    ``envmap`` emitter from decorval's Bitmap with a ``std::bad_alloc`` in about one fresh process in 25;
    the scenes are a handful of plugins, so nothing is lost."""
    register()
    return mi.load_dict(scene, parallel=False)


def load_scene(scene: dict):
    """:func:`load` of a whole scene, once the scenes no longer referenced are freed.

    Every live Mitsuba object is in drjit's registry, and a kernel names the registry IDs of the objects it
    calls. A scene of decorval's Python plugins is freed by the garbage collector, not when its last
    reference goes (the plugin and its Python half refer to each other), so without a collection first the
    new scene's objects take new IDs, and kernels of the same structure are traced and compiled again (one
    per view of an image case, or per material), none of them found in drjit's disk cache by the next run.
    """
    gc.collect()
    return load(scene)
