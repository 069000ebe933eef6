"""``decorval run SUITE.toml --out DIR``: run a suite into DIR/results.json, then DIR/report.html.

Exit status 1 when a case is GT-suspect (:mod:`validation.analysis.gt_check`), after both files are
written and a warning has named the cases, unless ``--allow-suspect-gt``: a GT that disagrees with the
exact reference is a bug to find before the errors are read, as NaN is.
"""
from __future__ import annotations

import sys
from pathlib import Path

from .common import add_gt_cache_args, add_set_arg, cache_line, gt_cache


def add_parser(sub) -> None:
    r = sub.add_parser("run", help="run a suite and write results.json + report.html")
    r.add_argument("suite", help="suite TOML file")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--quiet", action="store_true", help="no per-case progress lines")
    r.add_argument("--fresh", action="store_true",
                   help="start over instead of resuming an interrupted run in --out (same suite, settings, code)")
    r.add_argument("--allow-suspect-gt", action="store_true",
                   help="exit 0 even when cases are GT-suspect (they are still flagged and reported)")
    add_set_arg(r)
    add_gt_cache_args(r)
    r.set_defaults(func=main)


def main(args) -> int:
    from ..config import load_suite
    from ..config.vary import apply_sets
    suite = apply_sets(load_suite(args.suite), args.set)  # before Mitsuba loads: bad input fails fast
    from ..report import build_report
    from ..run.runner import run_suite
    out = Path(args.out)
    cases = suite.cases()
    print(f"decorval: suite {suite.name!r}: {len(cases)} cases, GT {suite.spp} spp; writing {out}/", file=sys.stderr)
    cache = gt_cache(args)
    data = run_suite(suite, out, progress=None if args.quiet else sys.stderr, gt_cache=cache, resume=not args.fresh)
    cache_line(cache)
    rep = build_report(data, out / "report.html", results_dir=out)
    print(f"decorval: wrote {out / 'results.json'} and {rep}", file=sys.stderr)
    suspect = data["gt_check"]["suspect"]
    if suspect and not args.allow_suspect_gt:
        print(f"decorval: error: {len(suspect)} GT-suspect cases (named above; gt_suspect in results.json); "
              f"--allow-suspect-gt to accept them", file=sys.stderr)
        return 1
    return 0
