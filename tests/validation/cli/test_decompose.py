"""decorval decompose: the ladder of one case on the command line."""
import json
from pathlib import Path

import numpy as np
import pytest

from realtime_model import envmap
from validation.cli import main
from validation.reference.quadrature import exact_first_sum, specular_albedo_quadrature

ROOT = Path(__file__).resolve().parents[3]


def test_specular_albedo_rgb_is_F0_A_plus_B():
    rgb = specular_albedo_quadrature(0.5, 0.4, [0.04, 0.5, 1.0])
    assert rgb[2] == pytest.approx(specular_albedo_quadrature(0.5, 0.4, 1.0), rel=1e-9)
    assert rgb[0] == pytest.approx(specular_albedo_quadrature(0.5, 0.4, 0.04), rel=1e-9)
    # F0 = 1 at normal incidence and low roughness: almost all energy is reflected
    assert specular_albedo_quadrature(1.0, 0.1, 1.0) == pytest.approx(1.0, abs=2e-3)


def test_exact_first_sum_of_a_linear_map_at_low_roughness():
    H, W = 128, 256
    ii, jj = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    th, ph = np.pi * ii / (H - 1), 2 * np.pi * (jj + 0.5) / W
    x = np.sin(th) * np.sin(ph)
    rgb = np.stack([1 + 0.5 * x, 1 + 0 * x, 1 + 0 * x], -1).astype(np.float32)
    env = envmap.Equirect.from_array(rgb)
    first = exact_first_sum(env, [0.6, 0.0, 0.8], 0.05, supersample=4)
    assert first[0] == pytest.approx(1 + 0.5 * 0.6, rel=2e-3)


def test_decompose_prints_the_ladder(tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_text((ROOT / "scenes/suites/quick.toml").read_text()
                     .replace('"../envmaps/', '"' + str(ROOT / "scenes/envmaps") + "/").replace("spp = 1024", "spp = 64"))
    assert main(["decompose", str(suite), "--material", "oak_satin_lacquer", "--envmap", "courtyard",
                 "--theta", "30", "--json"]) == 0
    lad = json.loads(capsys.readouterr().out)["ladder"]
    assert [s["step"] for s in lad] == ["gt", "exact", "sh_diffuse", "dp_filtered", "split_sum", "lut_storage",
                                       "ldr_capture"]


def test_decompose_text_has_column_headers(tmp_path, capsys, suite_toml):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(spp=16))
    assert main(["decompose", str(suite), "--material", "oak", "--envmap", "studio", "--theta", "30"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("# oak under studio") and lines[1].split()[:3] == ["step", "error", "the"]
    rows = {ln.split()[0]: ln for ln in lines[2:]}
    assert set(rows) >= {"gt", "exact", "sh_diffuse", "dp_filtered", "split_sum", "lut_storage"}
    err_col = lines[1].index("error") + len("error")
    for ln in lines[2:]:  # every error right-aligned under its header
        assert ln[err_col - 1] == "%" or ln[:err_col].rstrip().endswith("%"), ln


def test_decompose_bad_material(capsys):
    assert main(["decompose", str(ROOT / "scenes/suites/quick.toml"), "--material", "nope",
                 "--envmap", "interior", "--theta", "30"]) == 2
    assert "not in the suite" in capsys.readouterr().err
