"""A fixed small suite's results do not change when the code is reorganised.

``tests/fixtures/behaviour_results.json`` holds the results of ``behaviour_suite.toml`` (timings, dates,
paths and versions taken out). A run of the same suite now must reproduce every value in it exactly:
each case's GT, real-time terms, errors, exact reference, ladder and physical counterpart, the image
metrics, the Pareto points and the GT noise study. Keys the results gain later are allowed; none may be
lost or changed.

The file was written by the code before ``validation/`` was split into layers, and written again by
schema version 3, whose GT is meant to differ: its footprint on the table is a small square at every
theta instead of a strip 1/cos(theta) long (the suite's flashlight cases at 85 degrees moved by up to
0.55 %, the others by 0.03 % or less, the image cases not at all), and the exact reference has its own
record, with the punctual lights in float64 and fewer Monte Carlo pairs where the GT noise allows; then
once more when the Monte Carlo reference summed its channels one at a time (changes below 5e-13), and
when the footprint was halved and outliers got their second check with 4x the samples (GT changes
below 7e-7); and when each Monte Carlo pair got a PCG32 stream of its own (new random numbers: the
exact reference's values and z moved within their noise, nothing else); and when the BRDF LUT took
Schlick's (1 - v.h)^5 from :func:`realtime_model.microfacet.F_Schlick` (the same power, summed in
another order: 20 values moved, by at most 6e-6 relative); and when the Monte Carlo reference summed
its pairs in the kernel, each pair seeded on its own, and the real-time model took its per-case values
as opaque kernel inputs (new random numbers: the 54 exact specular values moved by 0.69 of their
combined standard error (sd), at most 1.4; the real-time values by float32 rounding, at most 1e-6
relative, as the lights now square the roughness in float32; the images not at all); and when level 0
of the dual paraboloid came from its precomputed resampling operator (the same weights summed in
another order: the real-time values moved by at most 1.6e-7 relative, the GT and exact values not);
and when the split-sum step's albedo quadrature was evaluated in a float64 drjit kernel (the ladder's
values moved by at most 2.4e-16 relative, their marginal errors by 1.4e-13); and when numpy's BLAS was held
to one thread, so that its dot products are summed in one order on every machine (the display exposure
and the values derived from it moved by at most 3e-13 relative); and when RH01's matrix constants took
their full precision instead of the six printed digits (the real-time values moved by at most 7.9e-7
relative, the GT and exact values not); and when the GT's ``decor_ggx`` took its roughness and metallic, and
the model's punctual lights their position, target, intensity and cone, as opaque kernel inputs, and each GT
world was rendered alone (its Mitsuba kernel no longer holds the other loaded world's BSDF): the
roughness is squared in float32 in the GT as in the model, and the GT values moved by at most 7e-7
relative (their standard errors are 1e-3 and more), everything derived from them by as much, the
footprint's light bias by 1.2e-3 of its own small value. The suite pins ``dp.supersample = 4``,
the default when these values were written, so that they stand.

The run pins drjit's CPU target too, ``DECORVAL_LLVM_TARGET=x86-64-v3`` (:mod:`realtime_model._dr`), and the
values were written again with it: by default drjit compiles for the CPU it runs on, whose vector width (8
float32 lanes with AVX2, 16 with AVX-512) groups the lanes of its sums and whose reciprocal approximations
differ, so the same code gave other values on another CPU. Run natively on an AVX-512 CPU and on an AVX2
one, 1,391 values differed: the angle cases' by float32 rounding (at most 2e-5 relative, the exact
reference's z by 4e-4), the 16-spp image GT's noise metrics by up to 1.5e-3 (Monte Carlo decisions that a
rounding flips). With the target pinned, the AVX-512 CPU gave the values the AVX2 CPU had given natively (each
of those compared, to every digit). Written once more when each shading point's filtered samples were summed
in a loop of its own lane (:func:`realtime_model.split_sum._sample_sums`) instead of scatter-added from a lane
each, whose order drjit's threads could change: the real-time values moved by float32 rounding (at most 3.1e-7
relative), the small ladder marginals derived from them by up to 1.2e-4 of their own size, the GT not at all.

The pin does not make every CPU give the same bits: on an Intel Xeon (Ice Lake server) 1,663 values differed
from the ones an AMD Zen 5 CPU had written, with the same code and library versions: the GT and real-time
radiances by float32 rounding (at most 3.9e-6 relative), the exact reference by 2.7e-7
(:func:`cross_cpu_tolerance`). So the platform that writes the values is recorded beside them
(``behaviour_platform.json``: the CPU's model and instruction sets, and the libraries); a run there must give
every value exactly, and a run elsewhere every value within the measured cross-CPU rounding, with a margin of
5x and more, far below what a report prints. Written again on that Xeon, which the file records (values only;
the Zen 5 values are within those tolerances of them). The first sum at one roughness reads its samples' half
vectors and pdfs from a table made once per call (:func:`realtime_model.split_sum._first_sum_samples`): the same
bits as before, nothing written again. Written again when the Monte Carlo reference's environment sampling
chose its cell by an alias table instead of a float32 cdf searched with a float32 uniform, which had picked cells
up to 6 % off the pmf its estimator divides by (:func:`validation.reference.monte_carlo.alias_table`): new random
numbers, so the 54 exact specular values moved within their noise (by 0.84 of their combined standard error, rms;
at most 1.68), and with them what is derived from the exact reference (the ladder's steps, their marginal errors,
the z-scores and the GT check's statistics); the GT, the real-time values and the images not at all. Written
again when the env map's thumbnail was shown at the map's display exposure (the solid-angle-weighted key the
cases use) instead of a plain mean of its own: the thumbnail's PNG only (its mean code value 110.8 -> 111.0).
"""
import hashlib
import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
#: Measured times, dates, absolute paths and library versions: they differ between runs and machines.
NOT_COMPARED = {"seconds", "started", "finished", "precompute_seconds", "precompute_ms", "shade_ms_per_mpx",
                "frame_ms", "gt_seconds", "rt_seconds", "resumed", "cached", "gt_cached", "lut_ms", "file",
                "versions", "schema_version", "kernels"}


#: Where the fixture's values were written: the CPU and the libraries (:func:`this_platform`). On that
#: platform every value must come back exactly; on another, within :func:`cross_cpu_tolerance`.
PLATFORM_FILE = FIXTURES / "behaviour_platform.json"


def this_platform() -> dict:
    """What the values' last bits depend on besides the code: the CPU's model and instruction sets (a digest of its
    flags), and the library versions."""
    import drjit
    import mitsuba
    import numpy
    model, flags = platform.processor() or platform.machine(), ""
    try:
        info = Path("/proc/cpuinfo").read_text().splitlines()
        model = next(line.split(":", 1)[1].strip() for line in info if line.startswith("model name"))
        flags = next(line.split(":", 1)[1] for line in info if line.startswith("flags"))
    except (OSError, StopIteration):
        pass
    # a virtual machine's model name can be generic ("Intel Xeon Processor"): its instruction sets tell CPUs apart
    flags_digest = hashlib.sha256(" ".join(sorted(flags.split())).encode()).hexdigest()[:16]
    return {"cpu": model, "cpu_flags_sha256": flags_digest, "cpus": os.cpu_count(), "drjit": drjit.__version__,
            "mitsuba": mitsuba.__version__, "numpy": numpy.__version__, "llvm_target": "x86-64-v3"}


#: Keys whose values are in units of a standard error (z-scores and their statistics).
Z_KEYS = {"z", "z_mean", "z_std", "max_abs_z"}
#: Parts of the results computed from few-sample Monte Carlo decisions (the 16-spp image GT and its noise
#: study), where a rounding that flips one decision moves a metric by a sample's share.
MC_DECISION_PARTS = (".images[", ".gt_noise")


def cross_cpu_tolerance(path: str) -> tuple:
    """``(rel, abs)``: how far a value at ``path`` may move between two CPUs when the code is the same.

    Measured between the CPU that wrote the fixture (AMD EPYC, Zen 5) and an Intel Xeon (Ice Lake server), both
    with drjit pinned to x86-64-v3: 1,663 values differ, through the float32 rounding of libraries that pick
    their code by CPU (OpenBLAS's kernels account for some; the rest was not pinned down), at most 3.9e-6
    relative in the GT and real-time radiances, 2.7e-7 in the exact reference, 1.2e-4 in a physical
    counterpart's GT, 6.4e-7 absolute in a relative error or marginal, 1e-4 in a z-score, and 1.4 % (6.6e-6
    absolute) or 1e-3 relative in the 16-spp image metrics. The tolerances are at least 5x those, and far below
    what the reports print or the gate's practical tolerance (5e-5 in a relative error): a value passes if it
    is within ``rel`` of the fixture's, relative, or within ``abs`` absolute."""
    leaf = path.rsplit(".", 1)[-1].split("[", 1)[0]
    if leaf in Z_KEYS:
        return 0.0, 1e-3
    if any(part in path for part in MC_DECISION_PARTS):
        return 1e-2, 5e-5
    return 1e-3, 5e-6


def _close(want, got, path: str) -> bool:
    if not (isinstance(want, (int, float)) and isinstance(got, (int, float))) or isinstance(want, bool) \
            or isinstance(got, bool):
        return False
    if not (math.isfinite(want) and math.isfinite(got)):
        return False
    rel, tol = cross_cpu_tolerance(path)
    return abs(got - want) <= max(rel * abs(want), tol)


def differences(want, got, path="", tolerant=False) -> list:
    """Paths where ``got`` lacks or changes a value of ``want`` (keys only in ``got`` are allowed); with
    ``tolerant``, numbers may move by :func:`cross_cpu_tolerance`."""
    if isinstance(want, dict):
        if not isinstance(got, dict):
            return [f"{path}: expected a table"]
        out = []
        for k, v in want.items():
            if k in NOT_COMPARED:
                continue
            out += differences(v, got[k], f"{path}.{k}", tolerant) if k in got else [f"{path}.{k}: missing"]
        return out
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            return [f"{path}: expected a list of {len(want)}"]
        return [d for i, (a, b) in enumerate(zip(want, got)) for d in differences(a, b, f"{path}[{i}]", tolerant)]
    if want == got or (tolerant and _close(want, got, path)):
        return []
    return [f"{path}: {want!r} before, {got!r} now"]


def test_differences_finds_a_changed_value():
    assert differences({"a": [1.0, {"b": 2.0}]}, {"a": [1.0, {"b": 2.0}], "new": 1}) == []
    assert differences({"a": [1.0, {"b": 2.0}]}, {"a": [1.0, {"b": 2.0000001}]}) == [".a[1].b: 2.0 before, 2.0000001 now"]
    assert differences({"a": 1}, {}) == [".a: missing"]


def test_across_cpus_a_value_may_move_by_rounding_but_not_by_a_change():
    want = {"cases": [{"gt": {"rgb": [0.5]}, "error": {"rel": 1e-4, "z": 0.5}, "name": "oak"}],
            "images": [{"metrics": {"mean_rel": 4.8e-4}}]}

    def moved(rgb=0.5, rel=1e-4, z=0.5, mean_rel=4.8e-4, name="oak"):
        return {"cases": [{"gt": {"rgb": [rgb]}, "error": {"rel": rel, "z": z}, "name": name}],
                "images": [{"metrics": {"mean_rel": mean_rel}}]}
    # what two CPUs gave (5x below each tolerance): a radiance's float32 rounding, a relative error, a z, an image metric
    assert differences(want, moved(0.5 * (1 + 3.9e-6), 1e-4 + 6.4e-7, 0.5 + 1e-4, 4.8e-4 + 6.6e-6), tolerant=True) == []
    # a change a refactor could make: 0.2 % in a radiance, 1e-5 in a relative error, 0.01 in a z, a string
    assert len(differences(want, moved(rgb=0.5 * 1.002), tolerant=True)) == 1
    assert len(differences(want, moved(rel=1e-4 + 1e-5), tolerant=True)) == 1
    assert len(differences(want, moved(z=0.51), tolerant=True)) == 1
    assert len(differences(want, moved(mean_rel=4.8e-4 * 1.02 + 5e-5), tolerant=True)) == 1
    assert len(differences(want, moved(name="walnut"), tolerant=True)) == 1
    assert len(differences(want, moved(rgb=float("nan")), tolerant=True)) == 1
    # exact where the platform is the fixture's
    assert len(differences(want, moved(0.5 * (1 + 3.9e-6)))) == 1


def test_fixed_suite_results_unchanged(tmp_path):
    from realtime_model._dr import host_runs_llvm_target
    if not host_runs_llvm_target("x86-64-v3"):
        pytest.skip("the values were written for the x86-64-v3 target (AVX2, FMA), which this CPU cannot run")
    out = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "validation.cli", "run", str(FIXTURES / "behaviour_suite.toml"),
                    "--out", str(out), "--quiet", "--no-gt-cache"], check=True, cwd=ROOT,
                   env={**os.environ, "DECORVAL_LLVM_TARGET": "x86-64-v3"})
    want = json.loads((FIXTURES / "behaviour_results.json").read_text())
    got = json.loads((out / "results.json").read_text())
    written_on = json.loads(PLATFORM_FILE.read_text())
    same = written_on == this_platform()
    diff = differences(want, got, tolerant=not same)
    where = "on the fixture's platform, exactly" if same else f"on another platform than {written_on}, within rounding"
    assert not diff, f"{len(diff)} values changed ({where}), first: {diff[:5]}"
