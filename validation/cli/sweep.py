"""``decorval sweep`` and ``decorval tune``: error against measured cost of every ``--vary`` combination,
and the cheapest combination that meets ``--target``."""
from __future__ import annotations

import sys

from ..records.vocabulary import SWEEP_METRICS
from .common import add_gt_cache_args, add_only_arg, add_set_arg, cache_line, gt_cache, only_of


def add_parser(sub) -> None:
    for name, helptext in (("sweep", "error and measured cost of every combination of --vary settings"),
                           ("tune", "the cheapest --vary combination that meets --target")):
        sw = sub.add_parser(name, help=helptext)
        sw.add_argument("suite")
        sw.add_argument("--vary", action="append", required=True, metavar="KEY=V1,V2,...",
                        help="a setting and its values, e.g. specular.samples=8,16,32 (repeatable)")
        sw.add_argument("--out", required=True)
        add_set_arg(sw)
        add_only_arg(sw)
        sw.add_argument("--quiet", action="store_true")
        sw.add_argument("--csv", action="store_true", help="also write OUT/sweep.csv, one row per combination")
        if name == "tune":
            sw.add_argument("--target", required=True,
                            help="METRIC<=VALUE [and ...] [where CONDITIONS]: metrics " + ", ".join(SWEEP_METRICS)
                                 + "; CONDITIONS as --only (material=lacquer*,theta<=60), e.g. "
                                   "'p95_rel_error<=0.05 and display_code_diff<=1 where theta<=60'")
        add_gt_cache_args(sw)
        sw.set_defaults(func=main)


def main(args) -> int:
    from ..config import load_suite
    from ..config.vary import apply_sets, check_combinations, check_sweep_knobs, parse_target, parse_vary
    suite = only_of(apply_sets(load_suite(args.suite), args.set), args)
    vary = parse_vary(args.vary)
    check_combinations(suite.settings, vary)  # every combination, before the GT renders
    check_sweep_knobs(suite, vary)
    target = parse_target(args.target) if getattr(args, "target", None) else None
    conditions = _conditions(suite, target) if target else None  # a scope that meets no case fails before the GT
    from ..analysis.pareto import metric_of, tune
    from ..report import build_sweep_report
    from ..run.sweep import run_sweep
    from ..io.files import output_folder
    out = output_folder(args.out, "--out folder")
    cache = gt_cache(args)
    data = run_sweep(suite, vary, out, progress=None if args.quiet else sys.stderr, gt_cache=cache)
    cache_line(cache)
    chosen = tune(data, conditions) if target else None
    rep = build_sweep_report(data, out / "sweep.html", chosen)
    if args.csv:
        from ..io.files import atomic_write
        from ..report.tables import sweep_csv
        atomic_write(out / "sweep.csv", sweep_csv(data).encode())
    print(f"decorval: wrote {out / 'sweep.json'}{', ' + str(out / 'sweep.csv') if args.csv else ''} and {rep}",
          file=sys.stderr)
    if target is None:
        return 0
    from ..io.files import json_text
    if chosen is None:
        m, lim, idx = conditions[0]
        best = min(data["points"], key=lambda p: metric_of(p, m, idx))
        print(f"decorval: no setting meets {args.target} (best {m}: {metric_of(best, m, idx):.4g} with "
              f"{best['settings']})", file=sys.stderr)
        return 1
    sets = " ".join(f"--set {k}={v}" for k, v in chosen["settings"].items())
    print(json_text({"settings": chosen["settings"], "set_args": sets,
                     **{k: chosen[k] for k in ("mean_rel_error", "p95_rel_error", "max_rel_error", "display_code_diff",
                                               "precompute_ms", "shade_ms_per_mpx", "frame_ms")},
                     "target": [{"metric": m, "limit": lim, "cases": len(idx) if idx else len(data["cases"]),
                                 "value": metric_of(chosen, m, idx)} for m, lim, idx in conditions]}))
    print(f"decorval: cheapest setting with {args.target}: {sets} (frame {chosen['frame_ms']:.0f} ms)", file=sys.stderr)
    return 0


def _conditions(suite, target) -> list:
    """``--target``'s conditions with their scopes as indices of the suite's cases (None: all of them)."""
    from ..config.only import case_indices
    cases = [{"material": c.material.name, "envmap": c.envmap.name, "theta_deg": c.theta_deg,
              "phi_deg": c.phi_deg} for c in suite.cases()]
    return [(m, lim, case_indices(cases, scope) if scope else None) for m, lim, scope in target]
