"""``decorval compare BASELINE CURRENT``: the regression gate (:mod:`validation.analysis.gate`).

BASELINE and CURRENT are run directories (or their ``results.json``); a baseline directory made by
``decorval baseline accept`` holds the same files. Prints a line per failing case (the first 20) and a summary,
writes the diff beside CURRENT's results as ``compare.json`` and as HTML (``compare.html``, or
``--html``), and with ``--json`` / ``--junit`` as JSON and JUnit XML elsewhere. CURRENT's report is
written again to link the diff.

Exit status 0: no regression (improvements and GT changes are reported, not failed); 1: a case
regressed, is missing or moved where it cannot be tested; 2: bad input (a missing, damaged or foreign
results file, duplicate cases, an output that is an input or cannot be written), one line.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from ..analysis.gate import ALPHA, TOLERANCE_PP
from ..config.bounds import MAX_TOLERANCE_PP
from ..io.errors import InputError
from .common import bounded

#: How many failing cases the command names on stderr (the diff names all).
SHOWN = 20


def printable(text: str) -> str:
    """``text`` with control characters (a newline in a name, say) escaped: one line stays one line."""
    return "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in str(text))


def add_parser(sub) -> None:
    c = sub.add_parser("compare", help="gate a run against a baseline: exit 1 on a regression")
    add_gate_args(c)
    c.add_argument("baseline", help="baseline: a run directory, a baseline directory or a results.json")
    c.add_argument("current", help="the run to gate: a run directory or its results.json")
    c.add_argument("--html", metavar="FILE", help="the diff report (default: compare.html beside CURRENT's results)")
    c.set_defaults(func=main)


def add_gate_args(sp) -> None:
    """The options ``compare`` shares with ``run --baseline``."""
    sp.add_argument("--alpha", type=bounded(0.0, 1.0, lo_open=True, hi_open=True), default=None,
                    help=f"false-alarm rate of the whole suite (default: the suite's [gate] alpha, or {ALPHA:g})")
    sp.add_argument("--tolerance", type=bounded(0.0, MAX_TOLERANCE_PP), default=None, metavar="PP",
                    help="practical tolerance in percentage points of |relative error| (default: the suite's "
                         f"[gate] tolerance_pp, or {TOLERANCE_PP:g})")
    sp.add_argument("--json", metavar="FILE", help="also write the diff as JSON")
    sp.add_argument("--junit", metavar="FILE", help="also write the diff as JUnit XML")


def results_path(arg) -> Path:
    """The results of a run or baseline directory (``results.json``, or ``results.json.gz`` as a baseline
    keeps them), or the file itself."""
    p = Path(arg)
    if p.is_dir():
        return p / "results.json" if (p / "results.json").exists() or not (p / "results.json.gz").exists() \
            else p / "results.json.gz"
    return p


def _read_pair(bp: Path, cp: Path):
    """Both results, checked: one suite, a finished run, unique cases."""
    from ..analysis.gate import duplicates
    from ..records.results import read_results
    base, cur = read_results(bp), read_results(cp)
    if base["suite"]["name"] != cur["suite"]["name"]:
        raise InputError(f"{bp}: a baseline of suite {base['suite']['name']!r}, not of {cur['suite']['name']!r} "
                         f"(the run {cp}): compare runs of one suite")
    if cur.get("finished") is None:
        raise InputError(f"{cp}: the run is not finished (finished is null): resume it before gating it")
    for p, data in ((bp, base), (cp, cur)):
        dup = duplicates(data)
        if dup:
            raise InputError(f"{p}: {printable(dup[0])} appears more than once ({len(dup)} such): cases must be unique")
    return base, cur


def _check_options(alpha, tolerance, outputs, inputs) -> None:
    if alpha is not None and not 0 < alpha < 1:
        raise InputError(f"--alpha {alpha}: allowed is 0 < alpha < 1")
    if tolerance is not None and not (math.isfinite(tolerance) and 0 <= tolerance <= MAX_TOLERANCE_PP):
        raise InputError(f"--tolerance {tolerance}: allowed is a finite number of percentage points in "
                         f"[0, {MAX_TOLERANCE_PP:g}]")
    inputs = {p.resolve() for p in inputs}
    for o in outputs:
        if o.resolve() in inputs:
            raise InputError(f"{o}: an output of the comparison may not be one of its inputs")


def _write(record: dict, cur: dict, cp: Path, html_path: Path, json_out, junit, rebuild_report: bool) -> None:
    """The diff page, compare.json beside the run's results, the optional JSON and JUnit files, the run's report."""
    from ..io.files import atomic_write, write_json
    from ..report.compare import build_compare_report
    from ..report.junit import junit_xml
    target = html_path
    try:
        build_compare_report(record, html_path)
        if json_out:
            target = Path(json_out)
            write_json(target, record)
        if junit:
            target = Path(junit)
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(target, junit_xml(record))
        target = cp.parent / "compare.json"
        write_json(target, record)  # beside the run's results: its report links the diff
        if rebuild_report and (cp.parent / "report.html").exists():
            from ..report import build_report
            target = cp.parent / "report.html"
            build_report(cur, target, results_dir=cp.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot write it ({exc.strerror or exc})") from None


def _summary(record: dict, bp: Path, html_path: Path, out) -> None:
    from ..analysis.gate import FAILING
    failing = [r for r in record["rows"] if r["verdict"] in FAILING]
    for r in failing[:SHOWN]:
        print(f"decorval: {r['verdict']}: {printable(r['label'])}" + (f" ({r['reason']})" if r.get("reason") else ""),
              file=out)
    if len(failing) > SHOWN:
        print(f"decorval: ... and {len(failing) - SHOWN} more (all in the diff)", file=out)
    for note in record["notes"]:
        print(printable(f"decorval: note: {note['what']} {note['key']}: {note['baseline']!r} -> {note['current']!r}"),
              file=out)
    n, z, rules = record["counts"], record["max_abs_z"], record["rules"]
    print(f"decorval: gate against {bp}: {record['tests']} tests at alpha {rules['alpha']:g}, tolerance "
          f"{rules['tolerance_pp']:g} pp: {n['regressed']} regressed, {n['missing']} missing, {n['untested']} "
          f"untested, {n['improved']} improved, {n['changed']} changed within tolerance, {n['gt_changed']} GT "
          f"changed, {n['unchanged']} unchanged, {n['added']} added; largest |z| {'n/a' if z is None else f'{z:.2f}'}; "
          f"diff: {html_path}", file=out)


def gate(baseline, current, alpha=None, tolerance=None, html=None, json_out=None, junit=None,
         rebuild_report: bool = True, out=None) -> int:
    """Compare, write the outputs, print the summary (to ``out``, default stderr); the exit status (module
    docstring)."""
    from ..analysis.gate import compare_runs, rules_from
    from ..records.compare import COMPARE_VERSION
    from ..report.compare import image_loader
    bp, cp = results_path(baseline), results_path(current)
    html_path = Path(html) if html else cp.parent / "compare.html"
    outputs = [html_path, cp.parent / "compare.json"] + [Path(x) for x in (json_out, junit) if x]
    _check_options(alpha, tolerance, outputs, [bp, cp])
    base, cur = _read_pair(bp, cp)
    rules = rules_from(cur["suite"].get("gate"), alpha, tolerance)
    record = compare_runs(base, cur, rules, image_loader(bp.parent), image_loader(cp.parent))
    side = lambda p, d: {"path": str(p), "suite": d["suite"]["name"], "finished": d.get("finished"),  # noqa: E731
                         "schema_version": d["schema_version"]}
    record = {"kind": "compare", "compare_version": COMPARE_VERSION, "baseline": side(bp, base),
              "current": side(cp, cur), **record}
    _write(record, cur, cp, html_path, json_out, junit, rebuild_report)
    _summary(record, bp, html_path, sys.stderr if out is None else out)
    return 0 if record["passed"] else 1


def main(args) -> int:
    return gate(args.baseline, args.current, args.alpha, args.tolerance, args.html, args.json, args.junit)
