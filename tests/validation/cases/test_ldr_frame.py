"""An 8-bit LDR camera frame as an env map: a PNG equirect made from a shipped map through the simulated camera,
lit for GT and model alike through the model's inverse tone mapping, scored end to end."""
import json

import numpy as np
import pytest

from validation.cli import main


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    """studio.exr through the camera path: metered exposure, clipping, sRGB, 8 bits; written as a PNG."""
    from conftest import ENVMAPS
    from realtime_model import envmap
    from realtime_model.inverse_tone_mapping import capture_ldr
    from realtime_model.tone_mapping import key_exposure
    from validation.io.exr import read_exr_rgb
    from validation.io.png import png_bytes
    rgb = read_exr_rgb(ENVMAPS / "studio.exr").astype(np.float64)
    _, w = envmap.texel_directions_and_weights(rgb.shape[1], rgb.shape[0])
    V = capture_ldr(rgb, key_exposure(rgb.reshape(-1, 3), np.asarray(w, np.float64), 0.0), 8)
    p = tmp_path_factory.mktemp("ldr") / "frame.png"
    p.write_bytes(png_bytes(np.round(V * 255).astype(np.uint8)))
    return p, V


def test_a_png_frame_suite_scores_the_shading_under_its_reconstruction(frame, tmp_path, suite_toml, capsys):
    from conftest import OAK, STEEL
    from realtime_model.inverse_tone_mapping import reconstruct_hdr
    path, V = frame
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(env=str(path), materials=(OAK, STEEL), theta=(0, 60), spp=64,
                                env_extra='kind = "ldr"\nldr = { boost = 8.0 }\n'))
    assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    data = json.loads((tmp_path / "o" / "results.json").read_text())
    assert data["envmaps"][0]["ldr_frame"] == {"bits": 8, "exposure": 1.0, "itmo": "iorns_rhee", "boost": 8.0,
                                               "exponent": 10.0, "base": 1.8}
    # the GT is lit by the same reconstruction as the model: GT and its exact reference (computed from the
    # model's map) agree within noise, and the ladder has no capture step (the frame is one)
    for c in data["cases"]:
        assert abs(c["exact"]["z"]) < 4 and "ldr_capture" not in [s["step"] for s in c["ladder"]]
    from validation.cases.harness import RealtimeHarness
    from validation.config import load_suite
    env = load_suite(suite).envmaps[0]
    pre = RealtimeHarness(load_suite(suite).settings).precomputed(env)
    got = np.stack([np.asarray(c) for c in pre.env.channels], -1).reshape(V.shape)
    np.testing.assert_allclose(got, reconstruct_hdr(V, 1.0, "iorns_rhee", 8.0, 10.0, 1.8), rtol=1e-6)
    html = (tmp_path / "o" / "report.html").read_text()
    assert "Lit by 8-bit LDR camera frames" in html and "the lighting itself is a reconstruction" in html


@pytest.mark.parametrize("extra,needle", [
    ('kind = "ldr"\n', 'kind = "ldr" takes an 8-bit'),  # on an EXR
    ('kind = "raw"\n', "kind = 'raw': allowed: hdr"),
    ('ldr = { boost = 2.0 }\n', 'ldr: only for kind = "ldr"'),
])
def test_bad_ldr_tables_are_one_line(tmp_path, suite_toml, capsys, extra, needle):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(env_extra=extra))
    assert main(["run", str(suite), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err, err


def test_a_16_bit_or_grey_frame_is_refused(tmp_path, suite_toml, capsys):
    from validation.io.png import png16_bytes
    p = tmp_path / "f.png"
    p.write_bytes(png16_bytes(np.zeros((16, 32, 3), np.uint16)))
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(env=str(p), env_extra='kind = "ldr"\n'))
    assert main(["run", str(suite), "--out", str(tmp_path / "o")]) == 2
    assert "an LDR frame is 8-bit RGB" in capsys.readouterr().err
