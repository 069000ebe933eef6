r"""Physically based counterparts of the decor materials, for the *model error*.

The real-time material model (:mod:`realtime_model.microfacet`) is itself an
approximation: Schlick's Fresnel, a Lambertian base added without any
coupling to the coating, one base colour for both diffuse albedo and metal
F0. The model error of a material is its value under exact lighting (GT of
the same model, ``decor_ggx``) against GT of a physical BSDF of Mitsuba with
exact Fresnel:

============  =======================================================================================
metallic      physical BSDF
============  =======================================================================================
0             ``roughplastic``: GGX coating of index ``ior`` (default 1.5, the model's F0 = 0.04)
              with exact dielectric Fresnel over a Lambertian substrate, internal reflections
              included (Weidlich & Wilkie 2007); the substrate's albedo is chosen so that the
              coated surface's diffuse albedo seen from the normal equals ``base_color``
1             ``roughconductor``: GGX with exact conductor Fresnel of a measured complex index
              ``eta + i k`` (a Mitsuba material name such as ``Cr``, ``Cu``, ``Au``, or RGB eta and k)
in between    ``blendbsdf`` of the two, weight ``metallic`` (an area mixture of coating and bare metal)
============  =======================================================================================

Both use :math:`\alpha = r^2` and the separable Smith G of the model, so that
the model error isolates the Fresnel terms and the coupling of the lobes.

The model's base colour is what a measurement of the finished surface gives:
its diffuse albedo (specular excluded). Under a coating the substrate albedo
:math:`\rho` is seen through the interface; Mitsuba's ``roughplastic`` (linear
mode) makes the diffuse albedo linear in it, :math:`a(\omega_o) = K(\omega_o)\,\rho`,
so :func:`plastic_diffuse_gain` computes :math:`K` at normal view by quadrature
of the BSDF itself (:math:`K = \int f_d(\omega_i, n)\cos\theta_i\,d\omega_i` at
:math:`\rho = 1`) and the substrate gets :math:`\rho = c/K` (clipped to 1).
Spectral effects of the conductors are reduced to RGB by Mitsuba when it loads
the measured spectra in the ``llvm_ad_rgb`` variant (the metals used here have
smooth spectra; see ``docs/accuracy.md``).

References
----------
- Weidlich, A., Wilkie, A. (2007). Arbitrarily layered micro-facet surfaces. GRAPHITE 2007.
- Schlick, C. (1994). An inexpensive BRDF model for physically-based rendering. CGF 13(3).
- Jakob, W. et al. (2022). Mitsuba 3 renderer, plugins ``roughplastic``, ``roughconductor``, ``blendbsdf``.
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model._dr import from_numpy

from ..config import PhysicalSpec
from .plugins import load


def conductor_ior(spec: PhysicalSpec) -> tuple[np.ndarray, np.ndarray]:
    """RGB (eta, k) of the conductor, as Mitsuba's rgb variant reduces the measured spectra."""
    if spec.eta is not None:
        return np.asarray(spec.eta, float), np.asarray(spec.k, float)
    eta, k = _named_conductor_ior(spec.conductor)
    return eta.copy(), k.copy()


_CONDUCTORS: dict = {}


def _named_conductor_ior(name: str):
    """RGB (eta, k) of a Mitsuba material name, loaded once per name (every case of a metal asks)."""
    if name not in _CONDUCTORS:
        from .variant import mi
        p = mi.traverse(load({"type": "roughconductor", "material": name, "alpha": 0.1}))
        # llvm variants give Color3f of width 1: shape (3, 1)
        _CONDUCTORS[name] = (np.asarray(p["eta.value"], float).reshape(3, -1)[:, 0],
                             np.asarray(p["k.value"], float).reshape(3, -1)[:, 0])
    return _CONDUCTORS[name]


_GAINS: dict = {}


def plastic_diffuse_gain(roughness: float, ior: float = 1.5, n: int = 1024) -> float:
    r""":math:`K`: diffuse albedo at normal view of a ``roughplastic`` of unit substrate albedo (midpoint rule in
    :math:`\cos\theta_i`, exact in azimuth: the diffuse lobe is isotropic)."""
    key = (round(float(roughness), 9), float(ior), n)
    if key not in _GAINS:
        import drjit as dr
        from realtime_model.microfacet import roughness_to_alpha

        from .variant import mi
        b = load({"type": "roughplastic", "distribution": "ggx",
                          "alpha": float(roughness_to_alpha(float(roughness))), "int_ior": float(ior),
                          "ext_ior": 1.0, "diffuse_reflectance": _rgb((1.0, 1.0, 1.0)),
                          "specular_reflectance": _rgb((0.0, 0.0, 0.0)), "nonlinear": False})
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wi = mi.Vector3f(0.0, 0.0, 1.0)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
        ct = (np.arange(n) + 0.5) / n
        st = np.sqrt(1.0 - ct * ct)
        wo = mi.Vector3f(from_numpy(st, mi.Float), from_numpy(np.zeros(n), mi.Float), from_numpy(ct, mi.Float))
        v = np.asarray(b.eval(mi.BSDFContext(), si, wo), np.float64)  # f cos, (3, n)
        _GAINS[key] = float(v[1].sum() * (2.0 * math.pi / n))
    return _GAINS[key]


def substrate_albedo(base_color, roughness: float, ior: float = 1.5) -> np.ndarray:
    """The ``roughplastic`` substrate albedo whose coated diffuse albedo at normal view is ``base_color``."""
    return np.minimum(np.asarray(base_color, float) / plastic_diffuse_gain(roughness, ior), 1.0)


def _rgb(v):
    return {"type": "rgb", "value": [float(x) for x in v]}


def bsdf_dict(spec: PhysicalSpec, base_color, roughness: float, metallic: float) -> dict:
    """Mitsuba BSDF dict of the physical counterpart (module docstring)."""
    from realtime_model.microfacet import roughness_to_alpha
    alpha = float(roughness_to_alpha(float(roughness)))
    plastic = {"type": "roughplastic", "distribution": "ggx", "alpha": alpha, "int_ior": float(spec.ior),
               "ext_ior": 1.0, "diffuse_reflectance": _rgb(substrate_albedo(base_color, roughness, spec.ior)),
               "nonlinear": False,
               "sample_visible": True}
    if metallic <= 0.0:
        return plastic
    if not spec.has_conductor:
        raise ValueError("a metallic material needs a conductor (name, or eta and k) for its physical counterpart")
    metal = {"type": "roughconductor", "distribution": "ggx", "alpha": alpha, "sample_visible": True}
    if spec.conductor is not None:
        metal["material"] = spec.conductor
    else:
        metal["eta"], metal["k"] = _rgb(spec.eta), _rgb(spec.k)
    if metallic >= 1.0:
        return metal
    return {"type": "blendbsdf", "weight": float(metallic), "bsdf_0": plastic, "bsdf_1": metal}
