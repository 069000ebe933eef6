"""``decorval baseline accept RUN_DIR``: keep a finished run as its suite's baseline for ``decorval compare``.

Copies what the gate reads, and nothing else: the results (as ``results.json.gz``, compact JSON) and each
image case's GT, GT standard error and real-time EXRs, into ``reports/baselines/<suite>/`` (``--root``
for another folder), and
writes ``baseline.json`` beside them (where it came from and when it was accepted). An existing
baseline of the suite is replaced as a whole. Accepting is a reviewed step: commit the folder with a
message that says why the new numbers are right.
"""
from __future__ import annotations

import gzip
import re
import shutil
import sys
from datetime import datetime, timezone
from pathlib import Path

from ..io.errors import InputError, shown

#: The image files the gate reads (``files`` keys of an image record).
IMAGE_FILES = ("gt", "rt", "gt_stderr")


def add_parser(sub) -> None:
    b = sub.add_parser("baseline", help="keep a run as its suite's baseline")
    bs = b.add_subparsers(dest="action", required=True)
    a = bs.add_parser("accept", help="copy a finished run's results and image arrays to reports/baselines/SUITE")
    a.add_argument("run", help="run directory (with results.json)")
    a.add_argument("--root", default="reports/baselines", help="baselines folder (default: reports/baselines)")
    a.set_defaults(func=main)


def accept(run_dir, root="reports/baselines") -> Path:
    """Copy the baseline of a run (module docstring); returns its folder."""
    from ..records.results import read_results
    run_dir = Path(run_dir)
    src = run_dir / "results.json"
    data = read_results(src)
    if data.get("finished") is None:
        raise InputError(f"{src}: the run is not finished (finished is null): only a finished run can be a baseline")
    suite = data["suite"]["name"]
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", suite):
        raise InputError(f"{src}: suite name {suite!r} cannot name a baseline folder (allowed: letters, digits, "
                         f"'_', '.', '-', not first)")
    from ..io.files import inside
    for im in data.get("images", []):
        for k in IMAGE_FILES:
            rel = im["files"].get(k, "")
            if inside(run_dir, rel) is None:
                raise InputError(f"{src}: image file {shown(rel)} is not a file inside the run's directory")
    missing = [str(run_dir / im["files"][k]) for im in data.get("images", []) for k in IMAGE_FILES
               if not (run_dir / im["files"][k]).is_file()]
    if missing:
        raise InputError(f"{missing[0]}: missing ({len(missing)} image files of {src} are): the gate needs them")
    dest = Path(root) / suite
    try:
        return _copy(run_dir, data, dest, suite)
    except OSError as exc:
        raise InputError(f"{dest}: cannot write the baseline there ({exc.strerror or exc})") from None


def _copy(run_dir: Path, data: dict, dest: Path, suite: str) -> Path:
    from ..io.files import atomic_write, json_text, write_json
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    (tmp / "images").mkdir(parents=True)
    # compact and gzipped: a nightly suite's results are ~20 MB as written, a tenth of it so
    atomic_write(tmp / "results.json.gz", gzip.compress(json_text(data, separators=(",", ":")).encode(), mtime=0))
    for im in data.get("images", []):
        for k in IMAGE_FILES:
            target = tmp / im["files"][k]
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(run_dir / im["files"][k], target)
    write_json(tmp / "baseline.json", {"suite": suite, "source": str(run_dir), "finished": data["finished"],
                                       "accepted": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                                       "schema_version": data["schema_version"]})
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
    return dest


def main(args) -> int:
    dest = accept(args.run, args.root)
    size = sum(p.stat().st_size for p in dest.rglob("*") if p.is_file())
    print(f"decorval: baseline of {dest.name!r} in {dest}/ ({size / 1e6:.1f} MB): commit it with the reason",
          file=sys.stderr)
    return 0
