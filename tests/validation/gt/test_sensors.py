"""The Mitsuba sensor of the off-axis projection: rays through the film corners hit the screen corners."""
import numpy as np
import pytest

from realtime_model.off_axis import Screen
from validation.gt.variant import mi
from validation.cases.views import eye_at, named_views
from validation.gt.sensors import sensor_dict


def _hit(sensor, fx, fy):
    ray, _ = sensor.sample_ray(0.0, 0.0, mi.Point2f(fx, fy), mi.Point2f(0.5, 0.5))
    o, d = np.array(ray.o).ravel(), np.array(ray.d).ravel()
    t = -o[2] / d[2]  # the screen is the plane z = 0
    return o + t * d


@pytest.mark.parametrize("pe", [eye_at(0.0), eye_at(70.0), eye_at(85.0), (0.35, -0.2, 0.45)])
def test_film_corners_see_the_screen_corners(pe):
    s = Screen.table(1.2, 0.7)
    sensor = mi.load_dict(sensor_dict(s, pe, 96, spp=1))  # 96 x 56: exactly the screen's 12:7
    assert list(sensor.film().size()) == [96, 56]
    for (fx, fy), corner in (((0, 0), s.pc), ((1, 0), s.pd), ((0, 1), s.pa), ((1, 1), s.pb)):
        np.testing.assert_allclose(_hit(sensor, fx, fy), corner, atol=2e-6)


def test_rounded_film_height_is_off_by_less_than_half_a_pixel():
    s = Screen.table(1.2, 0.7)
    sensor = mi.load_dict(sensor_dict(s, eye_at(0.0), 64, spp=1))  # 64 x 37.3 -> 37 rows
    w, h = sensor.film().size()
    err = np.abs(_hit(sensor, 0, 0) - np.asarray(s.pc)).max()
    assert err < 0.5 * 0.7 / h


def test_named_views():
    v = named_views()
    assert set(v) >= {"top_light_down", "fig6_cam70_light45", "grazing_80", "grazing_85"}
    e = np.asarray(v["fig6_cam70_light45"].eye)
    assert np.degrees(np.arccos(e[2] / np.linalg.norm(e))) == pytest.approx(70.0)
    L = np.asarray(v["fig6_cam70_light45"].light.position)
    assert np.degrees(np.arccos(L[2] / np.linalg.norm(L))) == pytest.approx(45.0)
    assert v["top_light_down"].light.position[2] > 0 and v["top_light_down"].light.target == (0.0, 0.0, 0.0)
