"""A run's kernels are found again by the next run: a second process compiles none of them.

drjit keeps compiled kernels on disk by their hash, and a hash that depends on anything but the computation (a
per-case value baked in as a literal, the address numpy gave an input, the objects a process happened to have
registered) makes every run compile again. The kernel counts of ``results.json`` show it; this test runs a small
suite with every part of a run (angle cases with lights and a ladder, an image case with its physical
counterpart, the stability checks, a Pareto sweep, the techniques) twice, each in a process of its own with a
fresh drjit cache, and asks the second for zero compilations.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def _run(suite: Path, out: Path, home: Path, gt_cache: Path) -> dict:
    env = {**os.environ, "HOME": str(home)}  # drjit's kernel cache is ~/.drjit
    r = subprocess.run([sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet",
                        "--gt-cache", str(gt_cache)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads((out / "results.json").read_text())["kernels"]


def test_a_second_run_compiles_no_kernel(tmp_path, suite_toml):
    from conftest import OAK, STEEL
    suite = tmp_path / "s.toml"
    suite.write_text(suite_toml("interior", name="kc", spp=16, gt_pixels=8, materials=(OAK, STEEL), theta=(0, 70),
                                phi=(0,), top='stability = true\ntechniques = true\npareto = ["specular.samples=8,32"]',
                                env_extra='lights = ["lamp"]', extra="""
[[lights]]
name = "lamp"
type = "spot"
position = [0.4, -0.3, 0.6]
target = [0.0, 0.0, 0.0]
intensity = [6.0, 5.5, 4.5]
cutoff_angle = 25.0

[images]
decors = ["rusted_metal"]
envmaps = ["interior"]
views = ["grazing_85"]
width = 16
spp = 8
"""))
    home, gt = tmp_path / "home", tmp_path / "gt"
    home.mkdir()
    first = _run(suite, tmp_path / "a", home, gt)
    second = _run(suite, tmp_path / "b", home, gt)
    assert first["total"]["compiled"] > 0 and first["stability"]["launches"] > 0 and first["images"]["launches"] > 0
    assert second["total"]["launches"] > 0
    assert {p: v["compiled"] for p, v in second.items() if v["compiled"]} == {}, second
