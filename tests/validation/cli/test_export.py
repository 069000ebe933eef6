"""``decorval export``: every format's files with their conventions, the manifest, and one-line refusals."""
import json

import numpy as np
import pytest

from validation.cli import main

SMALL = ["--set", "dp.resolution=32", "--set", "dp.supersample=2", "--set", "lut.size=16", "--cube-size", "16"]


def _map():
    v, u = np.meshgrid(np.linspace(0, 1, 32), np.linspace(0, 1, 64), indexing="ij")
    return np.stack([1 + np.sin(6 * u), 1 + v, 0.5 + 0 * u], -1).astype(np.float32)


def test_export_writes_every_format_and_the_import_reads_each_back(write_exr, tmp_path, capsys):
    from validation.engine import sh
    out = tmp_path / "out"
    assert main(["export", str(write_exr(_map())), "--out", str(out), "--rotation-deg", "30"] + SMALL) == 0
    assert "exported env.exr as gltf, filament, unity, decorval" in capsys.readouterr().out
    manifest = json.loads((out / "export.json").read_text())
    assert manifest["rotation_deg"] == 30 and manifest["settings"]["dp"]["resolution"] == 32
    for f in manifest["files"]:
        assert (out / f).is_file(), f
        if not f.endswith(".convention.json") and not f.startswith("gltf/cube/"):
            assert (out / f"{f}.convention.json").is_file(), f
    got = {fmt: sh.read_sh(out / fmt / sh.FILE_NAMES[fmt])[0] for fmt in sh.FORMATS}
    for fmt in sh.FORMATS:
        np.testing.assert_allclose(got[fmt], got["decorval"], rtol=0, atol=1e-12 * np.abs(got["decorval"]).max())
    assert len(list((out / "dp").glob("level*_upper.exr"))) == 6
    assert (out / "lut.png").is_file() and (out / "gltf/cube/specular_m0_nz.png").is_file()


def test_export_of_some_formats(write_exr, tmp_path):
    out = tmp_path / "out"
    assert main(["export", str(write_exr(_map())), "--out", str(out), "--format", "filament"] + SMALL) == 0
    assert (out / "filament/sh.txt").is_file() and not (out / "gltf").exists()


@pytest.mark.parametrize("extra,needle", [
    (["--format", "gltf,ue5"], "--format 'gltf,ue5': formats are gltf, filament, unity, decorval"),
    (["--set", "sh.order=4"], "engine formats hold 3 SH bands"),
    (["--cube-size", "100"], "--cube-size"),
])
def test_bad_export_options_are_one_line(write_exr, tmp_path, capsys, extra, needle):
    assert main(["export", str(write_exr(_map())), "--out", str(tmp_path / "o")] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
