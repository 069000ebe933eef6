"""Speed-accuracy sweeps of the real-time settings, and tuning to a target.

A sweep renders the GT of every case once, then runs the real-time model
for every combination of the varied settings (the cartesian product of the
``--vary KEY=V1,V2,...`` lists) and measures, in the same run:

- accuracy over the cases: mean, 95th percentile and maximum of the absolute
  relative luminance error, beside the mean GT relative standard error;
- cost: the precomputation per environment map (SH and dual-paraboloid
  mips: with a live 360-degree capture it is paid every time the map
  changes; the LUT, built once at start-up, is reported apart), timed on
  a second, warm call,
  and the shading time of one million pixels (a batch of random views,
  timed after a warm-up call so that JIT compilation is not counted);
  ``frame_ms`` is their sum (the median of :data:`TIMING_REPEATS` timings, ``frame_ms_range`` their range;
  ``pareto`` and ``ties`` from :func:`validation.analysis.pareto.mark_front`), the time to relight a 1-megapixel view of the
  decor for a new capture.

Tuning (:func:`validation.analysis.pareto.tune`) picks, among the combinations that meet a target such as
``p95_rel_error<=0.02``, the one with the smallest measured ``frame_ms``.
"""
from __future__ import annotations

import itertools
import sys
import time
from pathlib import Path

import numpy as np

from realtime_model import pipeline as _pipe
from realtime_model._dr import vec3_from_numpy
from realtime_model.tone_mapping import luminance

from ..analysis.pareto import mark_front
from ..analysis.techniques import TECHNIQUE_LADDERS, compare, technique_combos
from ..analysis.summary import accuracy
from ..analysis.scoring import display_record
from ..cases.angle import display_exposure_of, gt_request, precompute_stages
from ..cases.harness import RealtimeHarness, precompute_ms, shading_ms_per_mpx
from ..cases.operators import store_beside
from ..gt.scene import case_seed, render_cached
from ..io.errors import InputError
from ..io.files import write_json
from ..records.provenance import versions
from ..records.results import SWEEP_SCHEMA_VERSION

#: The GT values a sweep scores against (a case record's ``gt`` has them).
GT_KEYS = ("rgb", "stderr", "luminance", "stderr_luminance", "spp")


def pareto_on_run(suite, cases: list, progress=sys.stderr, gt_cache=None) -> dict:
    """The suite's ``pareto`` sweep on a run's own GT (its case records; no second GT render); the
    resampling operators are kept beside ``gt_cache``."""
    gts = [{k: c["gt"][k] for k in GT_KEYS} for c in cases]
    sweep = run_sweep(suite, [(k, list(v)) for k, v in suite.pareto], None, progress=progress, gts=gts,
                      gt_cache=gt_cache)
    return {k: sweep[k] for k in ("vary", "gt_mean_rel_stderr", "points")}


def techniques_on_run(suite, cases: list, progress=sys.stderr, gt_cache=None) -> dict:
    """The specular techniques side by side on a run's own GT (``techniques`` in the suite):
    :func:`validation.analysis.techniques.compare` over the points of
    :data:`~validation.analysis.techniques.TECHNIQUE_LADDERS`."""
    gts = [{k: c["gt"][k] for k in GT_KEYS} for c in cases]
    points = sweep_points(suite, technique_combos(), suite.cases(), gts, gt_cache, progress)
    keep = ("settings", "mean_rel_error", "p95_rel_error", "max_rel_error", "precompute_ms", "shade_ms_per_mpx",
            "frame_ms", "frame_ms_range")
    return {"ladders": {t: {"key": k, "values": list(v)} for t, (k, v) in TECHNIQUE_LADDERS.items()},
            "points": [{k: p[k] for k in keep} for p in points], "rows": compare(points, cases)}


def render_gts(suite, cases, gt_cache=None, progress=sys.stderr) -> list:
    """The GT of every case (through ``gt_cache``), as the tables of :data:`GT_KEYS`."""
    t0 = time.perf_counter()
    out = []
    for i, case in enumerate(cases):
        g, _ = render_cached(gt_cache, gt_request(suite, case, case_seed(*suite.seed_key(*case.key))))
        out.append({k: getattr(g, k) for k in GT_KEYS})
        if progress is not None and ((i + 1) % 20 == 0 or i + 1 == len(cases)):
            print(f"[GT {i + 1}/{len(cases)}] {time.perf_counter() - t0:.0f}s", file=progress, flush=True)
    return out


#: Timings of each point's precomputation and shading (after the warm-up): their range is the point's cost spread.
TIMING_REPEATS = 3


def _rel_errors(harness, cases, gts, through_ldr: bool = False) -> tuple:
    """Relative luminance error of every case under ``harness``'s settings, and the measured costs (ms):
    :data:`TIMING_REPEATS` timings of each map's precomputation and of the shading (lists of lists);
    ``through_ldr``: the model lit by the map's LDR capture (what ``ldr.*`` knobs change), not the map."""
    rel, codes = np.zeros(len(cases)), np.zeros(len(cases))
    disp = harness.settings.display
    pre_ms, shade_ms, lut_ms = [], [], []
    by_env: dict = {}
    for i, case in enumerate(cases):
        by_env.setdefault(case.envmap.name, []).append(i)
    for idx in by_env.values():
        env = cases[idx[0]].envmap
        pre = harness.ldr_precomputed(env)[0] if through_ldr else harness.precomputed(env)
        k = display_exposure_of(harness.precomputed(env).env, disp.exposure_ev)
        pre_ms.append([precompute_ms(pre) for _ in range(TIMING_REPEATS)])
        lut_ms.append(1000.0 * pre.seconds["lut"])
        if not shade_ms:  # the shading cost does not depend on the map: time it once per setting
            shade_ms = [shading_ms_per_mpx(pre, cases[idx[0]].material) for _ in range(TIMING_REPEATS)]
        groups: dict = {}
        for i in idx:
            groups.setdefault(cases[i].material.name, []).append(i)
        for ids in groups.values():
            wo = np.array([_pipe.view_direction(cases[i].theta_deg, cases[i].phi_deg) for i in ids], np.float32)
            L = _pipe.shade_plane(pre, cases[ids[0]].material, vec3_from_numpy(wo), env.lights)
            rgb = np.stack([np.asarray(L[k], np.float64) for k in range(3)], -1)
            for i, v in zip(ids, rgb):
                rel[i] = (float(luminance(v)) - gts[i]["luminance"]) / gts[i]["luminance"]
                codes[i] = display_record(v, gts[i]["rgb"], None, k, disp.operator, disp.white)["code_diff"]
    return rel, codes, pre_ms, shade_ms, lut_ms


def sweep_points(suite, combos: list, cases, gts, gt_cache=None, progress=sys.stderr, through_ldr: bool = False) -> list:
    """One point per ``combos`` entry (a dict of settings overrides): the real-time model's accuracy over ``cases``
    against ``gts`` and its measured costs (the module docstring's fields)."""
    points = []
    for ci, overrides in enumerate(combos):
        try:
            settings = suite.settings.with_overrides(overrides)
        except ValueError as exc:
            raise InputError(f"--vary {exc}") from None
        harness = RealtimeHarness(settings, store_beside(gt_cache), precompute_stages(suite))
        rel, codes, pre_ms, shade_ms, lut_ms = _rel_errors(harness, cases, gts, through_ldr)
        pre_r = np.mean(np.array(pre_ms), axis=0)  # per repeat: the mean over the maps
        frames = pre_r + np.array(shade_ms)
        point = {"settings": overrides, **accuracy(rel.tolist()), "precompute_ms": float(np.median(pre_r)),
                 "shade_ms_per_mpx": float(np.median(shade_ms)), "frame_ms": float(np.median(frames)),
                 "frame_ms_range": [float(frames.min()), float(frames.max())], "lut_ms": float(max(lut_ms)),
                 "display_code_diff": float(codes.max()), "rel_error": rel.tolist(), "code_diff": codes.tolist()}
        points.append(point)
        if progress is not None:
            print(f"[{ci + 1}/{len(combos)}] {overrides}: p95 |rel| {100 * point['p95_rel_error']:.2f}%, "
                  f"frame {point['frame_ms']:.0f} ms", file=progress, flush=True)
    return points


def run_sweep(suite, vary: list, out_dir, progress=sys.stderr, gts=None, gt_cache=None) -> dict:
    """GT once (or the given ``gts``, tables of :data:`GT_KEYS`, one per case; through ``gt_cache``), then
    the real-time model at every combination. Writes ``out_dir/sweep.json`` (unless None); returns its data.
    """
    cases = suite.cases()
    if gts is not None and len(gts) != len(cases):
        raise ValueError("run_sweep: one GT per case")
    gts = list(gts) if gts is not None else render_gts(suite, cases, gt_cache, progress)
    gt_noise = float(np.mean([g["stderr_luminance"] / g["luminance"] for g in gts]))
    keys = [k for k, _ in vary]
    combos = [dict(zip(keys, values)) for values in itertools.product(*[v for _, v in vary])] or [{}]
    points = sweep_points(suite, combos, cases, gts, gt_cache, progress, any(k.startswith("ldr.") for k in keys))
    mark_front(points)
    data = {"schema_version": SWEEP_SCHEMA_VERSION, "kind": "sweep",
            "suite": {"name": suite.name, "file": str(suite.path), "spp": suite.spp, "gt_pixels": suite.gt_pixels},
            "versions": versions(), "base_settings": suite.settings.as_dict(), "vary": [[k, v] for k, v in vary],
            "gt_mean_rel_stderr": gt_noise,
            "cases": [{"material": c.material.name, "envmap": c.envmap.name, "theta_deg": c.theta_deg,
                       "phi_deg": c.phi_deg, "gt": g} for c, g in zip(cases, gts)],
            "points": points}
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        write_json(Path(out_dir) / "sweep.json", data)
    return data
