"""``decorval run SUITE.toml --out DIR``: run a suite into DIR/results.json, then DIR/report.html.

With ``--baseline B`` the run is then gated against B (``decorval compare B DIR``, :mod:`.compare`):
exit 1 on a regression. ``--gt-seed N`` gives the suite's GT renders independent random numbers.

Exit status 1 when a case is GT-suspect (:mod:`validation.analysis.gt_check`), after both files are
written and a warning has named the cases, unless ``--allow-suspect-gt``: a GT that disagrees with the
exact reference is a bug to find before the errors are read, as NaN is.
"""
from __future__ import annotations

import contextlib
import dataclasses
import time
import sys

from ..config.bounds import GT_VARIANTS, MAX_SEED, MAX_THREADS, MAX_WORKERS
from ..io.errors import InputError
from .common import add_gt_cache_args, add_only_arg, add_set_arg, bounded, cache_line, gt_cache, only_of


def add_parser(sub) -> None:
    r = sub.add_parser("run", help="run a suite and write results.json + report.html")
    r.add_argument("suite", help="suite TOML file")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--quiet", action="store_true", help="no per-case progress lines")
    r.add_argument("--csv", action="store_true", help="also write OUT/cases.csv, one row per case")
    r.add_argument("--fresh", action="store_true",
                   help="start over instead of resuming an interrupted run in --out (same suite, settings, code)")
    r.add_argument("--allow-suspect-gt", action="store_true",
                   help="exit 0 even when cases are GT-suspect (they are still flagged and reported)")
    r.add_argument("--gt-seed", type=bounded(0, MAX_SEED, integer=True), default=None, metavar="N",
                   help="GT seed of the suite (its gt_seed): another number gives independent GT renders")
    r.add_argument("--baseline", metavar="DIR",
                   help="then gate the run against this baseline (decorval compare): exit 1 on a regression")
    from .compare import add_gate_args
    add_gate_args(r)
    add_set_arg(r)
    add_only_arg(r)
    add_gt_cache_args(r)
    add_cluster_args(r)
    r.add_argument("--gt-variant", choices=GT_VARIANTS, default=None,
                   help="Mitsuba variant of the GT renders: llvm_ad_rgb (the CPU, default) or cuda_ad_rgb (an NVIDIA "
                        "GPU; the real-time model then runs on drjit's CUDA backend too)")
    r.set_defaults(func=main)


def add_cluster_args(r) -> None:
    g = r.add_argument_group("on a Dask cluster (default: serial, in this process)")
    g.add_argument("--workers", type=bounded(1, MAX_WORKERS, integer=True), default=None, metavar="N",
                   help="start a local Dask cluster of N worker processes (loopback only) and run the cases there")
    g.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run the cases on the workers of a running Dask scheduler (tcp:// or tls://)")
    g.add_argument("--threads", type=bounded(1, MAX_THREADS, integer=True), default=1, metavar="N",
                   help="drjit threads per worker (default 1)")
    for key, what in (("ca", "the CA certificate"), ("cert", "this client's certificate"), ("key", "its private key")):
        g.add_argument(f"--tls-{key}", metavar="PEM", default=None, help=f"TLS to --scheduler: {what}")


def cluster_of(args):
    """The :class:`validation.run.cluster.Cluster` of ``--workers``/``--scheduler``, or None (serial)."""
    tls = {k: getattr(args, f"tls_{k}") for k in ("ca", "cert", "key")}
    if any(tls.values()) and not all(tls.values()):
        raise InputError("--tls-ca, --tls-cert and --tls-key go together: name all three, or none")
    if any(tls.values()) and args.scheduler is None:
        raise InputError("--tls-ca/--tls-cert/--tls-key are for --scheduler (a local cluster listens on the loopback)")
    if args.scheduler is not None and not args.scheduler.strip():
        raise InputError("--scheduler is empty: name the scheduler's address, e.g. tls://10.0.0.5:8786")
    if args.scheduler is not None and args.scheduler.strip().lower().startswith("tls://") and not all(tls.values()):
        raise InputError(f"--scheduler {args.scheduler}: a tls:// scheduler needs --tls-ca, --tls-cert and --tls-key")
    if args.workers is None and args.scheduler is None:
        return None
    from ..run.cluster import Cluster
    return Cluster(args.workers, args.scheduler, args.threads, tls if all(tls.values()) else None)


def main(args) -> int:
    t0 = time.perf_counter()
    from ..config import load_suite
    from ..config.vary import apply_sets
    suite = only_of(apply_sets(load_suite(args.suite), args.set), args)  # before Mitsuba loads: bad input fails fast
    from .common import noise_notice
    for env in suite.envmaps:
        if env.noise_clamped:
            print(noise_notice(env.file, dict(zip(("count", "most_negative", "threshold"), env.noise_clamped))),
                  file=sys.stderr)
    if args.gt_seed is not None:
        suite = dataclasses.replace(suite, gt_seed=args.gt_seed)
    if args.baseline is not None:
        from .compare import results_path
        from ..records.results import read_results
        read_results(results_path(args.baseline))  # a bad baseline fails before the run, not after it
    from ..report import build_report
    from ..run.runner import run_suite
    from ..io.files import output_folder
    out = output_folder(args.out, "--out folder")
    cases = suite.cases()
    print(f"decorval: suite {suite.name!r}: {len(cases)} cases, GT {suite.spp} spp; writing {out}/", file=sys.stderr)
    cache = gt_cache(args)
    cluster = cluster_of(args)
    with cluster if cluster is not None else contextlib.nullcontext():
        if cluster is not None:
            print(f"decorval: cases on {cluster.describe()}", file=sys.stderr)
        data = run_suite(suite, out, progress=None if args.quiet else sys.stderr, gt_cache=cache,
                         resume=not args.fresh, cluster=cluster)
    cache_line(cache)
    status = 0
    if args.baseline is not None:  # before the report, which links the diff
        from .compare import gate
        status = gate(args.baseline, out, args.alpha, args.tolerance, None, args.json, args.junit, rebuild_report=False)
    rep = build_report(data, out / "report.html", results_dir=out)
    if args.csv:
        from ..io.files import atomic_write
        from ..report.tables import cases_csv
        atomic_write(out / "cases.csv", cases_csv(data).encode())
    print(f"decorval: wrote {out / 'results.json'}{', ' + str(out / 'cases.csv') if args.csv else ''} and {rep}",
          file=sys.stderr)
    suspect = data["gt_check"]["suspect"]
    if suspect and not args.allow_suspect_gt:
        print(f"decorval: error: {len(suspect)} GT-suspect cases (named above; gt_suspect in results.json); "
              f"--allow-suspect-gt to accept them", file=sys.stderr)
        status = 1
    from ..analysis.summary import summary_line
    print(summary_line(data, time.perf_counter() - t0, status), file=sys.stderr)
    return status
