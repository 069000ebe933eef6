"""``decorval report RESULTS.json [--out HTML]``: rebuild the report from a results file alone."""
from __future__ import annotations

import sys
from pathlib import Path


def add_parser(sub) -> None:
    rp = sub.add_parser("report", help="rebuild report.html from results.json")
    rp.add_argument("results")
    rp.add_argument("--out", help="output HTML (default: beside the results)")
    rp.set_defaults(func=main)


def main(args) -> int:
    from ..records.results import read_results
    from ..report import build_report
    from ..io.errors import InputError
    from ..io.files import output_folder
    data = read_results(args.results)
    out = Path(args.out) if args.out else Path(args.results).with_name("report.html")
    if out.is_dir():
        raise InputError(f"{out}: a folder; --out names the HTML file to write")
    output_folder(out.parent, "report's folder")
    build_report(data, out, results_dir=Path(args.results).parent)  # the image PNGs' paths are relative to it
    print(f"decorval: wrote {out}", file=sys.stderr)
    return 0
