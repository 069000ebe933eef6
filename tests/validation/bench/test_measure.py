"""decorval bench runs on a tiny size and writes well-formed output (timings are not checked: a benchmark
is not a test)."""
import json
from pathlib import Path

import pytest

from realtime_model.settings import RealtimeSettings
from validation.bench.measure import parse_sizes
from validation.records.bench import SEED_TABLE_1, STAGES
from validation.cli import main
from validation.io.errors import InputError

ROOT = Path(__file__).resolve().parents[3]


def test_bench_writes_json_and_report(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["bench", "--sizes", "64x32,128x64", "--repeats", "1", "--samples", "4,8", "--out", str(out),
                 "--set", "dp.resolution=64", "--quiet"]) == 0
    d = json.loads((out / "bench.json").read_text())
    assert d["schema_version"] == 1 and d["backend"] == "llvm" and d["device"]
    assert set(d["sizes"]) == {"64x32", "128x64"}
    for s in d["sizes"].values():
        assert set(s["stages"]) == set(STAGES)
        for t in s["stages"].values():
            assert t["median_ms"] >= 0 and t["min_ms"] <= t["median_ms"] <= t["max_ms"] and t["repeats"] == 1
        assert s["floor"]["median_ms"] > 0 and s["numpy"]["total"]["median_ms"] > 0
        assert s["ratios"]["total_over_floor"] > 0
        assert set(s["floor"]["methods"]) == {"sum", "packets"}
        assert s["floor"]["median_ms"] == min(s["floor"]["methods"].values())
    assert set(d["forward"]["ms_per_mpx"]) == {"4", "8"}
    tr = d["supersample_trade"]
    assert set(tr["rows"]) == {"1", "2", "4", "8", "16"} and tr["default"] == RealtimeSettings().dp.supersample and tr["map"] == "interior.exr"
    assert tr["reference_supersample"] == 32
    err = {k: r["level_rms_error"] for k, r in tr["rows"].items()}
    # the most lookups per texel come closest to the 32 x 32 reference on every level reported (fewer alias the
    # map's small lamps, more or less by chance), and 16 x 16, the default, keeps level 0 within 15 %
    for lvl in ("0", "2", "4"):
        assert err["16"][lvl] < min(err[k][lvl] for k in ("1", "2", "4"))
    assert err["16"]["0"] < 0.15
    assert set(d["growth"]) >= set(STAGES) | {"forward vs samples"}
    assert d["seed_table_1"]["stages_ms"]["total"] == list(SEED_TABLE_1["total"])
    from validation.bench.measure import TECHNIQUES
    for key, s in d["sizes"].items():
        tech = s["techniques"]
        assert set(tech) == set(TECHNIQUES)
        assert "prefilter" not in tech["fis_dp"] and all("prefilter" in tech[k] for k in TECHNIQUES if k != "fis_dp")
        # the forward pass of each technique only at the size nearest 2048 x 1024 (here the larger)
        assert all(("forward_ms_per_mpx" in t) == (key == "128x64") for t in tech.values())
    html = (out / "bench.html").read_text()
    assert "Table 1" in html and "not measured" in html and "data:image/png;base64," in html
    assert "dp.supersample" in html and "Specular techniques" in html


def test_bench_bad_input(capsys, tmp_path):
    with pytest.raises(InputError, match="W = 2H"):
        parse_sizes("100x100")
    assert main(["bench", "--sizes", "64x32", "--set", "dp.resolution=3", "--out", str(tmp_path / "b")]) == 2
    assert "--set" in capsys.readouterr().err and not (tmp_path / "b").exists()
    from realtime_model import _dr
    if not _dr.backend_available("cuda"):
        assert main(["bench", "--sizes", "64x32", "--backend", "cuda", "--out", "/tmp/x"]) == 2
        assert "finds no CUDA device" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["interior", "sunrise", "city", "courtyard", "night", "studio"])
def test_the_default_supersampling_keeps_every_shipped_maps_level_0_within_15_percent(name):
    """The acceptance of the move to 16^2 named the interior and the sunrise; every captured room shipped is
    held to it (2026-12-22: interior 9.8 %, sunrise 2.5 %, night 2.5 %, city 0.9 %, studio 0.1 %, courtyard
    0.02 % against a 32^2 build), so that a default lowered for speed fails here, not in a report."""
    from realtime_model import dual_paraboloid as dp
    from realtime_model.envmap import Equirect
    from validation.bench.measure import TRADE_REFERENCE, dp_level_errors
    from validation.io.exr import read_envmap
    st = RealtimeSettings().dp
    env = Equirect.from_array(read_envmap(ROOT / "scenes" / "envmaps" / f"{name}.exr"))
    ref = dp.build(env, st.resolution, None, TRADE_REFERENCE, st.border, st.mip_filter).level_arrays
    lv = dp.build(env, st.resolution, None, st.supersample, st.border, st.mip_filter).level_arrays
    assert dp_level_errors(lv, ref, (0,))["0"] <= 0.15
