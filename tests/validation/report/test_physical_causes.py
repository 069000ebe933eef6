"""A white lacquer's large model error at grazing sat beside a Fresnel table that pointed at Schlick: the report
now names the cause the model defines, computed from the model's own terms (the diffuse lobe without (1 - F))."""
import json

from validation.cli import main


def test_a_white_lacquer_at_grazing_names_the_diffuse_lobe_without_fresnel(tmp_path, suite_toml):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(env="studio", materials=(("white", (0.9, 0.9, 0.9), 0.3, 0.0),), theta=(0, 85),
                                spp=64, top="ladder = false\nphysical = true"))
    assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    cases = json.loads((tmp_path / "o" / "results.json").read_text())["cases"]
    graze = next(c for c in cases if c["theta_deg"] == 85.0)["physical"]
    assert graze["model_error"]["rel"] > 0.2  # the model is far too bright at grazing
    assert graze["causes"]["diffuse_without_fresnel"] > 0.5 * graze["model_error"]["rel"]
    html = (tmp_path / "o" / "report.html").read_text()
    assert "mostly no (1 − F) on the diffuse lobe" in html
