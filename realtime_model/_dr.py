"""The drjit array types used throughout :mod:`realtime_model` (LLVM backend, AD-capable).

These are the same types as Mitsuba's ``llvm_ad_rgb`` variant, so the formulas
of :mod:`realtime_model.microfacet` run unchanged inside the GT BSDF plugin.
"""
from ._backend import ensure_llvm

ensure_llvm()  # must precede the first drjit import

import drjit as dr  # noqa: E402,F401  (re-exported)
from drjit.llvm.ad import (  # noqa: E402,F401
    Array2f,
    Array3f,
    ArrayXf,
    Bool,
    Float,
    Float64,
    TensorXf,
    UInt32,
)
