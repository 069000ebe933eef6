"""The GT cache: keyed on everything that determines a render, atomic, and self-healing."""
import json

import numpy as np

from realtime_model.lights import PointLight
from validation.gt import scene as G
from validation.gt import cache as C
from validation.cli import main

BSDF = G.decor_bsdf_dict((0.45, 0.30, 0.18), 0.45, 0.0)
ARGS = dict(rotation_deg=0.0, bsdf=BSDF, theta_deg=30.0, phi_deg=0.0, spp=16, pixels=8, seed=3)


def _req(env, **over):
    a = {**ARGS, **over}
    return G.AngleRender(str(env), a["rotation_deg"], a["bsdf"], a["theta_deg"], a["phi_deg"], a["spp"], a["pixels"],
                         a["seed"], a.get("lights", ()))


def _key(cache, env, **over):
    return cache.key(_req(env, **over).key_doc())


def test_the_key_depends_on_every_determinant(tmp_path, write_exr):
    env = write_exr(np.full((16, 32, 3), 0.5, np.float32))
    cache = C.GTCache(tmp_path / "c")
    base = _key(cache, env)
    assert _key(cache, env) == base
    changes = [dict(rotation_deg=10.0), dict(theta_deg=31.0), dict(phi_deg=1.0), dict(spp=32), dict(pixels=16),
               dict(seed=4), dict(bsdf=G.decor_bsdf_dict((0.45, 0.30, 0.18), 0.46, 0.0)),
               dict(lights=(PointLight((0.0, 0.0, 1.0), (1.0, 1.0, 1.0)),))]
    keys = {_key(cache, env, **c) for c in changes}
    assert base not in keys and len(keys) == len(changes)
    # the env map counts by content, not by name
    same = write_exr(np.full((16, 32, 3), 0.5, np.float32), "same.exr")
    other = write_exr(np.full((16, 32, 3), 0.6, np.float32), "other.exr")
    assert same != env and _key(cache, same) == base and _key(cache, other) != base


def test_round_trip_and_damaged_entries_are_rendered_again(tmp_path, write_exr):
    env = write_exr(np.full((16, 32, 3), 0.5, np.float32))
    cache = C.GTCache(tmp_path / "c", progress=None)
    first, cached = G.render_cached(cache, _req(env))
    assert not cached and cache.misses == 1
    again, cached = G.render_cached(cache, _req(env))
    assert cached and again == first
    entry = next((tmp_path / "c").rglob("*.json"))
    assert not list((tmp_path / "c").rglob(".tmp-*"))
    key = entry.stem
    good = entry.read_text()
    doc = json.loads(good)
    doc["result"]["rgb"][0] *= 2.0  # tampered value: the checksum no longer matches
    for damaged in (good[: len(good) // 2], json.dumps(doc), good.replace(key, "0" * 64), ""):
        entry.write_text(damaged)
        assert cache.get(key) is None
        r, cached = G.render_cached(cache, _req(env))
        assert not cached and r.rgb == first.rgb  # same seed: the same render
        assert G.GTRecord.from_json(cache.get(key)) == r  # and the entry is whole again
    assert cache.damaged == 8


def test_a_second_run_renders_no_gt(tmp_path, capsys, suite_toml):
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml(name="cached", theta=(0, 60)))
    cache = tmp_path / "cache"
    assert main(["run", str(suite), "--out", str(tmp_path / "a"), "--gt-cache", str(cache), "--quiet"]) == 0
    assert "0 reused, 7 rendered" in capsys.readouterr().err  # 2 cases, their 2 physical GTs, 3 noise-study
    assert main(["run", str(suite), "--out", str(tmp_path / "b"), "--gt-cache", str(cache), "--quiet"]) == 0
    assert "7 reused, 0 rendered" in capsys.readouterr().err
    a, b = (json.loads((tmp_path / d / "results.json").read_text()) for d in "ab")
    assert [c["gt"]["cached"] for c in a["cases"]] == [False, False]
    assert [c["gt"]["cached"] for c in b["cases"]] == [True, True]
    assert [c["gt"]["rgb"] for c in a["cases"]] == [c["gt"]["rgb"] for c in b["cases"]]
    assert [c["rt"]["rgb"] for c in a["cases"]] == [c["rt"]["rgb"] for c in b["cases"]]
    # --no-gt-cache renders again
    assert main(["run", str(suite), "--out", str(tmp_path / "c"), "--no-gt-cache", "--quiet"]) == 0
    assert "GT cache" not in capsys.readouterr().err


def _hammer(root: str, worker: int, n: int) -> int:
    """Write the same entries as another process does, and read them back; the bad reads (none expected)."""
    cache = C.GTCache(root, progress=None)
    bad = 0
    for i in range(n):
        key = f"{i % 8:02d}" + "ab" * 31
        cache.put(key, {"value": i % 8, "by": "either"})
        cache.put_arrays(key + "x", {"gt": np.full((16, 16), float(i % 8))})
        got, arrays = cache.get(key), cache.get_arrays(key + "x")
        bad += got != {"value": i % 8, "by": "either"} or arrays is None or not np.all(arrays["gt"] == i % 8)
    return bad + cache.damaged


def test_concurrent_writers_of_the_same_entries_leave_only_whole_ones(tmp_path):
    """Dask workers share one cache folder: two processes writing and reading the same keys at once only ever
    see whole entries (each write goes through a temporary file and a rename)."""
    import multiprocessing as mp
    with mp.get_context("spawn").Pool(2) as pool:
        bad = pool.starmap(_hammer, [(str(tmp_path / "c"), w, 300) for w in range(2)])
    assert bad == [0, 0]
    assert not list((tmp_path / "c").rglob(".tmp-*"))
