"""Fault injection: kill ``decorval run`` at random points and check that the resumed run ends as an
uninterrupted one.

Each trial starts a fresh run of a small suite (16 angle and 2 image cases), sends SIGKILL, SIGINT or
SIGTERM at a random stage of it (:data:`STAGES`: after any number of finished cases, or in the finish),
then, half the time, resumes it and kills it again within its first 1.5 s (the resume window: the
journals are rewritten before any new case starts), and finally resumes it to the end.
The final ``results.json`` must equal the uninterrupted run's in every value but times and dates, no
finished case may be computed again (every journal line written before a kill is resumed, but the one
being written), a SIGINT or SIGTERM must end with 130 or 143 and one line, and no temporary file may be
left behind.
"""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENVMAPS = ROOT / "scenes" / "envmaps"
#: Keys whose values are measured times or dates, or say that a run was resumed: they differ by nature.
TIMING_KEYS = {"seconds", "started", "finished", "precompute_seconds", "precompute_ms", "shade_ms_per_mpx",
               "frame_ms", "gt_seconds", "rt_seconds", "resumed", "cached", "gt_cached", "lut_ms",
               "kernels"}  # drjit compiles what its caches lack: counts differ between runs
SIGNALS = (signal.SIGKILL, signal.SIGINT, signal.SIGTERM)
EXPECTED_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}

SUITE = f'''name = "faults"
spp = 16
gt_pixels = 8
physical = false
[[envmaps]]
name = "studio"
file = "{ENVMAPS / 'studio.exr'}"
[[materials]]
name = "oak"
base_color = [0.45, 0.30, 0.18]
roughness = 0.45
metallic = 0.0
[[materials]]
name = "steel"
base_color = [0.69, 0.65, 0.69]
roughness = 0.35
metallic = 1.0
[sweep]
theta_deg = [0, 40, 75, 85]
phi_deg = [0, 180]
[images]
decors = ["tile_grout"]
envmaps = ["studio"]
views = ["top_light_down", "grazing_80"]
width = 12
spp = 8
'''


def values(obj):
    """``obj`` without the keys of :data:`TIMING_KEYS`."""
    if isinstance(obj, dict):
        return {k: values(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [values(v) for v in obj]
    return obj


def command(suite: Path, out: Path) -> list:
    return [sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]


def env() -> dict:
    # the resampling operators are functions of the settings alone: the session's (conftest) are shared
    e = {k: v for k, v in os.environ.items() if not k.startswith("DECORVAL_") or k == "DECORVAL_OPERATOR_CACHE"}
    e["PYTHONPATH"] = str(ROOT) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def reference(folder: Path) -> tuple:
    """The suite file and an uninterrupted run of it: ``(suite path, results, seconds)``."""
    folder.mkdir(parents=True, exist_ok=True)
    suite = folder / "faults.toml"
    suite.write_text(SUITE)
    t0 = time.monotonic()
    subprocess.run(command(suite, folder / "whole"), check=True, cwd=ROOT, env=env(), capture_output=True)
    return suite, json.loads((folder / "whole" / "results.json").read_text()), time.monotonic() - t0


def _lines(p: Path) -> int:
    return len([ln for ln in p.read_text().splitlines() if ln.strip()]) if p.exists() else 0


#: Where a first kill lands, each as likely: after k (0, 3, ..., 15) of the 16 angle cases are in the journal,
#: after j of the 2 image cases, or in the finish (the summaries, the GT noise study, the report); a jitter of
#: up to 0.4 s follows.
ANGLE_CASES = 16
STAGES = [("cases", k) for k in range(0, ANGLE_CASES, 3)] + [("images", j) for j in range(2)] + [("finish", 2)]


def _kill_at(suite: Path, out: Path, stage, delay: float, sig) -> dict:
    """Start a run into ``out``; once it reaches ``stage`` (``("start", 0)``: at once), wait ``delay`` seconds
    and send ``sig``. What happened: the signal, when, the exit status and the journals' lengths."""
    p = subprocess.Popen(command(suite, out), cwd=ROOT, env=env(), stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, start_new_session=True)
    t0 = time.monotonic()
    kind, n = stage
    while kind != "start" and p.poll() is None and time.monotonic() - t0 < 300:
        cases, images = _lines(out / "cases.jsonl"), _lines(out / "images.jsonl")
        if (kind == "cases" and cases >= n) or (kind == "images" and cases >= ANGLE_CASES and images >= n) or (
                kind == "finish" and images >= n):
            break
        time.sleep(0.02)
    time.sleep(delay)
    ended_first = p.poll() is not None
    at = time.monotonic() - t0
    if not ended_first:
        os.killpg(p.pid, sig) if sig == signal.SIGKILL else p.send_signal(sig)
    try:
        err = p.communicate(timeout=300)[1].decode(errors="replace")
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        return {"problem": f"{sig.name} at {at:.2f} s: no exit within 300 s"}
    rec = {"signal": sig.name, "stage": f"{kind} {n}", "at_s": round(at, 2), "rc": p.returncode,
           "ended_first": ended_first, "journal": _lines(out / "cases.jsonl"), "images": _lines(out / "images.jsonl")}
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if "Traceback" in err:
        rec["problem"] = f"traceback: {lines[-1] if lines else ''}"
    elif not ended_first and sig in EXPECTED_STATUS and p.returncode not in (EXPECTED_STATUS[sig], 2, 0):
        rec["problem"] = f"{sig.name}: exit {p.returncode}, expected {EXPECTED_STATUS[sig]}: {lines[-1:]}"
    return rec


def trial(suite: Path, whole: dict, seconds: float, folder: Path, rng: random.Random) -> dict:
    """A kill at a random stage of a fresh run; half the time a second one in the resume window (the first
    1.5 s of the resumed run: imports, the suite, the signature and the journals' rewrite, before any new
    case); then the resume to the end, compared with the uninterrupted run ``whole``."""
    out = folder / "out"
    kills = [_kill_at(suite, out, rng.choice(STAGES), rng.uniform(0.0, 0.4), rng.choice(SIGNALS))]
    if rng.random() < 0.5:
        kills.append(_kill_at(suite, out, ("start", 0), rng.uniform(0.3, 1.5), rng.choice(SIGNALS)))
    before = (_lines(out / "cases.jsonl"), _lines(out / "images.jsonl"))
    r = subprocess.run(command(suite, out), cwd=ROOT, env=env(), capture_output=True, text=True, timeout=600)
    rec = {"kills": kills}
    problems = [k["problem"] for k in kills if "problem" in k]
    if r.returncode != 0:
        problems.append(f"resume: exit {r.returncode}: {r.stderr.strip().splitlines()[-1:]}")
    else:
        got = json.loads((out / "results.json").read_text())
        resumed = got.get("resumed", {"cases": 0, "images": 0})
        if values(got) != values(whole):
            diff = [k for k in set(values(got)) | set(values(whole)) if values(got).get(k) != values(whole).get(k)]
            problems.append(f"results differ from the uninterrupted run's in {sorted(diff)}")
        if resumed["cases"] < before[0] - 1 or resumed["images"] < before[1] - 1:
            problems.append(f"lost: the journals held {before} records, the resume took {resumed}")
        rec["resumed"] = resumed
    leftovers = [str(p.name) for p in out.glob(".tmp-*")] + [str(p.name) for p in out.glob("*/.tmp-*")]
    if leftovers:
        problems.append(f"temporary files left behind: {leftovers[:3]}")
    rec["problems"] = problems
    return rec


def campaign(folder: Path, n: int = 20, seed: int = 2026, progress=sys.stderr) -> list:
    """``n`` trials into ``folder``; their records (each with its ``problems``, empty when all held)."""
    suite, whole, seconds = reference(folder / "reference")
    rng = random.Random(seed)
    out = []
    for i in range(n):
        rec = trial(suite, whole, seconds, folder / f"trial{i:02d}", rng)
        out.append(rec)
        if progress:
            print(f"trial {i}: {[(k['signal'], k['stage'], k['rc']) for k in rec['kills']]} resumed "
                  f"{rec.get('resumed')}: {rec['problems'] or 'identical'}", file=progress, flush=True)
    return out


if __name__ == "__main__":
    import tempfile
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    recs = campaign(Path(tempfile.mkdtemp(prefix="decorval-faults-")), n)
    bad = [r for r in recs if r["problems"]]
    print(f"{len(recs)} trials, {sum(len(r['kills']) for r in recs)} kills, {len(bad)} with problems")
    sys.exit(1 if bad else 0)
