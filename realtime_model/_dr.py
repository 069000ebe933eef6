"""The drjit array types used throughout :mod:`realtime_model` (AD-capable), on one backend.

``DECORVAL_BACKEND`` (read once, at the first import) picks it:

- ``llvm`` (default): the CPU. These are the same types as Mitsuba's
  ``llvm_ad_rgb`` variant, so the formulas of :mod:`realtime_model.microfacet`
  run unchanged inside the GT BSDF plugin.
- ``cuda``: an NVIDIA GPU (``drjit.cuda.ad``), for ``decorval bench --backend
  cuda``; the GT side stays on the CPU variant and is not used there.
"""
import importlib
import os

from ._backend import BackendError, ensure_llvm

BACKENDS = ("llvm", "cuda")
BACKEND = os.environ.get("DECORVAL_BACKEND", "llvm").strip().lower() or "llvm"
if BACKEND not in BACKENDS:
    raise BackendError(f"DECORVAL_BACKEND={BACKEND!r}: allowed are {', '.join(BACKENDS)}")
if BACKEND == "llvm":
    ensure_llvm()  # must precede the first drjit import
else:
    try:
        ensure_llvm()  # keeps drjit off a libLLVM that aborts, should anything run on the CPU
    except BackendError:
        pass

import drjit as dr  # noqa: E402,F401  (re-exported)

if BACKEND == "cuda" and not dr.has_backend(dr.JitBackend.CUDA):
    raise BackendError("DECORVAL_BACKEND=cuda: drjit finds no CUDA device or driver on this machine; unset it "
                       "(the CPU, llvm, is the default)")

_types = importlib.import_module(f"drjit.{BACKEND}.ad")
Array2f, Array3f, ArrayXf, Bool = _types.Array2f, _types.Array3f, _types.ArrayXf, _types.Bool
Float, Float64, TensorXf, UInt32 = _types.Float, _types.Float64, _types.TensorXf, _types.UInt32


def backend_available(name: str) -> bool:
    """Whether drjit can run kernels on backend ``name`` (``llvm`` or ``cuda``) in this process."""
    return bool(dr.has_backend(dr.JitBackend.CUDA if name == "cuda" else dr.JitBackend.LLVM))
