"""Real captures read as they come: a lossy EXR's tiny negatives are set to 0 with a notice, an RGBA panorama's
constant alpha is dropped, and what is refused says how to clamp in the words of the command used."""
import json
import re

import numpy as np
import OpenEXR
import pytest

from validation.cli import main
from validation.io.errors import InputError
from validation.io.exr import NEGATIVE_NOISE_FRACTION, clamp_noise, read_envmap, write_exr_rgb


def _map():
    v, u = np.meshgrid(np.linspace(0, 1, 32), np.linspace(0, 1, 64), indexing="ij")
    return np.stack([0.5 + 0.4 * np.sin(6 * u), 0.4 + 0.3 * v, 0.3 + 0 * u], -1).astype(np.float32)


def test_negatives_within_compression_noise_are_set_to_0_and_reported(tmp_path):
    rgb = _map()
    rgb[3, 5, 2] = -2e-6  # what DWAB leaves of a dark texel
    rgb[7, 9, 0] = -0.5 * NEGATIVE_NOISE_FRACTION * 0.4
    mean_y = float((rgb.astype(np.float64) @ [0.2126, 0.7152, 0.0722]).mean())
    write_exr_rgb(tmp_path / "dwab.exr", rgb)
    notices = []
    got = read_envmap(tmp_path / "dwab.exr", notices=notices)
    assert got[3, 5, 2] == 0 and got[7, 9, 0] == 0 and got.min() >= 0
    assert notices == [{"count": 2, "most_negative": pytest.approx(rgb[7, 9, 0]),
                        "threshold": pytest.approx(NEGATIVE_NOISE_FRACTION * mean_y, rel=1e-5)}]
    clean, none = clamp_noise(_map())
    assert none is None and np.array_equal(clean, _map())


def test_deeper_negatives_are_refused_with_the_hint_of_the_command(tmp_path, capsys):
    rgb = _map()
    rgb[2, 3, 1] = -0.2
    write_exr_rgb(tmp_path / "neg.exr", rgb)
    with pytest.raises(InputError, match=re.escape("in its [[envmaps]] table or at the top of the suite")):
        read_envmap(tmp_path / "neg.exr")
    assert main(["sh", str(tmp_path / "neg.exr")]) == 2
    err = capsys.readouterr().err
    assert "(or --clamp-bad-pixels)" in err and "clamp_bad_pixels" not in err


def test_rgba_with_a_constant_alpha_is_read_as_rgb(tmp_path):
    rgb = _map()
    for alpha in (1.0, 0.5):
        rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), alpha, np.float32)], -1)
        with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                          {"RGBA": rgba}) as f:
            f.write(str(tmp_path / "rgba.exr"))
        np.testing.assert_array_equal(read_envmap(tmp_path / "rgba.exr"), rgb)


def test_a_suite_notes_the_clamped_texels_in_its_results_and_report(tmp_path, capsys, suite_toml):
    rgb = _map()
    rgb[4, 4, 0] = -1e-5
    rgb[20, 40, 1] = -0.3  # beyond noise: clamped only because the suite's top level says so
    write_exr_rgb(tmp_path / "cap.exr", rgb)
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(env=str(tmp_path / "cap.exr"), top="ladder = false\nclamp_bad_pixels = true"))
    assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.count("decorval: notice:") == 1 and "1 texels slightly negative (down to -1e-05" in err
    em = json.loads((tmp_path / "o" / "results.json").read_text())["envmaps"][0]
    assert em["negatives_clamped"]["count"] == 1 and em["negatives_clamped"]["most_negative"] == pytest.approx(-1e-5)
    assert "1 slightly negative texels" in (tmp_path / "o" / "report.html").read_text()
