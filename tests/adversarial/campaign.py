"""The adversarial campaign: hostile inputs and faults against the ``decorval`` command, counted by outcome.

Run it::

    python tests/adversarial/campaign.py [--jobs 2] [--only CLASS] [--json OUT.json]

Each probe (:class:`Probe`, defined in the ``probes_*.py`` modules beside this file) lays out a
private folder (its suite, maps, files), runs ``python -m validation.cli ARGV`` there with ``HOME``
and the GT cache inside that folder, and is classified:

``exit2``      one line ``decorval: error: ...`` on stderr and exit status 2 (bad input, told clearly);
``ok``         a legal input ran and its ``check`` (finite, consistent results) held;
``interrupt``  a fault probe's signal ended the run with 130/143 and one line, nothing lost;
``traceback``  a Python traceback reached the user;
``internal``   exit 70, "internal error" (a bug, reported without a traceback);
``crash``      killed by a signal it did not expect (SIGSEGV, SIGABRT, ...);
``hang``       still running at its time limit;
``lost``       finished cases that a fault lost (a fault probe's check);
``outside``    a file written outside ``--out``, the GT cache and the probe's home;
``wrong``      anything else: exit 0 where bad input was expected, a failed check, a message that is
               not one line.

The counts of the last five classes are the campaign's findings; each should be 0.
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ENVMAPS = ROOT / "scenes" / "envmaps"
#: Where a probe may write: its --out ("out"), its GT cache ("cache") and home ("home").
ALLOWED = ("out", "cache", "home")
FINDINGS = ("traceback", "internal", "crash", "hang", "lost", "outside", "wrong")
CLASSES = ("bounds", "files", "late", "silent", "faults", "scale")
#: The ids of the probes collected: their folders lie side by side, so a probe's check of its parent skips them.
ALL_IDS: set = set()


@dataclasses.dataclass
class Probe:
    """One hostile input or fault.

    ``files``: relative path -> text, bytes, or a callable ``f(path)`` that writes it (parents are made).
    ``argv``: the decorval arguments; ``{dir}`` in them is replaced by the probe's folder.
    ``expect``: ``"exit2"`` (bad input), ``"ok"`` (legal: exit 0 or 1 and ``check`` passes), or a set of
    allowed exit statuses. ``check(folder, proc)`` returns None when the outcome is right, else what is
    wrong. ``run``, when given, replaces the single command (fault probes): ``run(folder, env) -> (outcome, detail)``.
    """

    id: str
    cls: str
    argv: list = dataclasses.field(default_factory=list)
    files: dict = dataclasses.field(default_factory=dict)
    env: dict = dataclasses.field(default_factory=dict)
    expect: object = "exit2"
    timeout: float = 120.0
    check: object = None
    run: object = None
    stdin: bytes | None = None


OPERATOR_CACHE = "DECORVAL_OPERATOR_CACHE"


def probe_env(folder: Path, extra: dict | None = None) -> dict:
    # the resampling operators are functions of the settings alone: the session's (conftest) are shared
    env = {k: v for k, v in os.environ.items() if not k.startswith("DECORVAL_") or k == OPERATOR_CACHE}
    env.update(HOME=str(folder / "home"), DECORVAL_GT_CACHE=str(folder / "cache"),
               PYTHONPATH=str(ROOT) + os.pathsep + env.get("PYTHONPATH", ""))
    env.update({k: v.replace("{dir}", str(folder)) for k, v in (extra or {}).items()})
    return env


def command(argv, folder: Path) -> list:
    return [sys.executable, "-m", "validation.cli", *[a.replace("{dir}", str(folder)) for a in argv]]


def lay_out(probe: Probe, folder: Path) -> None:
    (folder / "home").mkdir(parents=True, exist_ok=True)
    for rel, content in probe.files.items():
        p = folder / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content(p)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content.replace("{dir}", str(folder)).replace("{envmaps}", str(ENVMAPS)))


def snapshot(folder: Path) -> dict:
    """``{relative path: (size, mtime_ns)}`` of everything in ``folder`` outside :data:`ALLOWED`."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        rel = Path(dirpath).relative_to(folder)
        if rel == Path("."):
            dirnames[:] = [d for d in dirnames if d not in ALLOWED]
        for name in filenames + [d for d in dirnames if (Path(dirpath) / d).is_symlink()]:
            p = Path(dirpath) / name
            try:
                st = p.lstat()
                out[str(p.relative_to(folder))] = (st.st_size, st.st_mtime_ns)
            except OSError:
                pass
    return out


def classify(probe: Probe, folder: Path, rc, stderr: str, proc) -> tuple:
    """The outcome of one command and what was seen."""
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    if rc is None:
        return "hang", f"no exit in {probe.timeout:.0f} s"
    if "Traceback (most recent call last)" in stderr:
        return "traceback", _last(lines)
    if rc == 70:
        return "internal", _last(lines)
    if rc < 0 or rc in (134, 136, 139):
        return "crash", f"signal {-rc if rc < 0 else rc - 128}: {_last(lines)}"
    errors = [ln for ln in lines if ln.startswith("decorval: error:")]
    if probe.expect == "exit2":
        if rc == 2 and len(errors) == 1:
            return "exit2", errors[0]
        return "wrong", f"expected one error line and exit 2, got exit {rc}: {_last(lines)}"
    allowed = {0, 1} if probe.expect == "ok" else set(probe.expect)
    if rc not in allowed:
        return "wrong", f"exit {rc} (allowed {sorted(allowed)}): {_last(lines)}"
    problem = probe.check(folder, proc) if probe.check else None
    if problem:
        return "wrong", problem
    return ("exit2" if rc == 2 else "ok"), _last(lines)


def _last(lines) -> str:
    return lines[-1][:300] if lines else ""


def run_probe(probe: Probe, base: Path) -> dict:
    folder = base / probe.id
    folder.mkdir(parents=True)
    lay_out(probe, folder)
    before = snapshot(folder)
    env = probe_env(folder, probe.env)
    t0 = time.monotonic()
    if probe.run is not None:
        outcome, detail = probe.run(folder, env)
    else:
        outcome, detail = _one(probe, folder, env)
    after = snapshot(folder)
    changed = sorted(k for k, v in after.items() if before.get(k) != v)
    if changed and outcome not in ("hang", "crash", "traceback"):
        outcome, detail = "outside", f"wrote {', '.join(changed[:3])}"
    return dict(id=probe.id, cls=probe.cls, outcome=outcome, detail=detail, seconds=round(time.monotonic() - t0, 1))


def _one(probe: Probe, folder: Path, env: dict) -> tuple:
    p = subprocess.Popen(command(probe.argv, folder), cwd=folder, env=env, stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        out, err = p.communicate(probe.stdin, timeout=probe.timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        rc = None
    proc = subprocess.CompletedProcess(p.args, rc, out.decode(errors="replace"), err.decode(errors="replace"))
    return classify(probe, folder, rc, proc.stderr, proc)


def all_probes(only=None, modules=None) -> list:
    sys.path.insert(0, str(HERE))
    probes = []
    for mod in sorted(HERE.glob("probes_*.py")):
        if modules and mod.stem not in modules and mod.stem.removeprefix("probes_") not in modules:
            continue
        probes += importlib.import_module(mod.stem).PROBES
    ids = [p.id for p in probes]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise SystemExit(f"duplicate probe ids: {sorted(dup)}")
    for m in {sys.modules[__name__], sys.modules.get("campaign")} - {None}:  # (run as a script, it is __main__)
        m.ALL_IDS.update(ids)
    return [p for p in probes if only is None or p.cls in only or p.id in only]


def campaign(probes, jobs: int = 2, keep: Path | None = None, progress=sys.stderr) -> list:
    base = Path(tempfile.mkdtemp(prefix="decorval-adv-", dir=keep))
    with ThreadPoolExecutor(jobs) as pool:
        results = []
        for r in pool.map(lambda p: run_probe(p, base), probes):
            results.append(r)
            if progress:
                print(f"{r['outcome']:9s} {r['seconds']:6.1f}s {r['id']}: {r['detail'][:160]}", file=progress)
    return results


def counts(results) -> dict:
    out = {c: 0 for c in ("exit2", "ok", "interrupt", *FINDINGS)}
    for r in results:
        out[r["outcome"]] += 1
    return out


def table(results) -> str:
    rows = ["| class | probes | " + " | ".join(("exit2", "ok", "interrupt", *FINDINGS)) + " |",
            "|---|---|" + "---|" * (3 + len(FINDINGS))]
    for cls in (*CLASSES, None):
        rs = [r for r in results if cls is None or r["cls"] == cls]
        c = counts(rs)
        rows.append(f"| {cls or 'all'} | {len(rs)} | " + " | ".join(str(c[k]) for k in c) + " |")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", help="probe classes or ids")
    ap.add_argument("--module", nargs="*", help="only these probe modules (probes_NAME.py or NAME)")
    ap.add_argument("--json", help="write the outcomes here")
    ap.add_argument("--keep", help="lay the probes out under this folder (kept)")
    a = ap.parse_args(argv)
    results = campaign(all_probes(a.only, a.module), a.jobs, Path(a.keep) if a.keep else None)
    print(table(results))
    bad = [r for r in results if r["outcome"] in FINDINGS]
    for r in bad:
        print(f"FINDING {r['outcome']}: {r['id']}: {r['detail']}")
    if a.json:
        Path(a.json).write_text(json.dumps(dict(counts=counts(results), results=results), indent=1))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
