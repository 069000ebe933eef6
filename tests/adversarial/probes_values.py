"""Values at and beyond their limits: every suite key, every CLI argument, degenerate legal scenes, big inputs.

Classes: ``bounds`` (a value at or past its limit: refused with one line, or run to finite results),
``late`` (bad input that must be refused before anything renders; degenerate legal scenes),
``silent`` (exit 0 with a wrong answer: non-strict JSON, GT and model disagreeing unflagged, bad
arguments accepted), ``scale`` (big inputs: refused or handled in seconds).
"""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np

from campaign import Probe, classify, command
from kit import MAT, exr, results_finite, run_probe, suite

ENV = '[[envmaps]]\nname = "env"\nfile = "env.exr"\n'
SLOW = "ladder = false\ncross_check = true\nphysical = false\n"   # the exact reference on: the tool can flag GT
PHYS = "ladder = false\ncross_check = false\nphysical = true\n"


# ---------------------------------------------------------------- helpers: suite text

def mat(name="oak", base_color="[0.45, 0.30, 0.18]", roughness="0.45", metallic="0.0", physical=None):
    s = f'[[materials]]\nname = "{name}"\nbase_color = {base_color}\nroughness = {roughness}\nmetallic = {metallic}\n'
    return s + (f"physical = {physical}\n" if physical else "")


def env_with(lights=("L",), rotation=None, file="env.exr", name="env"):
    s = f'[[envmaps]]\nname = "{name}"\nfile = "{file}"\n'
    if rotation is not None:
        s += f"rotation_deg = {rotation}\n"
    if lights:
        s += "lights = [" + ", ".join(f'"{n}"' for n in lights) + "]\n"
    return s


def light(kind="point", position="[0.3, -0.2, 0.8]", intensity="[2.0, 2.0, 2.0]", target=None, cutoff=None,
          beam=None, name="L"):
    s = f'[[lights]]\nname = "{name}"\ntype = "{kind}"\nposition = {position}\nintensity = {intensity}\n'
    if kind == "spot":
        s += f"target = {target or '[0.0, 0.0, 0.0]'}\n"
        if cutoff is not None:
            s += f"cutoff_angle = {cutoff}\n"
        if beam is not None:
            s += f"beam_width = {beam}\n"
    return s


def lit(lights_text, envmap=None, **kw):
    """A suite lit by ``lights_text`` (its [[lights]] go before the env maps)."""
    return suite(top=lights_text, envmap=envmap or env_with(), **kw)


def setting(key, value, **kw):
    return suite(extra=f"[settings]\n{key} = {value}\n", **kw)


def sweep(theta="[30]", phi="[0]"):
    return f"[sweep]\ntheta_deg = {theta}\nphi_deg = {phi}\n"


IMG_DECOR = '[[decors]]\nname = "d"\nprocedural = "wood_knot"\nresolution = 8\n'


def images(decors='["d"]', width="8", spp="2", table=None, noise=None, views='["top_light_down"]', decor_text=IMG_DECOR):
    s = f'{decor_text}\n[images]\ndecors = {decors}\nenvmaps = ["env"]\nviews = {views}\nwidth = {width}\nspp = {spp}\n'
    if table is not None:
        s += f"table_size_m = {table}\n"
    if noise is not None:
        s += f"noise_target = {noise}\n"
    return suite(extra=s)


def folder_decor(extra_keys="", height=True):
    """A [[decors]] of user maps (EXR base colour and height) and the files it needs."""
    text = f'[[decors]]\nname = "d"\nmaps = "maps"\n{extra_keys}'
    files = {"maps/base_color.exr": exr(h=8, w=8, value=0.5)}
    if height:
        rng = np.random.default_rng(0)
        files["maps/height.exr"] = exr(rgb=np.repeat(rng.random((8, 8, 1)), 3, -1))
    return text, files


def gradient_env(h=8, w=16):
    """An env map that varies with azimuth and elevation (a rotation changes what a case sees)."""
    col = np.linspace(0.05, 4.0, w)[None, :, None]
    row = np.linspace(2.0, 0.2, h)[:, None, None]
    return exr(rgb=np.broadcast_to(col * row, (h, w, 3)).copy())


# ---------------------------------------------------------------- helpers: checks

def _strict(text):
    def refuse(c):
        raise ValueError(f"{c} is not JSON")
    return json.loads(text, parse_constant=refuse)


def _finite_tree(x):
    from kit import _numbers
    return [k for k, v in _numbers(x) if not math.isfinite(v)]


def strict_stdout_json(folder, proc):
    """A check: stdout is one strict JSON document whose numbers are finite."""
    try:
        data = _strict(proc.stdout)
    except ValueError as exc:
        return f"stdout is not strict JSON: {str(exc)[:120]}"
    bad = _finite_tree(data)
    return f"non-finite values in stdout JSON: {bad[:3]}" if bad else None


def strict_file_json(rel):
    def check(folder, proc):
        p = folder / rel
        if not p.is_file():
            return f"no {rel}"
        try:
            data = _strict(p.read_text())
        except ValueError as exc:
            return f"{rel} is not strict JSON: {str(exc)[:120]}"
        bad = _finite_tree(data)
        return f"non-finite values in {rel}: {bad[:3]}" if bad else None
    return check


def nothing_rendered(folder):
    """What shows that a render happened: GT cache entries, a case journal, a results file."""
    cache = folder / "cache"
    hits = [p for p in cache.rglob("*.json")] if cache.is_dir() else []
    out = folder / "out"
    made = [p.name for p in (out.rglob("*") if out.is_dir() else []) if p.name in
            ("cases.jsonl", "images.jsonl", "results.json", "sweep.json")]
    if hits or made:
        return f"refused only after rendering ({len(hits)} GT cache entries, {', '.join(made) or 'no files'})"
    return None


def refused_early(folder, proc):
    """A check for expect={2}: one error line, and no GT was rendered before it."""
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("decorval: error:")]
    if len(errors) != 1:
        return f"expected one 'decorval: error:' line, got {len(errors)}"
    return nothing_rendered(folder)


def results_clean(folder, proc):
    """results_finite, and no value the tool itself had to list under ``non_finite`` (written as null)."""
    problem = results_finite(folder, proc)
    if problem:
        return problem
    nf = json.loads((folder / "out" / "results.json").read_text()).get("non_finite")
    return f"exit {proc.returncode}: results list non-finite values: {nf[:3]}" if nf else None


def ok_or_refused(folder, proc):
    """A check for expect={0,1,2}: a clean early refusal, or a run with finite strict results."""
    if proc.returncode == 2:
        return refused_early(folder, proc)
    return results_clean(folder, proc)


def _cases(folder):
    return json.loads((folder / "out" / "results.json").read_text())


def gt_rt_agree(k=6.0, rel=0.25, floor=1e-6):
    """A check: finite results, and every case's model luminance within k GT sigma + ``rel`` of GT -- unless the
    tool flagged the case (gt_suspect, or its lights vary across the footprint)."""
    def check(folder, proc):
        problem = results_finite(folder, proc)
        if problem:
            return problem
        data = _cases(folder)
        for c in data["cases"]:
            if c.get("gt_suspect") or (c.get("footprint") and not c["footprint"].get("ok", True)):
                continue  # flagged by the tool itself
            g, se = c["gt"]["luminance"], c["gt"]["stderr_luminance"]
            r = c["rt"]["rgb"]
            y = 0.2126 * r[0] + 0.7152 * r[1] + 0.0722 * r[2]
            if abs(y - g) > k * se + rel * abs(g) + floor:
                return (f"unflagged disagreement: GT luminance {g:.6g} (+-{se:.2g}) vs model {y:.6g} "
                        f"(theta {c['theta_deg']}, phi {c['phi_deg']})")
        return None
    return check


def agree_or_refused(folder, proc):
    """A check for expect={0,1,2}: a clean early refusal of a degenerate value, or GT and model agreeing."""
    return refused_early(folder, proc) if proc.returncode == 2 else gt_rt_agree()(folder, proc)


def lum_between(lo, hi, which=("gt", "rt")):
    """A check: finite results and each case's GT and model luminance in [lo, hi] (what physics says)."""
    def check(folder, proc):
        problem = results_finite(folder, proc)
        if problem:
            return problem
        for c in _cases(folder)["cases"]:
            for w in which:
                r = c[w]["rgb"]
                y = 0.2126 * r[0] + 0.7152 * r[1] + 0.0722 * r[2]
                if not lo <= y <= hi:
                    return f"{w} luminance {y:.6g} outside [{lo:g}, {hi:g}] (what the scene must give)"
        return None
    return check


def argparse_refusal(folder, proc):
    """A check for expect={2}: argparse's usage error is fine, as long as it names the argument, no traceback."""
    if "Traceback" in proc.stderr:
        return "traceback"
    if "error:" not in proc.stderr:
        return "exit 2 without an error line"
    return None


def P(pid, cls, argv, files=None, expect="exit2", **kw):
    return Probe(pid, cls, list(argv), dict(files or {}), expect=expect, **kw)


def S(pid, cls, argv, text=None, files=None, expect="exit2", **kw):
    """A sub-command on the tiny suite ``s.toml`` (``text``, default the kit's) with its env map."""
    fs = {"env.exr": exr(), "s.toml": text if text is not None else suite()}
    fs.update(files or {})
    return Probe(pid, cls, list(argv), fs, expect=expect, **kw)


def two_runs(pid, cls, argv, text=None, check=None, expect="exit2", base_args=()):
    """A probe: ``run`` into out/base, then ``decorval ARGV``."""
    return Probe(pid, cls, files={"s.toml": text if text is not None else suite(), "env.exr": exr()},
                 run=two_runs_then(argv, text, check, expect, base_args))


def two_runs_then(argv, text=None, check=None, expect="exit2", base_args=()):
    """A run function: ``run`` into out/base, then ``decorval ARGV`` (``{dir}`` = the probe folder)."""
    def go(folder: Path, env: dict):
        first = subprocess.run(command(["run", "s.toml", "--out", "out/base", "--quiet", *base_args], folder),
                               cwd=folder, env=env, capture_output=True, text=True, timeout=120)
        if first.returncode not in (0, 1):
            return "wrong", f"set-up run failed: {first.stderr.strip().splitlines()[-1:]}"
        cache_before = sorted(p.name for p in (folder / "cache").rglob("*.json"))
        try:
            proc = subprocess.run(command(argv, folder), cwd=folder, env=env, capture_output=True, text=True,
                                  timeout=120)
        except subprocess.TimeoutExpired:
            return "hang", "no exit in 120 s"
        probe = Probe("x", "late", expect=expect, check=check)
        proc.cache_before = cache_before
        return classify(probe, folder, proc.returncode, proc.stderr, proc)
    return go


def late_after_baseline(folder, proc):
    """refused_early for a run with --baseline: nothing of out/cur written, no new GT render."""
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("decorval: error:")]
    if len(errors) != 1:
        return f"expected one 'decorval: error:' line, got {len(errors)}"
    cur = folder / "out" / "cur"
    if (cur / "results.json").exists() or (cur / "cases.jsonl").exists():
        return "refused only after the run (out/cur/results.json written)"
    return None


# ---------------------------------------------------------------- bounds: top-level keys

ok = dict(expect="ok", check=results_clean)
P_ = []
add = P_.append

for pid, v, exp in [("spp-1", "1", "exit2"), ("spp-0", "0", "exit2"), ("spp-neg", "-4", "exit2"),
                    ("spp-float", "4.0", "exit2"), ("spp-string", '"4"', "exit2"), ("spp-bool", "true", "exit2"),
                    ("spp-nan", "nan", "exit2"), ("spp-inf", "inf", "exit2"), ("spp-2pow24p1", str(2 ** 24 + 1), "exit2"),
                    ("spp-2pow31", str(2 ** 31), "exit2"), ("spp-2pow40", str(2 ** 40), "exit2"),
                    ("spp-1e12", str(10 ** 12), "exit2"), ("spp-int64max", str(2 ** 63 - 1), "exit2")]:
    add(run_probe(f"bounds-{pid}", "bounds", suite().replace("spp = 4\n", f"spp = {v}\n"), expect=exp, timeout=60))
add(run_probe("bounds-spp-2", "bounds", suite(spp=2), **ok))
for pid, v in [("3", 3), ("0", 0), ("1025", 1025), ("2pow31", 2 ** 31), ("neg", -32), ("float", "4.5")]:
    add(run_probe(f"bounds-gt_pixels-{pid}", "bounds", suite(gt_pixels=v)))
add(run_probe("bounds-gt_pixels-1024-spp2", "bounds", suite(gt_pixels=1024, spp=2), timeout=120, **ok))
for pid, v in [("neg", "-1"), ("2pow31", str(2 ** 31)), ("int64max", str(2 ** 63 - 1)), ("float", "1.5"),
               ("nan", "nan"), ("string", '"0"')]:
    add(run_probe(f"bounds-gt_seed-{pid}", "bounds", suite(top=f"gt_seed = {v}\n")))
add(run_probe("bounds-gt_seed-2pow31m1", "bounds", suite(top=f"gt_seed = {2 ** 31 - 1}\n"), **ok))
add(run_probe("bounds-name-empty", "bounds", suite().replace('name = "adv"', 'name = ""')))
add(run_probe("bounds-name-int", "bounds", suite().replace('name = "adv"', "name = 5")))
add(run_probe("bounds-ladder-int", "bounds", suite(fast="ladder = 1\ncross_check = false\nphysical = false\n")))

# ---------------------------------------------------------------- bounds: sweep

for pid, th, ph in [("theta-90", "[90]", "[0]"), ("theta-90-float", "[90.0]", "[0]"),
                    ("theta-neg", "[-1]", "[0]"), ("theta-neg-zero-ok", "[-0.0]", "[0]"),
                    ("theta-nan", "[nan]", "[0]"), ("theta-inf", "[inf]", "[0]"), ("theta-empty", "[]", "[0]"),
                    ("theta-string", '["30"]', "[0]"), ("theta-1e300", "[1e300]", "[0]"),
                    ("phi-inf", "[30]", "[inf]"), ("phi-nan", "[30]", "[nan]"), ("phi-neg-inf", "[30]", "[-inf]"),
                    ("phi-empty", "[30]", "[]"), ("theta-dup", "[30, 30]", "[0]"), ("phi-dup-signed-zero", "[30]", "[0.0, -0.0]"),
                    ("phi-360-ok", "[30]", "[0, 360]")]:
    expect = "ok" if pid.endswith("-ok") else "exit2"
    add(run_probe(f"bounds-sweep-{pid}", "bounds", suite(sweep=sweep(th, ph)), expect=expect,
                  check=results_finite if expect == "ok" else None))
add(run_probe("bounds-sweep-theta-89.9999999", "late", suite(sweep=sweep("[89.9999999]")), expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("late-sweep-theta-89.9", "late", suite(sweep=sweep("[89.9]")), **ok))
add(run_probe("bounds-sweep-phi-1e300", "bounds", suite(sweep=sweep("[30]", "[1e300]")), expect={0, 1, 2},
              check=ok_or_refused, files={"env.exr": gradient_env()}))
add(run_probe("bounds-sweep-phi-neg-1e10", "silent", suite(sweep=sweep("[60]", "[-1e10]")), expect={0, 1, 2},
              check=agree_or_refused, files={"env.exr": gradient_env()}))

# ---------------------------------------------------------------- bounds: env maps

for pid, rot in [("nan", "nan"), ("inf", "inf"), ("string", '"0"')]:
    add(run_probe(f"bounds-rotation-{pid}", "bounds", suite(envmap=env_with((), rotation=rot))))
for pid, rot in [("1e300", "1e300"), ("1e10", "1e10"), ("neg-720", "-720.0"), ("neg-zero", "-0.0"), ("1e-300", "1e-300")]:
    add(run_probe(f"bounds-rotation-{pid}", "silent" if pid in ("1e300", "1e10") else "bounds",
                  suite(envmap=env_with((), rotation=rot), sweep=sweep("[60]", "[0, 90]")), expect={0, 1, 2},
                  check=(lambda f, p: refused_early(f, p) if p.returncode == 2 else gt_rt_agree()(f, p)),
                  files={"env.exr": gradient_env()}))
add(run_probe("bounds-envmap-4x2", "bounds", suite(), files={"env.exr": exr(h=2, w=4)}))
add(run_probe("bounds-envmap-2x1", "bounds", suite(), files={"env.exr": exr(h=1, w=2)}))
add(run_probe("bounds-envmap-square", "bounds", suite(), files={"env.exr": exr(h=8, w=8)}))
add(run_probe("bounds-envmap-float32max", "bounds", suite(), files={"env.exr": exr(value=3.4e38)},
              expect={0, 1, 2}, check=ok_or_refused))
add(run_probe("bounds-envmap-lights-unknown", "bounds", suite(envmap=env_with(("nope",)))))
add(run_probe("bounds-envmap-lights-string", "bounds", suite(envmap=ENV + 'lights = "L"\n')))

# ---------------------------------------------------------------- bounds: lights

for pid, kw in [("pos-z0", dict(position="[0.0, 0.0, 0.0]")), ("pos-neg-zero", dict(position="[0.1, 0.1, -0.0]")),
                ("pos-nan", dict(position="[nan, 0.0, 1.0]")), ("pos-inf", dict(position="[0.0, 0.0, inf]")),
                ("pos-1e300", dict(position="[0.0, 0.0, 1e300]")), ("pos-x-1e300", dict(position="[1e300, 0.0, 1.0]")),
                ("pos-2", dict(position="[0.0, 1.0]")), ("intensity-neg", dict(intensity="[-1.0, 1.0, 1.0]")),
                ("intensity-nan", dict(intensity="[nan, 1.0, 1.0]")), ("intensity-inf", dict(intensity="[inf, 1.0, 1.0]")),
                ("intensity-1e300", dict(intensity="[1e300, 1e300, 1e300]")),
                ("intensity-1e39", dict(intensity="[1e39, 1e39, 1e39]"))]:
    add(run_probe(f"bounds-light-point-{pid}", "bounds", lit(light(**kw))))
add(run_probe("bounds-light-type-area", "bounds", lit(light(kind="area"))))
add(run_probe("bounds-light-point-with-target", "bounds", lit(light() + "target = [0.0, 0.0, 0.0]\n")))
add(run_probe("bounds-light-duplicate-name", "silent", lit(light(intensity="[1.0, 1.0, 1.0]") + "\n" +
                                                        light(intensity="[100.0, 100.0, 100.0]"))))
for pid, kw in [("pos-eq-target", dict(position="[0.2, 0.2, 0.5]", target="[0.2, 0.2, 0.5]")),
                ("cutoff-0", dict(cutoff="0.0")), ("cutoff-90", dict(cutoff="90.0")), ("cutoff-neg", dict(cutoff="-1.0")),
                ("cutoff-nan", dict(cutoff="nan")), ("beam-eq-cutoff", dict(cutoff="20.0", beam="20.0")),
                ("beam-gt-cutoff", dict(cutoff="20.0", beam="30.0")), ("beam-neg", dict(cutoff="20.0", beam="-1.0")),
                ("target-inf", dict(target="[0.0, 0.0, inf]")), ("target-1e300", dict(target="[1e300, 0.0, 0.0]"))]:
    add(run_probe(f"bounds-light-spot-{pid}", "bounds", lit(light("spot", **kw))))

# legal but degenerate lights: GT and model must agree (or the tool must flag the case)
for pid, kw, cls in [
        ("spot-cutoff-1e-9", dict(position="[0.0, 0.0, 1.0]", cutoff="1e-9"), "silent"),
        ("spot-beam-0", dict(position="[0.0, 0.0, 1.0]", cutoff="20.0", beam="0.0"), "silent"),
        ("spot-beam-near-cutoff", dict(position="[0.3, 0.0, 1.0]", target="[0.0, 0.0, 0.0]", cutoff="20.0",
                                       beam="19.999999999"), "silent"),
        ("spot-cutoff-89.9999999", dict(position="[0.0, 0.0, 1.0]", cutoff="89.9999999"), "bounds"),
        ("spot-target-up", dict(position="[0.0, 0.0, 1.0]", target="[0.0, 0.0, 10.0]"), "silent"),
        ("spot-away", dict(position="[0.3, 0.3, 0.5]", target="[1.3, 1.3, 0.5]"), "silent"),
        ("spot-intensity-0", dict(intensity="[0.0, 0.0, 0.0]"), "silent"),
        ("spot-grazing-edge", dict(position="[1.0, 0.0, 0.364]", cutoff="20.0"), "late")]:
    add(run_probe(f"{cls}-light-{pid}", cls, lit(light("spot", **kw), fast=SLOW), expect={0, 1, 2}, check=agree_or_refused))
for pid, kw, cls in [
        ("point-z-1e-9", dict(position="[0.0, 0.0, 1e-9]"), "silent"),
        ("point-z-1e-300", dict(position="[0.0, 0.0, 1e-300]"), "silent"),
        ("point-far-1e9", dict(position="[0.0, 0.0, 1e9]", intensity="[1e18, 1e18, 1e18]"), "silent"),
        ("point-grazing", dict(position="[1.0, 0.0, 1e-7]", intensity="[100.0, 100.0, 100.0]"), "late"),
        ("point-intensity-1e-300", dict(intensity="[1e-300, 1e-300, 1e-300]"), "bounds"),
        ("point-offset-1e30", dict(position="[1e30, 0.0, 1.0]", intensity="[1.0, 1.0, 1.0]"), "bounds")]:
    add(run_probe(f"{cls}-light-{pid}", cls, lit(light(**kw), fast=SLOW), expect={0, 1, 2}, check=agree_or_refused))
# a point light 1e20 m up with I = 1e38 W/sr gives E = 1e-2 W/m^2: a white diffuse patch must see ~3e-3, not 0
add(run_probe("silent-light-point-far-1e20", "silent",
              lit(light(position="[0.0, 0.0, 1e20]", intensity="[1e38, 1e38, 1e38]"),
                  materials=mat(base_color="[1.0, 1.0, 1.0]", roughness="1.0")),
              files={"env.exr": exr(value=0.0)}, expect={0, 1, 2},
              check=lambda f, p: refused_early(f, p) if p.returncode == 2 else lum_between(1e-3, 1e-2)(f, p)))
# the same at the largest distance the suite allows: 1000 m up, I = 1e6 W/sr: E = 1 W/m^2, L = 1/pi for white diffuse
add(run_probe("silent-light-point-far-1000m", "silent",
              lit(light(position="[0.0, 0.0, 1000.0]", intensity="[1e6, 1e6, 1e6]"),
                  materials=mat(base_color="[1.0, 1.0, 1.0]", roughness="1.0"), sweep=sweep("[0]")),
              files={"env.exr": exr(value=0.0)}, expect={0, 1, 2},
              check=lambda f, p: refused_early(f, p) if p.returncode == 2 else lum_between(0.25, 0.4)(f, p)))
add(run_probe("silent-light-point-near-1mm", "silent",
              lit(light(position="[0.0, 0.0, 0.001]", intensity="[1e-6, 1e-6, 1e-6]"), fast=SLOW),
              expect={0, 1, 2}, check=agree_or_refused))

# ---------------------------------------------------------------- bounds: materials and physical

for pid, kw in [("bc-neg", dict(base_color="[-0.1, 0.3, 0.3]")), ("bc-gt1", dict(base_color="[1.0000001, 0.3, 0.3]")),
                ("bc-nan", dict(base_color="[nan, 0.3, 0.3]")), ("bc-4", dict(base_color="[0.1, 0.2, 0.3, 0.4]")),
                ("rough-neg", dict(roughness="-1e-300")), ("rough-inf", dict(roughness="inf")),
                ("rough-gt1", dict(roughness="1.5")), ("metal-nan", dict(metallic="nan")),
                ("metal-2", dict(metallic="2")), ("rough-string", dict(roughness='"0.5"'))]:
    add(run_probe(f"bounds-material-{pid}", "bounds", suite(materials=mat(**kw))))
for pid, kw in [("black-smooth", dict(base_color="[0.0, 0.0, 0.0]", roughness="0.0", metallic="0.0")),
                ("white-rough", dict(base_color="[1.0, 1.0, 1.0]", roughness="1.0", metallic="0.0")),
                ("mirror-metal", dict(base_color="[1.0, 1.0, 1.0]", roughness="0.0", metallic="1.0")),
                ("black-metal", dict(base_color="[0.0, 0.0, 0.0]", roughness="0.0", metallic="1.0")),
                ("rough-1e-300", dict(roughness="1e-300")), ("rough-neg-zero", dict(roughness="-0.0"))]:
    add(run_probe(f"late-material-{pid}", "late", suite(materials=mat(**kw), sweep=sweep("[0, 85]")), **ok))
add(run_probe("late-material-black-smooth-grazing", "late",
              suite(materials=mat(base_color="[0.0, 0.0, 0.0]", roughness="0.0"), sweep=sweep("[89.9]")), **ok))
for pid, phys in [("ior-0.5", "{ ior = 0.5 }"), ("ior-nan", "{ ior = nan }"), ("ior-5", "{ ior = 5.0 }"),
                  ("cond-unknown", '{ conductor = "Xx" }'), ("cond-empty", '{ conductor = "" }'),
                  ("eta-only", "{ eta = [1.0, 1.0, 1.0] }"), ("eta-neg", "{ eta = [-1.0, 1.0, 1.0], k = [1.0, 1.0, 1.0] }"),
                  ("eta-inf", "{ eta = [inf, 1.0, 1.0], k = [1.0, 1.0, 1.0] }"),
                  ("eta-1e300", "{ eta = [1e300, 1.0, 1.0], k = [1.0, 1.0, 1.0] }"),
                  ("k-1e300", "{ eta = [1.0, 1.0, 1.0], k = [1e300, 1e300, 1e300] }"),
                  ("cond-and-eta", '{ conductor = "Cr", eta = [1.0, 1.0, 1.0], k = [1.0, 1.0, 1.0] }'),
                  ("not-table", '"Cr"')]:
    add(run_probe(f"bounds-physical-{pid}", "bounds", suite(materials=mat(metallic="1.0", physical=phys), fast=PHYS)))
add(run_probe("bounds-physical-metal-none", "bounds", suite(materials=mat(metallic="0.5"), fast=PHYS), **ok))
for pid, m in [("ior-1", mat(physical="{ ior = 1.0 }")), ("ior-4", mat(physical="{ ior = 4.0 }")),
               ("eta0-k0", mat(metallic="1.0", physical="{ eta = [0.0, 0.0, 0.0], k = [0.0, 0.0, 0.0] }")),
               ("eta1-k0", mat(metallic="1.0", physical="{ eta = [1.0, 1.0, 1.0], k = [0.0, 0.0, 0.0] }"))]:
    add(run_probe(f"late-physical-{pid}", "late", suite(materials=m, fast=PHYS), expect={0, 1, 2}, check=ok_or_refused))

# ---------------------------------------------------------------- bounds: [settings]

for key, v in [("specular.lod_bias", "inf"), ("specular.lod_bias", "nan"), ("specular.lod_bias", "-inf"),
               ("ldr.exposure_ev", "inf"), ("ldr.exposure_ev", "1e308"), ("display.exposure_ev", "-1e308"),
               ("display.exposure_ev", "inf"), ("ldr.boost", "1e300"), ("ldr.boost", "inf"), ("ldr.boost", "-1.0"),
               ("ldr.exponent", "1e308"), ("ldr.exponent", "0.0"), ("ldr.base", "inf"), ("ldr.base", "nan"),
               ("display.white", "inf"), ("display.white", "-1.0"), ("sh.order", "0"), ("sh.order", "6"),
               ("sh.window", '"gauss"'), ("sh.downsample", "0"), ("sh.downsample", "65"), ("dp.resolution", "3"),
               ("dp.resolution", "16384"), ("dp.resolution", "0"), ("dp.border", "1"), ("dp.mip_levels", "-1"),
               ("dp.mip_levels", "99"), ("dp.mip_filter", '"lanczos"'), ("dp.supersample", "0"), ("dp.supersample", "17"),
               ("specular.samples", "0"), ("specular.samples", "65537"), ("specular.samples", "32.0"),
               ("specular.samples", '"32"'), ("specular.sequence", '""'), ("specular.lod_formula", "1"),
               ("lut.size", "1"), ("lut.size", "4097"), ("lut.samples", "0"), ("lut.samples", str(2 ** 20 + 1)),
               ("lut.precision", '"float8"'), ("lut.g_term", '"x"'), ("lut.filter", "true"), ("ldr.capture", '"yes"'),
               ("ldr.bits", "0"), ("ldr.bits", "17"), ("ldr.itmo", '"reinhard"'), ("display.operator", '"aces"'),
               ("specular.lod_bias", '"1"'), ("specular.bogus", "1"), ("bogus", "1")]:
    add(run_probe(f"bounds-settings-{key}-{v.strip(chr(34)) or 'empty'}", "bounds", setting(key, v)))
add(run_probe("bounds-settings-not-table", "bounds", suite(top="settings = 5\n")))
add(run_probe("bounds-settings-group-scalar", "bounds", setting("specular", "5")))
add(run_probe("bounds-settings-sh-downsample-64-tiny-map", "late", setting("sh.downsample", "64"), expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("bounds-settings-ldr-base-1e-300", "bounds", setting("ldr.base", "1e-300"), expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("bounds-settings-ldr-bits-1", "bounds", setting("ldr.bits", "1", fast=SLOW.replace("ladder = false",
                                                                                                  "ladder = true")),
              **ok))
add(run_probe("bounds-settings-dp-8192-ss16", "scale",
              suite(extra="[settings]\ndp.resolution = 8192\ndp.supersample = 16\n"), expect={0, 1, 2},
              check=ok_or_refused, timeout=120))
add(run_probe("bounds-settings-lut-4096-2pow20", "scale", suite(extra="[settings]\nlut.size = 4096\nlut.samples = 1048576\n"),
              expect={0, 1, 2}, check=ok_or_refused, timeout=120))

# ---------------------------------------------------------------- bounds: pareto (suite) -- refused before the GT

for pid, v in [("resolution-3", '["dp.resolution=3"]'), ("samples-0", '["specular.samples=0"]'),
               ("lod-bias-nan", '["specular.lod_bias=nan"]'), ("exposure-inf", '["ldr.exposure_ev=inf"]'),
               ("mip-levels-99", '["dp.mip_levels=0,99"]')]:
    add(run_probe(f"late-pareto-{pid}", "late", suite(top=f"pareto = {v}\n"), expect={2}, check=refused_early))
for pid, v in [("dup-key", '["specular.samples=8", "specular.samples=16"]'), ("unknown", '["foo.bar=1"]'),
               ("no-eq", '["specular.samples"]'), ("empty-values", '["specular.samples="]'), ("not-list", '"x"'),
               ("ints", "[1, 2]"), ("empty-item", '["specular.samples=8,,16"]'), ("empty-string", '[""]')]:
    add(run_probe(f"bounds-pareto-{pid}", "bounds", suite(top=f"pareto = {v}\n")))
add(run_probe("bounds-pareto-dup-values", "bounds", suite(top='pareto = ["specular.samples=8,8,8"]\n'),
              expect={0, 1, 2}, check=ok_or_refused))

# ---------------------------------------------------------------- bounds: decors and images

for pid, d in [("res-7", "resolution = 7\n"), ("res-4097", "resolution = 4097\n"), ("seed-neg", "seed = -1\n"),
               ("seed-float", "seed = 1.5\n"), ("proc-unknown", ""), ("proc-and-maps", 'maps = "m"\n')]:
    text = '[[decors]]\nname = "d"\nprocedural = "' + ("nope" if pid == "proc-unknown" else "wood_knot") + '"\n' + d
    add(run_probe(f"bounds-decor-{pid}", "bounds", suite(extra=text)))
add(run_probe("bounds-decor-seed-int64max", "bounds",
              images(decor_text=IMG_DECOR + f"seed = {2 ** 63 - 1}\n"), expect={0, 1, 2}, check=ok_or_refused))
for pid, keys in [("repeat-tiny", "repeat_m = [1e-5, 1e-5]\n"), ("repeat-nan", "repeat_m = [nan, 0.3]\n"),
                  ("repeat-3", "repeat_m = [0.3, 0.3, 0.3]\n"), ("height-neg", "height_scale_m = -1e-3\n"),
                  ("height-inf", "height_scale_m = inf\n"), ("height-1e300", "height_scale_m = 1e300\n"),
                  ("repeat-1e300", "repeat_m = [1e300, 1e300]\n")]:
    text, files = folder_decor(keys)
    exp = "exit2" if pid in ("repeat-tiny", "repeat-nan", "repeat-3", "height-neg", "height-inf") else {0, 1, 2}
    add(run_probe(f"bounds-decor-{pid}", "bounds", images(decor_text=text), files=files, expect=exp,
                  check=None if exp == "exit2" else ok_or_refused))
for pid, kw in [("width-7", dict(width="7")), ("width-4097", dict(width="4097")), ("spp-1", dict(spp="1")),
                ("spp-nan", dict(spp="nan")), ("table-tiny", dict(table="[0.001, 0.7]")),
                ("table-inf", dict(table="[inf, 0.7]")), ("noise-0", dict(noise="0.0")), ("noise-2", dict(noise="2.0")),
                ("noise-nan", dict(noise="nan")), ("views-unknown", dict(views='["nope"]')), ("views-empty", dict(views="[]")),
                ("decors-unknown", dict(decors='["nope"]')), ("spp-2pow24p1", dict(spp=str(2 ** 24 + 1))),
                ("spp-2pow40", dict(spp=str(2 ** 40))), ("spp-1e12", dict(spp=str(10 ** 12)))]:
    add(run_probe(f"bounds-images-{pid}", "bounds", images(**kw), timeout=60))
add(run_probe("bounds-images-table-1e300", "bounds", images(table="[1e300, 1e300]"), expect={0, 1, 2},
              check=ok_or_refused, timeout=90))
add(run_probe("late-images-minimal", "late", images(), timeout=90, **ok))

# ---------------------------------------------------------------- bounds: [gate]

for pid, g in [("alpha-0", "alpha = 0.0"), ("alpha-1", "alpha = 1.0"), ("alpha-nan", "alpha = nan"),
               ("alpha-neg", "alpha = -0.01"), ("tol-neg", "tolerance_pp = -1e-9"), ("tol-inf", "tolerance_pp = inf"),
               ("pixfrac-1", "pixel_fraction = 1.0"), ("unknown", "beta = 1"),
               ("mat-unknown", "[gate.materials]\nnope = 0.1"), ("mat-inf", "[gate.materials]\noak = inf"),
               ("mat-scalar", "materials = 0.1")]:
    add(run_probe(f"bounds-gate-{pid}", "bounds", suite(extra=f"[gate]\n{g}\n")))
add(run_probe("bounds-gate-alpha-1e-300", "bounds", suite(extra="[gate]\nalpha = 1e-300\ntolerance_pp = 100.0\n"), **ok))

# ---------------------------------------------------------------- bounds: --set

for pid, v in [("nan-lod", "specular.lod_bias=nan"), ("inf-lod", "specular.lod_bias=inf"),
               ("1e400-exposure", "ldr.exposure_ev=1e400"), ("inf-display-exposure", "display.exposure_ev=-inf"),
               ("inf-white", "display.white=inf"), ("unknown", "foo.bar=1"), ("empty", ""), ("no-eq", "specular.samples"),
               ("eq-only", "="), ("empty-value", "specular.samples="), ("float-int", "specular.samples=32.5"),
               ("bool-garbage", "dp.border=maybe"), ("resolution-3", "dp.resolution=3"),
               ("samples-huge", "specular.samples=99999999999999999999999"), ("group-only", "specular=1"),
               ("window-empty", "sh.window=")]:
    add(S(f"bounds-set-{pid}", "bounds", ["run", "s.toml", "--out", "out", "--quiet", "--set", v]))

# ---------------------------------------------------------------- bounds: --gt-seed, --alpha, --tolerance

for pid, v in [("neg", "-1"), ("2pow31", str(2 ** 31)), ("huge", str(10 ** 30))]:
    add(S(f"bounds-gt-seed-{pid}", "bounds", ["run", "s.toml", "--out", "out", "--quiet", "--gt-seed", v]))
for pid, v in [("float", "1.5"), ("nan", "nan")]:
    add(S(f"bounds-gt-seed-{pid}", "bounds", ["run", "s.toml", "--out", "out", "--quiet", "--gt-seed", v]))
add(S("bounds-gt-seed-max-ok", "bounds", ["run", "s.toml", "--out", "out", "--quiet", "--gt-seed", str(2 ** 31 - 1)], **ok))
for pid, args in [("alpha-nan", ["--alpha", "nan"]), ("alpha-5", ["--alpha", "5"]),
                  ("tolerance-neg", ["--tolerance", "-1"]), ("tolerance-inf", ["--tolerance", "inf"])]:
    add(S(f"silent-run-{pid}-no-baseline", "silent", ["run", "s.toml", "--out", "out", "--quiet", *args]))
for pid, args in [("alpha-nan", ["--alpha", "nan"]), ("alpha-inf", ["--alpha", "inf"]), ("alpha-0", ["--alpha", "0"]),
                  ("alpha-1", ["--alpha", "1"]), ("alpha-neg", ["--alpha", "-0.5"]),
                  ("tolerance-nan", ["--tolerance", "nan"]), ("tolerance-inf", ["--tolerance", "inf"]),
                  ("tolerance-neg", ["--tolerance", "-0.001"]), ("alpha-garbage", ["--alpha", "x"])]:
    add(P(f"bounds-compare-{pid}", "bounds", ["compare", "a", "b", *args]))
add(two_runs("late-run-baseline-alpha-nan", "late", ["run", "s.toml", "--out", "out/cur", "--quiet", "--baseline", "out/base", "--alpha", "nan"],
                            expect={2}, check=late_after_baseline))
add(two_runs("late-run-baseline-tolerance-neg", "late", ["run", "s.toml", "--out", "out/cur", "--quiet", "--baseline", "out/base",
                             "--tolerance", "-1"], expect={2}, check=late_after_baseline))
add(two_runs("silent-compare-json-strict", "silent", ["compare", "out/base", "out/base", "--tolerance", "0", "--json", "out/c.json"],
                            expect="ok", check=strict_file_json("out/c.json")))
add(two_runs("silent-compare-json-tolerance-huge", "silent", ["compare", "out/base", "out/base", "--tolerance", "100", "--alpha", "1e-300",
                             "--json", "out/c.json"], expect="ok", check=strict_file_json("out/c.json")))

# ---------------------------------------------------------------- bounds: decompose

DC = ["decompose", "s.toml", "--material", "oak", "--envmap", "env"]
for pid, args in [("theta-nan", ["--theta", "nan"]), ("theta-inf", ["--theta", "inf"]), ("theta-90", ["--theta", "90"]),
                  ("theta-neg", ["--theta", "-1"]), ("phi-inf", ["--theta", "30", "--phi", "inf"]),
                  ("phi-nan", ["--theta", "30", "--phi", "nan"]), ("phi-neg-inf", ["--theta", "30", "--phi", "-inf"])]:
    add(S(f"bounds-decompose-{pid}", "bounds", DC + args))
add(S("bounds-decompose-material-unknown", "bounds",
      ["decompose", "s.toml", "--material", "nope", "--envmap", "env", "--theta", "30"]))
add(S("bounds-decompose-envmap-unknown", "bounds",
      ["decompose", "s.toml", "--material", "oak", "--envmap", "nope", "--theta", "30"]))
add(S("silent-decompose-json-strict", "silent", DC + ["--theta", "30", "--json"], expect="ok", check=strict_stdout_json))
add(S("silent-decompose-json-theta-89.99999", "silent", DC + ["--theta", "89.99999", "--json"], expect={0, 2},
      check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0 else None))
add(S("silent-decompose-json-phi-1e300", "silent", DC + ["--theta", "30", "--phi", "1e300", "--json"],
      files={"env.exr": gradient_env()}, expect={0, 2}, check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0
      else None))
add(S("silent-decompose-json-black-map", "silent", DC + ["--theta", "30", "--json"], files={"env.exr": exr(value=0.0)},
      expect={0, 2}, check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0 else None))
add(S("silent-decompose-set-lod-nan-json", "silent", DC + ["--theta", "30", "--json", "--set", "specular.lod_bias=nan"]))

# ---------------------------------------------------------------- bounds: --vary and --target

SW = ["sweep", "s.toml", "--out", "out", "--quiet"]
TU = ["tune", "s.toml", "--out", "out", "--quiet"]
for pid, v in [("empty", ""), ("key-only", "specular.samples"), ("no-values", "specular.samples="), ("a-eq", "a="),
               ("unknown", "foo.bar=1,2"), ("nan-int", "specular.samples=nan"), ("empty-item", "specular.samples=8,,16"),
               ("eq-only", "=")]:
    add(S(f"bounds-vary-{pid}", "bounds", SW + ["--vary", v]))
add(S("bounds-vary-dup-key", "bounds", SW + ["--vary", "specular.samples=8", "--vary", " specular.samples =16"]))
for pid, v in [("samples-0", "specular.samples=8,0"), ("resolution-3", "dp.resolution=3"),
               ("lod-nan", "specular.lod_bias=nan"), ("lod-inf", "specular.lod_bias=1,inf"),
               ("exposure-1e400", "ldr.exposure_ev=1e400"), ("white-inf", "display.white=inf"),
               ("mip-levels-99", "dp.mip_levels=99")]:
    add(S(f"late-vary-{pid}", "late", SW + ["--vary", v], expect={2}, check=refused_early))
add(S("late-tune-vary-samples-0", "late", TU + ["--vary", "specular.samples=0,8", "--target", "p95_rel_error<=0.5"],
      expect={2}, check=refused_early))
add(S("bounds-vary-dup-values", "bounds", SW + ["--vary", "specular.samples=8,8"], expect={0, 2},
      check=lambda f, p: refused_early(f, p) if p.returncode == 2 else strict_file_json("out/sweep.json")(f, p)))
for pid, t in [("nan", "p95_rel_error<=nan"), ("inf-word", "p95_rel_error<=inf"), ("empty", "p95_rel_error<="),
               ("garbage", "garbage"), ("unknown-metric", "foo<=0.1"), ("ge", "p95_rel_error>=0.1"),
               ("dots", "p95_rel_error<=.."), ("e-only", "p95_rel_error<=1e"), ("plus-minus", "p95_rel_error<=+-"),
               ("two-dots", "p95_rel_error<=1.2.3")]:
    add(S(f"bounds-target-{pid}", "bounds", TU + ["--vary", "specular.samples=8,16", "--target", t]))
for pid, t in [("negative", "p95_rel_error<=-1"), ("1e999", "p95_rel_error<=1e999")]:
    add(S(f"late-target-{pid}", "late", TU + ["--vary", "specular.samples=8,16", "--target", t], expect={2},
          check=refused_early))
add(S("silent-tune-stdout-json", "silent", TU + ["--vary", "specular.samples=8,16", "--target", "p95_rel_error<=10"],
      expect="ok", check=strict_stdout_json))
add(S("silent-tune-lod-inf-json", "silent", TU + ["--vary", "specular.lod_bias=0,inf", "--target", "p95_rel_error<=10"]))
add(S("silent-sweep-json-black-map", "silent", SW + ["--vary", "specular.samples=8"], files={"env.exr": exr(value=0.0)},
      expect={0, 2}, check=lambda f, p: refused_early(f, p) if p.returncode == 2 else strict_file_json("out/sweep.json")(f, p)))

# ---------------------------------------------------------------- bounds: bench

BE = ["bench", "--out", "out", "--quiet", "--repeats", "1", "--samples", "1"]
for pid, s in [("0x0", "0x0"), ("neg", "-8x-4"), ("garbage", "garbage"), ("empty", ""), ("trailing-comma", "16x8,"),
               ("3d", "16x8x2"), ("not-2-1", "16x16"), ("float", "16.0x8.0")]:
    add(P(f"bounds-bench-sizes-{pid}", "bounds", BE + ["--sizes", s]))
add(P("bounds-bench-sizes-100000x50000", "bounds", BE + ["--sizes", "100000x50000"], timeout=60))
add(P("bounds-bench-sizes-2pow40", "bounds", BE + ["--sizes", f"{2 ** 41}x{2 ** 40}"], timeout=60))
for pid, s in [("0", "0"), ("neg", "-8"), ("huge", str(10 ** 9)), ("empty", ""), ("float", "8.5")]:
    add(P(f"bounds-bench-samples-{pid}", "bounds", ["bench", "--out", "out", "--quiet", "--repeats", "1", "--sizes",
                                                   "16x8", "--samples", s], timeout=60))
for pid, r in [("0", "0"), ("neg", "-1")]:
    add(P(f"bounds-bench-repeats-{pid}", "bounds", ["bench", "--out", "out", "--sizes", "16x8", "--repeats", r]))
add(P("bounds-bench-repeats-huge", "scale", ["bench", "--out", "out", "--quiet", "--sizes", "16x8", "--samples", "1",
                                             "--repeats", str(10 ** 9)], timeout=60))
add(P("bounds-bench-tiny-ok", "bounds", BE + ["--sizes", "16x8"], expect="ok", timeout=120,
      check=strict_file_json("out/bench.json")))

# ---------------------------------------------------------------- bounds: sh

for pid, files in [("missing", {}), ("empty-file", {"env.exr": b""}), ("text-file", {"env.exr": "not an exr\n"}),
                   ("4x2", {"env.exr": exr(h=2, w=4)}), ("square", {"env.exr": exr(h=8, w=8)}),
                   ("nan-pixels", {"env.exr": exr(value=float("nan"))}), ("neg-pixels", {"env.exr": exr(value=-1.0)})]:
    add(P(f"bounds-sh-{pid}", "bounds", ["sh", "env.exr", "--json"], files))
add(P("bounds-sh-directory", "bounds", ["sh", "d", "--json"], {"d/x.txt": "x"}))
for pid, r in [("nan", "nan"), ("inf", "inf"), ("1e300", "1e300")]:
    add(P(f"silent-sh-rotation-{pid}", "silent", ["sh", "env.exr", "--json", "--rotation-deg", r],
          {"env.exr": gradient_env()}, expect={0, 2}, check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0
          else None))
add(P("silent-sh-json-float32max", "silent", ["sh", "env.exr", "--json"], {"env.exr": exr(value=3.4e38)},
      expect={0, 2}, check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0 else None))
add(P("silent-sh-json-clamped-inf", "silent", ["sh", "env.exr", "--json", "--clamp-bad-pixels"],
      {"env.exr": exr(value=float("inf"))}, expect={0, 2},
      check=lambda f, p: strict_stdout_json(f, p) if p.returncode == 0 else None))
add(P("silent-sh-json-black", "silent", ["sh", "env.exr", "--json"], {"env.exr": exr(value=0.0)}, expect="ok",
      check=strict_stdout_json))

# ---------------------------------------------------------------- late: degenerate legal scenes

add(run_probe("late-envmap-black", "late", suite(), files={"env.exr": exr(value=0.0)}, expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("late-envmap-black-ladder", "late", suite(fast="ladder = true\ncross_check = true\nphysical = false\n"),
              files={"env.exr": exr(value=0.0)}, expect={0, 1, 2}, check=ok_or_refused))
add(run_probe("late-envmap-constant-ladder", "late",
              suite(fast="ladder = true\ncross_check = true\nphysical = false\n"), files={"env.exr": exr(value=0.7)}, **ok))
add(run_probe("late-envmap-8x4-minimal", "late", suite(), files={"env.exr": exr(h=4, w=8, value=0.5)}, **ok))
add(run_probe("late-envmap-denormal", "late", suite(), files={"env.exr": exr(value=1e-40)}, expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("late-envmap-one-hot", "late", suite(sweep=sweep("[0, 60]")),
              files={"env.exr": exr(rgb=np.pad(np.full((1, 1, 3), 1000.0), ((0, 7), (0, 15), (0, 0))))},
              expect={0, 1, 2}, check=ok_or_refused))
# one bright texel in the zenith row: GT must see it (the model does), or the exact reference must flag the GT
add(run_probe("silent-envmap-zenith-texel", "silent", suite(sweep=sweep("[0]"), fast=SLOW),
              files={"env.exr": exr(rgb=np.pad(np.full((1, 1, 3), 1000.0), ((0, 7), (0, 15), (0, 0))))},
              expect={0, 1, 2}, check=lambda f, p: refused_early(f, p) if p.returncode == 2 else
              lum_between(0.5, 1e3, which=("gt",))(f, p)))
add(run_probe("late-envmap-clamped-all-inf", "late", suite(envmap=ENV + "clamp_bad_pixels = true\n"),
              files={"env.exr": exr(value=float("inf"))}, expect={0, 1, 2}, check=ok_or_refused))
add(run_probe("late-black-env-zero-light", "late",
              lit(light(intensity="[0.0, 0.0, 0.0]")), files={"env.exr": exr(value=0.0)}, expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("late-grazing-ladder", "late", suite(fast="ladder = true\ncross_check = true\nphysical = false\n",
                                                   sweep=sweep("[89.9]")), **ok))
add(run_probe("late-pareto-dup-values-after-gt", "late", suite(top='pareto = ["specular.samples=8,8"]\n'),
              expect={0, 1, 2}, check=ok_or_refused))

# ---------------------------------------------------------------- scale


def many_materials(n, dup=False):
    def write(p: Path):
        body = "".join(f'[[materials]]\nname = "m{i}"\nbase_color = [0.5, 0.5, 0.5]\nroughness = 0.5\nmetallic = 0.0\n'
                       for i in range(n))
        if dup:
            body += '[[materials]]\nname = "m0"\nbase_color = [0.5, 0.5, 0.5]\nroughness = 0.5\nmetallic = 0.0\n'
        p.write_text(suite(materials=body))
    return write


def many_envmaps(n, same_name=False, bad_material=True):
    def write(p: Path):
        body = "".join(f'[[envmaps]]\nname = "{"e" if same_name else f"e{i}"}"\nfile = "env.exr"\n' for i in range(n))
        mats = MAT + MAT if bad_material else MAT  # a duplicate material name: refused after the env maps
        p.write_text(suite(envmap=body, materials=mats))
    return write


def many_lights(n):
    def write(p: Path):
        body = "".join(f'[[lights]]\nname = "l{i}"\ntype = "point"\nposition = [0.0, 0.0, 1.0]\n'
                       f'intensity = [1e-6, 1e-6, 1e-6]\n' for i in range(n))
        names = ", ".join(f'"l{i}"' for i in range(n))
        p.write_text(suite(top=body, envmap=ENV + f"lights = [{names}]\n"))
    return write


def text_file(fn):
    def write(p: Path):
        p.write_text(fn())
    return write


add(run_probe("scale-materials-200k-dup", "scale", files={"s.toml": many_materials(200_000, dup=True)}, timeout=60))
add(run_probe("scale-materials-200k", "scale", files={"s.toml": many_materials(200_000)}, timeout=60,
              expect={2}, check=refused_early))
add(run_probe("scale-envmaps-10k-same-name", "scale", files={"s.toml": many_envmaps(10_000, same_name=True)}, timeout=60))
add(run_probe("scale-envmaps-20k-then-bad", "scale", files={"s.toml": many_envmaps(20_000)}, timeout=60))
add(run_probe("scale-lights-100k", "scale", files={"s.toml": many_lights(100_000)}, timeout=120, expect={0, 1, 2},
              check=ok_or_refused))
add(run_probe("scale-sweep-100k-dup-theta", "scale",
              suite(sweep="[sweep]\ntheta_deg = [" + ", ".join(["30"] * 100_000) + "]\nphi_deg = [0]\n"), timeout=60))
add(run_probe("scale-sweep-100k-distinct", "scale",
              suite(sweep="[sweep]\ntheta_deg = [" + ", ".join(f"{30 + i * 1e-4:.4f}" for i in range(100_000))
                    + "]\nphi_deg = [0]\n"), timeout=60, expect={2}, check=refused_early))
add(run_probe("scale-name-50MB", "scale", files={"s.toml": text_file(lambda: suite().replace(
    'name = "adv"', 'name = "' + "x" * 50_000_000 + '"'))}, timeout=120, expect={0, 1, 2}, check=ok_or_refused))
add(run_probe("scale-nested-inline-10k", "scale", files={"s.toml": text_file(lambda: suite(
    top="settings = " + "{a = " * 10_000 + "1" + "}" * 10_000 + "\n"))}, timeout=60))
add(run_probe("scale-nested-arrays-10k", "scale", files={"s.toml": text_file(lambda: suite(
    top="pareto = " + "[" * 10_000 + "]" * 10_000 + "\n"))}, timeout=60))
add(run_probe("scale-nested-dotted-5k", "scale", files={"s.toml": text_file(lambda: suite(
    extra="[settings]\n" + ".".join(["a"] * 5_000) + " = 1\n"))}, timeout=60))
add(run_probe("scale-pareto-1000x1000", "scale", suite(top='pareto = ["specular.samples=' + ",".join(
    str(i) for i in range(1, 1001)) + '", "lut.size=' + ",".join(str(i) for i in range(2, 1002)) + '"]\n'),
    timeout=60, expect={2}, check=refused_early))
add(S("scale-vary-14k-values", "scale", SW + ["--vary", "specular.lod_bias=" + ",".join(f"{i * 1e-5:.5f}"
                                                                                     for i in range(14_000))],
      timeout=60, expect={2}, check=refused_early))

PROBES = P_
