"""Slow, obviously-right references of what the real-time model and the GT compute.

Holds the float64 quadratures (:mod:`.quadrature`: outgoing radiance, irradiance, directional albedo,
SH projection, the bilinear lookup and the dual-paraboloid chain), the drjit Monte Carlo reference of
the specular integral (:mod:`.monte_carlo`) and exact Fresnel (:mod:`.fresnel`). Pure functions,
arrays in and arrays out.

May import: :mod:`realtime_model`, numpy and drjit; no other part of :mod:`validation`, never mitsuba.
"""
