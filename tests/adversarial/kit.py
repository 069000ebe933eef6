"""What the probes share: a tiny legal suite, small env maps, and checks of a finished run."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from campaign import ENVMAPS, Probe  # noqa: F401  (re-exported for the probe modules)

MAT = '[[materials]]\nname = "oak"\nbase_color = [0.45, 0.30, 0.18]\nroughness = 0.45\nmetallic = 0.0\n'


def exr(rgb=None, h=8, w=16, value=1.0):
    """A callable that writes an (h, w, 3) float32 EXR (``rgb`` or a constant ``value``)."""
    def write(p: Path):
        from validation.io.exr import write_exr_rgb
        a = np.full((h, w, 3), value, np.float32) if rgb is None else np.asarray(rgb, np.float32)
        write_exr_rgb(p, a)
    return write


def suite(top="", envmap='[[envmaps]]\nname = "env"\nfile = "env.exr"\n', materials=MAT,
          sweep="[sweep]\ntheta_deg = [30]\nphi_deg = [0]\n", extra="", spp=4, gt_pixels=4,
          fast="ladder = false\ncross_check = false\nphysical = false\n"):
    """The text of a small legal suite (edit one part to make it hostile)."""
    return f'name = "adv"\nspp = {spp}\ngt_pixels = {gt_pixels}\n{fast}{top}\n{envmap}\n{materials}\n{sweep}\n{extra}'


def run_probe(pid, cls, text=None, files=None, args=(), expect="exit2", env_map=True, **kw) -> Probe:
    """``decorval run s.toml --out out`` on a suite ``text`` (and ``files``), the default env map beside it."""
    fs = {"env.exr": exr()} if env_map else {}
    if text is not None:
        fs["s.toml"] = text
    fs.update(files or {})
    return Probe(pid, cls, ["run", "s.toml", "--out", "out", "--quiet", *args], fs, expect=expect, **kw)


def results_finite(folder: Path, proc):
    """A check: out/results.json exists, is strict JSON, and every case's numbers are finite."""
    p = folder / "out" / "results.json"
    if not p.is_file():
        return "no out/results.json"
    try:
        data = json.loads(p.read_text(), parse_constant=_refuse)
    except ValueError as exc:
        return f"results.json is not strict JSON: {exc}"
    if not data.get("cases") and not data.get("images"):
        return "results.json has no cases"
    bad = [k for k, v in _numbers(data) if not math.isfinite(v)]
    return f"non-finite values: {bad[:3]}" if bad else None


def _refuse(c):
    raise ValueError(f"{c} is not JSON")


def _numbers(x, key=""):
    if isinstance(x, bool):
        return
    if isinstance(x, (int, float)):
        yield key, float(x)
    elif isinstance(x, dict):
        for k, v in x.items():
            yield from _numbers(v, f"{key}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _numbers(v, f"{key}[{i}]")
