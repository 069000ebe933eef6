"""The GT's Mitsuba variant (:mod:`validation.gt.variant`): the CPU by default; ``--gt-variant cuda_ad_rgb``
renders on an NVIDIA GPU where drjit finds one (its GT within 3 standard errors of the CPU's, case by case,
and in the cache under keys of its own) and is refused with one line where it does not."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def _cuda() -> bool:
    r = subprocess.run([sys.executable, "-c", "import realtime_model._dr as d; print(d.backend_available('cuda'))"],
                       cwd=ROOT, capture_output=True, text=True)
    return r.stdout.strip() == "True"


CUDA = _cuda()


def _run(suite, out, *extra, check=True):
    return subprocess.run([sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet",
                           "--no-gt-cache", *extra], cwd=ROOT, capture_output=True, text=True, check=check)


@pytest.fixture
def suite(tmp_path, suite_toml):
    from conftest import OAK, STEEL
    p = tmp_path / "s.toml"
    p.write_text(suite_toml(name="variant", spp=256, materials=(OAK, STEEL), theta=(0, 60, 85), phi=(0, 90),
                            top="ladder = false\nphysical = true"))
    return p


@pytest.mark.skipif(CUDA, reason="drjit finds a CUDA device here: the variant is not refused")
def test_the_cuda_variant_without_a_device_is_one_line_and_exit_2(suite, tmp_path):
    r = _run(suite, tmp_path / "o", "--gt-variant", "cuda_ad_rgb", check=False)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == ["decorval: error: --gt-variant cuda_ad_rgb: drjit finds no CUDA device or "
                                             "driver on this machine; use llvm_ad_rgb (the CPU, the default)"]
    assert not (tmp_path / "o").exists()


def test_an_unknown_variant_is_one_line_and_exit_2(suite, tmp_path):
    r = subprocess.run([sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(tmp_path / "o")],
                       cwd=ROOT, capture_output=True, text=True, env={"DECORVAL_GT_VARIANT": "scalar_rgb",
                                                                     "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == ["decorval: error: DECORVAL_GT_VARIANT='scalar_rgb' (--gt-variant): "
                                             "allowed are llvm_ad_rgb, cuda_ad_rgb"]


def test_the_variant_is_part_of_every_gt_cache_key(monkeypatch):
    from validation.gt import cache, variant
    c = cache.GTCache("/nonexistent")
    doc = {"spp": 1}
    k = c.key(doc)
    monkeypatch.setattr(variant, "VARIANT", "cuda_ad_rgb")
    assert c.key(doc) != k


@pytest.mark.skipif(not CUDA, reason="no CUDA device: the GPU's GT cannot be rendered here")
def test_gt_on_the_gpu_agrees_with_the_cpu_within_3_standard_errors(suite, tmp_path):
    cpu, gpu = (json.loads((_run(suite, tmp_path / v, "--gt-variant", v) and tmp_path / v / "results.json").read_text())
                for v in ("llvm_ad_rgb", "cuda_ad_rgb"))
    for a, b in zip(cpu["cases"], gpu["cases"]):
        for side in ("gt", "physical"):
            ga, gb = (a["gt"], b["gt"]) if side == "gt" else (a["physical"]["gt"], b["physical"]["gt"])
            z = (ga["luminance"] - gb["luminance"]) / np.hypot(ga["stderr_luminance"], gb["stderr_luminance"])
            assert abs(z) <= 3.0, (side, a["material"], a["theta_deg"], a["phi_deg"], z)
