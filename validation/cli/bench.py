"""``decorval bench``: the precompute stages and the forward pass timed, beside the seed's Table 1."""
from __future__ import annotations

import sys

from ..io.errors import InputError, shown
from .common import add_set_arg, bounded


def add_parser(sub) -> None:
    b = sub.add_parser("bench", help="time the precompute stages and the forward pass (the seed's Table 1)")
    b.add_argument("--sizes", default="1024x512,2048x1024,4096x2048", help="env map sizes WxH, comma-separated")
    b.add_argument("--backend", default="llvm", choices=("llvm", "cuda"))
    b.add_argument("--samples", default="8,32,128", help="filtered samples of the forward pass, comma-separated")
    b.add_argument("--repeats", type=bounded(1, 1000, integer=True), default=7,
                   help="timed calls per stage after the warm-up")
    add_set_arg(b)
    b.add_argument("--out", required=True)
    b.add_argument("--quiet", action="store_true")
    b.set_defaults(func=main)


def main(args) -> int:
    from ..bench.measure import parse_sizes, run_bench
    from ..io.files import write_json
    from ..report.bench import build_bench_report
    sizes = parse_sizes(args.sizes)
    samples = []
    for x in args.samples.split(","):
        try:
            samples.append(int(x))
        except ValueError:
            samples.append(0)
        if not 1 <= samples[-1] <= 65536:
            raise InputError(f"--samples {shown(args.samples)}: expected integers in [1, 65536], e.g. 8,32,128")
    from realtime_model import _dr
    from realtime_model.settings import RealtimeSettings

    from ..config.vary import settings_with_sets
    settings = settings_with_sets(RealtimeSettings(), args.set)
    if args.backend != _dr.BACKEND:  # the array types are fixed at import: run the bench in a fresh process
        if not _dr.backend_available(args.backend):
            raise InputError(f"--backend {args.backend}: drjit finds no {args.backend.upper()} device or driver on "
                             f"this machine; the {args.backend} row stays 'not measured'")
        import os
        import subprocess
        cmd = [sys.executable, "-m", "validation.cli", "bench", "--sizes", args.sizes, "--backend", args.backend,
               "--samples", args.samples, "--repeats", str(args.repeats), "--out", args.out,
               *[f"--set={s}" for s in args.set]]
        return subprocess.call(cmd + (["--quiet"] if args.quiet else []),
                               env=dict(os.environ, DECORVAL_BACKEND=args.backend))
    from ..io.files import output_folder
    out = output_folder(args.out, "--out folder")
    data = run_bench(sizes, args.backend, args.repeats, samples, settings,
                     progress=None if args.quiet else sys.stderr)
    write_json(out / "bench.json", data)
    rep = build_bench_report(data, out / "bench.html")
    print(f"decorval: wrote {out / 'bench.json'} and {rep}", file=sys.stderr)
    return 0
