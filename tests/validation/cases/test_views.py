"""Named views and the lights' results tables."""
from realtime_model.lights import PointLight, SpotLight
from validation.cases.views import light_json, named_views
from validation.report.envmaps import light_text


def test_a_spot_records_the_cone_it_is_rendered_with():
    spot = light_json(SpotLight((0.4, -0.3, 0.6), (0.0, 0.0, 0.0), (6.0, 5.5, 4.5), 24.0))
    assert spot == {"type": "spot", "position": [0.4, -0.3, 0.6], "intensity": [6.0, 5.5, 4.5],
                    "target": [0.0, 0.0, 0.0], "cutoff_angle": 24.0, "beam_width": 18.0}  # Mitsuba's 0.75 cutoff
    assert light_text(spot) == ("spot at (0.4, -0.3, 0.6) m aimed at (0, 0, 0), cutoff 24°, beam 18°, "
                                "intensity (6, 5.5, 4.5) W/sr")
    point = light_json(PointLight((0.0, 0.0, 0.45), (2.0, 2.0, 2.0)))
    assert point == {"type": "point", "position": [0.0, 0.0, 0.45], "intensity": [2.0, 2.0, 2.0]}
    assert light_text(point) == "point at (0, 0, 0.45) m, intensity (2, 2, 2) W/sr"


def test_the_flashlight_views_have_a_spot():
    views = named_views()
    assert isinstance(views["top_light_down"].light, SpotLight) and views["grazing_80"].light is None
