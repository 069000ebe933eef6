"""Mitsuba in the one variant a decorval process uses.

``from .variant import mi`` gives Mitsuba with :data:`VARIANT` set, after the libLLVM check of
:mod:`realtime_model._dr` (which must precede drjit's first import). decorval's plugins are
registered by :func:`validation.gt.plugins.register`, not by importing anything.

:data:`VARIANT` is ``llvm_ad_rgb`` (the CPU) unless ``DECORVAL_GT_VARIANT`` (``decorval run
--gt-variant``) says ``cuda_ad_rgb`` (an NVIDIA GPU). The GT plugin runs the formulas of
:mod:`realtime_model` on the variant's own array types, so a CUDA variant puts the real-time model on
drjit's CUDA backend too (``DECORVAL_BACKEND=cuda``); without a CUDA device the variant is refused
with one line (:class:`realtime_model.BackendError`).
"""
import os

from realtime_model import BackendError, ensure_llvm

from ..config.bounds import GT_VARIANT_ENV as ENV_VAR, GT_VARIANTS as VARIANTS

#: The Mitsuba variant of all GT renders of this process.
VARIANT = os.environ.get(ENV_VAR, "").strip() or VARIANTS[0]
if VARIANT not in VARIANTS:
    raise BackendError(f"{ENV_VAR}={VARIANT!r} (--gt-variant): allowed are {', '.join(VARIANTS)}")
if VARIANT.startswith("cuda"):
    try:
        ensure_llvm()  # keeps drjit off a libLLVM that aborts, should anything run on the CPU
    except BackendError:
        pass
    import drjit as _drjit
    if not _drjit.has_backend(_drjit.JitBackend.CUDA):
        raise BackendError(f"--gt-variant {VARIANT}: drjit finds no CUDA device or driver on this machine; "
                           f"use {VARIANTS[0]} (the CPU, the default)")
    backend = os.environ.get("DECORVAL_BACKEND", "").strip().lower()
    if backend not in ("", "cuda"):
        raise BackendError(f"--gt-variant {VARIANT} with DECORVAL_BACKEND={backend}: the GT plugin runs the real-time "
                           f"model's formulas on the variant's arrays; unset DECORVAL_BACKEND")
    import sys as _sys
    if "realtime_model._dr" in _sys.modules and _sys.modules["realtime_model._dr"].BACKEND != "cuda":
        raise BackendError(f"--gt-variant {VARIANT}: the real-time model was already loaded on the CPU in this "
                           f"process; set {ENV_VAR} before decorval starts")
    os.environ["DECORVAL_BACKEND"] = "cuda"

import realtime_model._dr  # noqa: E402,F401  (libLLVM check; must precede the first drjit import)
import mitsuba as mi  # noqa: E402

mi.set_variant(VARIANT)
# the measured conductor spectra (data/ior/*.spd) ship inside the mitsuba package
mi.file_resolver().append(os.path.dirname(mi.__file__))
