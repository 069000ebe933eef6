"""drjit reimplementation of the real-time IBL shader that decorval validates.

One module per technique of the pipeline:

- :mod:`.envmap` -- the environment radiance function L(omega), shared with GT;
- :mod:`.microfacet` -- the metalness-roughness Cook-Torrance GGX BRDF;
- :mod:`.sh_irradiance` -- SH transform, integrate, convolve, matrix form;
- :mod:`.dual_paraboloid` -- dual-paraboloid map with mip chain;
- :mod:`.dp_resampling` -- its level 0 as a precomputed sparse resampling operator;
- :mod:`.importance_sampling` -- Hammersley, GGX sampling, filtered samples;
- :mod:`.split_sum` -- prefiltered radiance and the 2D BRDF LUT;
- :mod:`.prefiltered` -- the first sum prefiltered once per frame into a roughness chain;
- :mod:`.cubemap` -- cube maps in GL's layout (the prefiltered chain's other storage);
- :mod:`.lights` -- analytic point and spot lights;
- :mod:`.pipeline` -- settings and the composition of the stages.

This package imports drjit (LLVM backend) but never mitsuba. Importing any
module that computes (they all go through :mod:`._dr`) first checks the
libLLVM that drjit will load (:func:`ensure_llvm`).
"""
from ._backend import BackendError, ensure_llvm

__all__ = ["BackendError", "ensure_llvm"]
