r"""Head-tracked views of the table as Mitsuba sensors: Kooima's off-axis projection.

A Mitsuba ``perspective`` sensor reproduces the generalized perspective
projection of :mod:`realtime_model.off_axis` exactly: it sits at the eye
:math:`p_e`, looks along :math:`-v_n` with up :math:`v_u`, its horizontal field
of view spans the frustum's :math:`[l, r]` at distance d, and the frustum's
asymmetry is the principal point offset (fractions of the film size; Mitsuba's
film y points down):

.. math:: \mathrm{fov}_x = 2\arctan\frac{r - l}{2d}, \quad
          o_x = \frac{l + r}{2(r - l)}, \quad o_y = -\frac{b + t}{2(t - b)}

with (l, r, b, t) taken at the screen distance d and a film aspect of
:math:`(r - l)/(t - b)`, the screen's own (exact when the film width is a
multiple of the aspect's denominator, e.g. 96 x 56 for 1.2 x 0.7 m; otherwise
the rounded film height misplaces the top and bottom edges by less than half a
pixel). Film pixel (0, 0) is the screen's
upper-left corner ``pc``; the last row is its lower edge ``pa``-``pb``.
"""
from __future__ import annotations

import math

import numpy as np

from realtime_model.off_axis import Screen, frustum

from .variant import mi


def sensor_dict(screen: Screen, pe, width_px: int, spp: int, seed: int = 0, rfilter: str = "box") -> dict:
    """Mitsuba ``perspective`` sensor of the off-axis projection through ``screen`` from ``pe`` (module docstring)."""
    f = frustum(screen, pe, near=1.0)
    d = f["d"]
    l, r, b, t = (f[k] * d for k in ("l", "r", "b", "t"))  # extents at the screen distance
    height_px = max(1, int(round(width_px * (t - b) / (r - l))))
    pe = np.asarray(pe, float)
    T = mi.ScalarTransform4f
    return {
        "type": "perspective",
        "to_world": T().look_at(origin=pe.tolist(), target=(pe - f["vn"]).tolist(), up=f["vu"].tolist()),
        "fov_axis": "x",
        "fov": math.degrees(2.0 * math.atan((r - l) / (2.0 * d))),
        "principal_point_offset_x": (l + r) / (2.0 * (r - l)),
        "principal_point_offset_y": -(b + t) / (2.0 * (t - b)),
        "near_clip": 0.01,
        "far_clip": 100.0,
        "film": {"type": "hdrfilm", "width": int(width_px), "height": height_px, "rfilter": {"type": rfilter},
                 "pixel_format": "rgb", "component_format": "float32"},
        "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)},
    }
