r"""Named views of the table: the tracked eye and the flashlight of the seed's figure 6 and grazing views.

Named views (:func:`named_views`; their names are :data:`validation.config.names.VIEW_NAMES`) place the eye at :data:`EYE_DISTANCE` from
the table centre, at a zenith angle from the table normal, in the vertical
plane through -Y (the viewer stands at the front edge), and the flashlight
where the seed's figure 6 has it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from realtime_model.lights import SpotLight

#: Distance of a named view's eye from the table centre (metres).
EYE_DISTANCE = 0.7


@dataclass(frozen=True)
class View:
    """A tracked eye position and the flashlight (a spot light, or None) of one image case."""

    name: str
    eye: tuple
    light: SpotLight | None = None


def light_json(light) -> dict:
    """A point or spot light as its results table: ``type``, ``position`` (m), ``intensity`` (W/sr) and, for a
    spot, ``target`` and the ``cutoff_angle`` and ``beam_width`` it is rendered with (degrees; Mitsuba's
    0.75 cutoff when the suite gives no beam width)."""
    out = {"type": "spot" if isinstance(light, SpotLight) else "point",
           "position": [float(x) for x in light.position], "intensity": [float(x) for x in light.intensity]}
    if isinstance(light, SpotLight):
        beam = light.beam
        out.update(target=[float(x) for x in light.target], cutoff_angle=float(light.cutoff_angle),
                   beam_width=float(beam))
    return out


def eye_at(theta_deg: float, distance: float = EYE_DISTANCE, phi_deg: float = -90.0) -> tuple:
    """Eye position at zenith ``theta_deg`` from the table normal, azimuth ``phi_deg`` (from +X), about the centre."""
    th, ph = math.radians(theta_deg), math.radians(phi_deg)
    return (distance * math.sin(th) * math.cos(ph), distance * math.sin(th) * math.sin(ph), distance * math.cos(th))


def flashlight(theta_deg: float, distance: float = 0.5, phi_deg: float = 0.0, intensity=(4.0, 3.8, 3.4),
               cutoff_angle: float = 25.0, beam_width: float = 18.0) -> SpotLight:
    """The hand-held flashlight: a spot at zenith ``theta_deg``, pointing at the table centre."""
    return SpotLight(eye_at(theta_deg, distance, phi_deg), (0.0, 0.0, 0.0), tuple(intensity), cutoff_angle, beam_width)


def named_views() -> dict:
    """The seed's figure-6 configurations and grazing views (module docstring)."""
    return {
        "top_light_down": View("top_light_down", eye_at(0.0), flashlight(0.0, 0.5)),
        "fig6_cam70_light45": View("fig6_cam70_light45", eye_at(70.0), flashlight(45.0, 0.5, phi_deg=0.0)),
        "grazing_80": View("grazing_80", eye_at(80.0)),
        "grazing_85": View("grazing_85", eye_at(85.0)),
    }
