"""The ``decorval`` command.

Sub-commands::

    decorval run SUITE.toml --out DIR [--set KEY=VALUE ...] [--gt-cache DIR | --no-gt-cache]
                                           run a suite: DIR/results.json and DIR/report.html
    decorval report RESULTS.json [--out]   rebuild the HTML report from a results file
    decorval sh ENVMAP.exr [--json]        order-3 SH coefficients of an env map
    decorval sweep SUITE.toml --vary KEY=V1,V2 [--vary ...] --out DIR
                                           error vs measured cost of every combination; Pareto plot
    decorval tune SUITE.toml --target 'p95_rel_error<=0.02' --vary ... --out DIR
                                           the cheapest combination meeting the target
    decorval decompose SUITE.toml --material M --envmap E --theta T [--phi P] [--json]
                                           the approximation ladder of one case
    decorval bench [--sizes 1024x512,...] [--backend llvm|cuda] --out DIR
                                           precompute stages and forward pass timed (seed's Table 1)

Bad input (a suite key, a missing file, an unusable libLLVM) ends with one
line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from realtime_model import BackendError  # no drjit import: safe before the libLLVM check

from .errors import InputError

EXIT_BAD_INPUT = 2


def _apply_sets(suite, sets):
    """The suite with ``--set KEY=VALUE`` overrides of its real-time settings (one-line errors)."""
    if not sets:
        return suite
    import dataclasses
    from realtime_model.settings import parse_value
    flat = {}
    for item in sets:
        key, eq, text = item.partition("=")
        if not eq:
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. specular.samples=64")
        try:
            flat[key.strip()] = parse_value(key.strip(), text.strip())
        except ValueError as exc:
            raise InputError(f"--set {exc}") from None
    try:
        return dataclasses.replace(suite, settings=suite.settings.with_overrides(flat))
    except ValueError as exc:
        raise InputError(f"--set {exc}") from None


def _gt_cache(args):
    """The GT cache of ``--gt-cache DIR`` (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt), or None."""
    if getattr(args, "no_gt_cache", False):
        return None
    from .gt_cache import GTCache
    return GTCache(args.gt_cache)


def _cache_line(cache) -> None:
    if cache is not None and cache.hits + cache.misses:
        print(f"decorval: GT cache {cache.root}: {cache.hits} reused, {cache.misses} rendered"
              + (f", {cache.damaged} damaged entries replaced" if cache.damaged else ""), file=sys.stderr)


def _cmd_run(args) -> int:
    from .suite import load_suite
    suite = _apply_sets(load_suite(args.suite), args.set)  # before Mitsuba loads: bad input fails fast
    from .report import build_report
    from .runner import run_suite
    out = Path(args.out)
    cases = suite.cases()
    print(f"decorval: suite {suite.name!r}: {len(cases)} cases, GT {suite.spp} spp; writing {out}/", file=sys.stderr)
    cache = _gt_cache(args)
    data = run_suite(suite, out, progress=None if args.quiet else sys.stderr, gt_cache=cache, resume=not args.fresh)
    _cache_line(cache)
    rep = build_report(data, out / "report.html")
    print(f"decorval: wrote {out / 'results.json'} and {rep}", file=sys.stderr)
    return 0


def _cmd_report(args) -> int:
    from .report import build_report
    from .results import read_results
    data = read_results(args.results)
    out = Path(args.out) if args.out else Path(args.results).with_name("report.html")
    build_report(data, out)
    print(f"decorval: wrote {out}", file=sys.stderr)
    return 0


def _cmd_sh(args) -> int:
    path = Path(args.envmap)
    if not path.is_file():
        raise InputError(f"{path}: no such env map file")
    from .imageio import CLAMP_BAD_PIXELS, read_envmap
    if args.clamp_bad_pixels:
        CLAMP_BAD_PIXELS.add(str(path.resolve()))
    rgb = read_envmap(path)
    from realtime_model import envmap, sh_irradiance
    L = sh_irradiance.sh_project(envmap.Equirect.from_array(rgb, args.rotation_deg))
    if args.json:
        print(json.dumps({"order": sh_irradiance.SH_ORDER, "index": [list(i) for i in sh_irradiance.SH_INDEX],
                          "coefficients": [[float(v) for v in row] for row in L]}))
    else:
        print(f"# {path}: SH coefficients L_lm (order {sh_irradiance.SH_ORDER}), RGB")
        for (l, m), row in zip(sh_irradiance.SH_INDEX, L):
            print(f"L[{l},{m:+d}] = {row[0]: .6e} {row[1]: .6e} {row[2]: .6e}")
    return 0


def _cmd_decompose(args) -> int:
    from .suite import load_suite
    suite = _apply_sets(load_suite(args.suite), args.set)
    mats = {m.name: m for m in suite.materials}
    envs = {e.name: e for e in suite.envmaps}
    if args.material not in mats:
        raise InputError(f"{args.suite}: --material {args.material!r}: not in the suite (has: {', '.join(mats)})")
    if args.envmap not in envs:
        raise InputError(f"{args.suite}: --envmap {args.envmap!r}: not in the suite (has: {', '.join(envs)})")
    if not 0.0 <= args.theta < 90.0:
        raise InputError(f"--theta {args.theta}: must be in [0, 90)")
    import dataclasses
    from .ladder import CAUSES, marginal
    from .runner import SuiteRunner
    from .suite import Case
    one = dataclasses.replace(suite, ladder=True)
    rec = SuiteRunner(one, Path("."), progress=None, gt_cache=_gt_cache(args)).run_case(
        Case(mats[args.material], envs[args.envmap], args.theta, args.phi))
    if args.json:
        print(json.dumps({k: rec[k] for k in ("material", "envmap", "theta_deg", "phi_deg", "ladder")}))
        return 0
    print(f"# {args.material} under {args.envmap}, theta={args.theta:g} phi={args.phi:g} "
          f"(GT {suite.spp} spp; errors relative to GT luminance)")
    d = marginal(rec["ladder"])
    for s in rec["ladder"]:
        step = s["step"]
        extra = f"  z vs GT {s['z']:+.2f}" if step == "exact" else ""
        cause = f"  {100 * d[step]:+8.2f}%  {CAUSES[step]}" if step in d else ""
        print(f"{step:12s} rel {100 * s['rel_error']:+8.2f}%{cause}{extra}")
    return 0


def _cmd_sweep(args) -> int:
    from .suite import load_suite
    from .sweep import parse_target, parse_vary
    suite = _apply_sets(load_suite(args.suite), args.set)
    vary = parse_vary(args.vary)
    target = parse_target(args.target) if getattr(args, "target", None) else None
    from .report import build_sweep_report
    from .sweep import run_sweep, tune
    out = Path(args.out)
    cache = _gt_cache(args)
    data = run_sweep(suite, vary, out, progress=None if args.quiet else sys.stderr, gt_cache=cache)
    _cache_line(cache)
    chosen = tune(data, *target) if target else None
    rep = build_sweep_report(data, out / "sweep.html", chosen)
    print(f"decorval: wrote {out / 'sweep.json'} and {rep}", file=sys.stderr)
    if target is None:
        return 0
    metric, limit = target
    if chosen is None:
        best = min(data["points"], key=lambda p: p[metric])
        print(f"decorval: no setting meets {metric} <= {limit:g} (best: {best[metric]:.4g} with {best['settings']})",
              file=sys.stderr)
        return 1
    sets = " ".join(f"--set {k}={v}" for k, v in chosen["settings"].items())
    print(json.dumps({"settings": chosen["settings"], "set_args": sets,
                      **{k: chosen[k] for k in ("mean_rel_error", "p95_rel_error", "max_rel_error",
                                                "precompute_ms", "shade_ms_per_mpx", "frame_ms")}}))
    print(f"decorval: cheapest setting with {metric} <= {limit:g}: {sets} "
          f"({metric} {chosen[metric]:.4g}, frame {chosen['frame_ms']:.0f} ms)", file=sys.stderr)
    return 0


def _cmd_bench(args) -> int:
    from .bench import build_bench_report, parse_sizes, run_bench
    from .results import write_results
    sizes = parse_sizes(args.sizes)
    samples = []
    for x in args.samples.split(","):
        try:
            samples.append(int(x))
        except ValueError:
            raise InputError(f"--samples {args.samples!r}: expected integers, e.g. 8,32,128") from None
    if args.repeats < 1:
        raise InputError(f"--repeats {args.repeats}: at least 1")
    from realtime_model import _dr
    if args.backend != _dr.BACKEND:  # the array types are fixed at import: run the bench in a fresh process
        if not _dr.backend_available(args.backend):
            raise InputError(f"--backend {args.backend}: drjit finds no {args.backend.upper()} device or driver on "
                             f"this machine; the {args.backend} row stays 'not measured'")
        import os
        import subprocess
        cmd = [sys.executable, "-m", "validation.cli", "bench", "--sizes", args.sizes, "--backend", args.backend,
               "--samples", args.samples, "--repeats", str(args.repeats), "--out", args.out]
        return subprocess.call(cmd + (["--quiet"] if args.quiet else []),
                               env=dict(os.environ, DECORVAL_BACKEND=args.backend))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = run_bench(sizes, args.backend, args.repeats, samples, progress=None if args.quiet else sys.stderr)
    write_results(out / "bench.json", data)
    rep = build_bench_report(data, out / "bench.html")
    print(f"decorval: wrote {out / 'bench.json'} and {rep}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="decorval", description="Validate real-time IBL of decor against Mitsuba 3 GT.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a suite and write results.json + report.html")
    r.add_argument("suite", help="suite TOML file")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--quiet", action="store_true", help="no per-case progress lines")
    r.add_argument("--fresh", action="store_true",
                   help="start over instead of resuming an interrupted run in --out (same suite, settings, code)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a real-time setting, e.g. specular.samples=64 (repeatable)")
    r.set_defaults(func=_cmd_run)
    rp = sub.add_parser("report", help="rebuild report.html from results.json")
    rp.add_argument("results")
    rp.add_argument("--out", help="output HTML (default: beside the results)")
    rp.set_defaults(func=_cmd_report)
    s = sub.add_parser("sh", help="print the order-3 SH coefficients of an env map")
    s.add_argument("envmap")
    s.add_argument("--json", action="store_true", help='JSON: {"order": 3, "coefficients": [[r,g,b] x 9]}')
    s.add_argument("--rotation-deg", type=float, default=0.0, help="rotation of the map about +Z")
    s.add_argument("--clamp-bad-pixels", action="store_true",
                   help="set NaN and negative pixels to 0 and +inf to the map's largest finite value instead of refusing")
    s.set_defaults(func=_cmd_sh)
    for name, helptext in (("sweep", "error and measured cost of every combination of --vary settings"),
                           ("tune", "the cheapest --vary combination that meets --target")):
        sw = sub.add_parser(name, help=helptext)
        sw.add_argument("suite")
        sw.add_argument("--vary", action="append", required=True, metavar="KEY=V1,V2,...",
                        help="a setting and its values, e.g. specular.samples=8,16,32 (repeatable)")
        sw.add_argument("--out", required=True)
        sw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as for run")
        sw.add_argument("--quiet", action="store_true")
        if name == "tune":
            sw.add_argument("--target", required=True, help="e.g. 'p95_rel_error<=0.02'")
        sw.set_defaults(func=_cmd_sweep)
    b = sub.add_parser("bench", help="time the precompute stages and the forward pass (the seed's Table 1)")
    b.add_argument("--sizes", default="1024x512,2048x1024,4096x2048", help="env map sizes WxH, comma-separated")
    b.add_argument("--backend", default="llvm", choices=("llvm", "cuda"))
    b.add_argument("--samples", default="8,32,128", help="filtered samples of the forward pass, comma-separated")
    b.add_argument("--repeats", type=int, default=7, help="timed calls per stage after the warm-up")
    b.add_argument("--out", required=True)
    b.add_argument("--quiet", action="store_true")
    b.set_defaults(func=_cmd_bench)
    dc = sub.add_parser("decompose", help="the approximation ladder of one case")
    dc.add_argument("suite", help="suite TOML file (materials, env maps, settings)")
    dc.add_argument("--material", required=True)
    dc.add_argument("--envmap", required=True)
    dc.add_argument("--theta", type=float, required=True, help="view zenith angle, degrees")
    dc.add_argument("--phi", type=float, default=0.0, help="view azimuth, degrees")
    dc.add_argument("--json", action="store_true")
    dc.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as for run")
    dc.set_defaults(func=_cmd_decompose)
    for sp in (r, dc, *[sub.choices[n] for n in ("sweep", "tune")]):
        sp.add_argument("--gt-cache", metavar="DIR", default=None,
                        help="GT render cache (default: $DECORVAL_GT_CACHE or ~/.cache/decorval/gt)")
        sp.add_argument("--no-gt-cache", action="store_true", help="render every GT, read and write no cache")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("decorval: interrupted; finished cases are in results.json", file=sys.stderr)
        return 130
    except (InputError, BackendError) as exc:
        print(f"decorval: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:
        from .runner import NonFiniteResults
        if not isinstance(exc, NonFiniteResults):
            raise
        print(f"decorval: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
