"""Runs a suite: the loop over its cases, the journals that keep every finished case, and resuming.

The cases themselves are computed by :mod:`validation.cases` (:class:`~validation.cases.angle.AngleCases`,
:func:`~validation.cases.image.run_image_case`), the summaries by :mod:`validation.analysis`; this
module only orders the work, writes each finished record at once (``cases.jsonl``,
``images.jsonl``) and rewrites ``results.json`` every few seconds and on any exit.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
import sys
import time
from pathlib import Path

from ..analysis.gt_check import gt_check_summary
from ..analysis.noise import gt_noise_check, images_noise
from ..analysis.summary import accuracy
from ..cases.angle import AngleCases
from ..cases.engine_data import engine_digest
from ..config import Suite
from ..gt.scene import clear_worlds, gt_settings
from ..io.errors import InputError
from ..io.files import (append_jsonl, file_digest, non_finite_paths, read_input, read_jsonl_lines, rewrite_jsonl,
                        source_digest, write_json)
from ..io.maps import MAP_STEMS
from ..records.provenance import versions
from ..records.results import SCHEMA_VERSION, record_error
from . import progress as _progress
from .kernels import KernelCounter

#: Seconds between rewrites of results.json during a run (every case goes to cases.jsonl at once).
RESULTS_WRITE_INTERVAL = 5.0


class NonFiniteResults(RuntimeError):
    """A finished run produced NaN or infinite numbers: a bug to find, never a result to report."""


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _angle_key(r: dict) -> tuple:
    return (r["material"], r["envmap"], float(r["theta_deg"]), float(r["phi_deg"]))


def _image_key(r: dict) -> tuple:
    return (r["decor"], r["envmap"], r["view"])


#: The files a run writes into OUT (besides the images folder and what the report adds).
OUT_FILES = ("run.lock", "run.json", "results.json", "cases.jsonl", "images.jsonl", "report.html", "compare.json",
             "compare.html", "error.log")


class _OutLock:
    """``OUT/run.lock`` holding this process's id while it writes into OUT: a second run into the same
    directory is refused with one line while the first is alive; a lock left by a process that is gone
    is taken over, with a warning."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / "run.lock"

    def __enter__(self):
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                pid = _lock_pid(self.path)
                if pid is not None and pid != os.getpid() and _alive(pid):
                    raise InputError(f"{self.path.parent}: another decorval run (pid {pid}) is writing here; "
                                     f"wait for it, or give this one another --out") from None
                _progress.resume_warning(f"{self.path}: left by a run that is gone (pid {pid}); taking it over")
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
            return self
        raise InputError(f"{self.path}: cannot take the run's lock")

    def __exit__(self, *exc):
        if _lock_pid(self.path) == os.getpid():
            self.path.unlink(missing_ok=True)
        return False


def _lock_pid(path: Path) -> int | None:
    try:
        return int(read_input(path, "run lock", 64).split()[0])
    except (OSError, ValueError, IndexError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class SuiteRunner:
    """One run of a suite into an output directory (layout: :mod:`validation.records.results` and its schema;
    the records of the cases are built by :mod:`validation.cases` as :mod:`validation.records` types)."""

    def __init__(self, suite: Suite, out_dir, progress=sys.stderr, gt_cache=None, resume: bool = True,
                 cluster=None):
        """``gt_cache``: a :class:`validation.gt.cache.GTCache` to reuse GT renders from, or None.
        ``resume``: take the finished cases of an interrupted run in ``out_dir`` (same signature).
        ``cluster``: a :class:`validation.run.cluster.Cluster` whose workers compute the angle and image cases,
        or None (in this process)."""
        self.suite = suite
        self.cluster = cluster
        self.resume = resume
        self.gt_cache = gt_cache
        self.out_dir = Path(out_dir)
        self.progress = progress
        self.results_path = self.out_dir / "results.json"
        self.journal_path = self.out_dir / "cases.jsonl"
        self.angle = AngleCases(suite, gt_cache)
        self.kernels = KernelCounter()
        self.data = {
            "schema_version": SCHEMA_VERSION,
            "suite": {"name": suite.name, "file": str(suite.path), "sha256": file_digest(suite.path), "spp": suite.spp,
                      "gt_pixels": suite.gt_pixels, "gt_seed": suite.gt_seed, "ladder": suite.ladder,
                      "cross_check": suite.cross_check, "physical": suite.physical,
                      **({"gate": suite.gate} if suite.gate is not None else {})},
            "versions": versions(),
            "settings": suite.settings.as_dict(),
            "gt_settings": gt_settings(suite.gt_pixels),
            "envmaps": self.angle.envmaps,
            "started": _now(),
            "finished": None,
            "cases": [],
        }

    def signature(self) -> str:
        """What determines a run's results: the suite file, the env maps' and decor maps' bytes, the settings
        (with ``--set``), the GT seed (with ``--gt-seed``), the code and the versions."""
        h = hashlib.sha256()
        h.update(Path(self.suite.path).read_bytes())
        for env in self.suite.envmaps:
            h.update(file_digest(env.file).encode())
            h.update(engine_digest(env.engine).encode())
        if self.suite.engine_lut is not None:
            h.update(file_digest(self.suite.engine_lut.file).encode())
        for d in (self.suite.images.decors if self.suite.images is not None else ()):
            if d.maps is not None:  # the files the maps are read from (io.maps), not whatever else lies there
                for f in sorted(Path(d.maps) / f"{stem}{ext}" for stem in MAP_STEMS for ext in (".png", ".exr")):
                    if f.is_file():
                        h.update(f.name.encode() + file_digest(f).encode())
        h.update(json.dumps([self.suite.settings.as_dict(), self.data["versions"], self.suite.gt_seed],
                            sort_keys=True).encode())
        h.update(source_digest("validation", "realtime_model").encode())
        return h.hexdigest()

    def _resumable(self, journal: Path, key_of, kind: str) -> dict:
        """Finished records of an interrupted run of the same signature (``run.json``), keyed by ``key_of``;
        a record that is not one of ``kind`` (its schema) is computed again."""
        meta = self.out_dir / "run.json"
        if not self.resume or not journal.exists() or not meta.exists():
            return {}
        try:
            doc = json.loads(read_input(meta, "run.json", 1 << 20))
            if not isinstance(doc, dict):
                raise ValueError("not an object")
            if doc.get("signature") != self._signature:
                return {}
        except (ValueError, RecursionError):
            _progress.resume_warning(f"{meta}: damaged; the finished cases in {journal.name} are computed again")
            return {}
        out, bad = {}, []
        for n, rec in read_jsonl_lines(journal):
            try:
                if record_error(rec, kind) is not None:
                    raise ValueError(n)
                out[key_of(rec)] = rec
            except (TypeError, KeyError, ValueError):
                bad.append(n)
        if bad:
            _progress.resume_warning(f"{journal}: line{'s' if len(bad) > 1 else ''} "
                              f"{', '.join(map(str, bad[:5]))}{' ...' if len(bad) > 5 else ''} not a finished "
                              f"record (cut short or damaged): those cases are computed again")
        return out

    def run(self) -> dict:
        """Run every case; ``results.json`` is complete on return and up to date on any exit.

        A rerun into the same directory with the same signature (:meth:`signature`) resumes: cases and
        image cases already in the journals are taken from there, not computed again.
        """
        self.out_dir.mkdir(parents=True, exist_ok=True)
        for name in OUT_FILES:  # a folder or a pipe where the run writes a file fails now, not mid-run
            p = self.out_dir / name
            if os.path.lexists(p) and not (p.is_file() and not p.is_symlink()):
                raise InputError(f"{p}: not a regular file; the run writes one there (remove it, or give another "
                                 f"--out)")
        if os.path.lexists(self.out_dir / "images") and not (self.out_dir / "images").is_dir():
            raise InputError(f"{self.out_dir / 'images'}: not a folder; the run writes image files into one there")
        with _OutLock(self.out_dir):
            return self._run()

    def _run(self) -> dict:
        for tmp in [*self.out_dir.glob(".tmp-*"), *self.out_dir.glob("images/.tmp-*")]:
            tmp.unlink(missing_ok=True)  # what a killed run's atomic writes left (io.files.atomic_write)
        self._signature = self.signature()
        clear_worlds()
        done = self._resumable(self.journal_path, _angle_key, "case")
        done_images = self._resumable(self.out_dir / "images.jsonl", _image_key, "image")
        if done or done_images:
            self.data["resumed"] = {"cases": len(done), "images": len(done_images)}
            _progress.resuming(self.progress, len(done), len(done_images))
        write_json(self.out_dir / "run.json", {"signature": self._signature})
        t_start = time.perf_counter()
        kernels = self.kernels
        try:
            with kernels:
                kernels.phase("cases")
                self.run_angle_cases(done, t_start)
                if self.suite.images is not None:
                    kernels.phase("images")
                    self.run_images(done_images, t_start)
                kernels.phase("finish")
                self.finish()
        finally:
            self.data["kernels"] = kernels.record()
            write_json(self.results_path, self.data)
        return self.data

    def run_angle_cases(self, done: dict, t_start: float) -> None:
        """Every angle case, each appended to the journal when done (or taken from it when resuming).

        The journal is first replaced, at once, by the records it resumes (none on a fresh run): a kill
        at any point leaves every finished case in it."""
        cases = self.suite.cases()
        rewrite_jsonl(self.journal_path, [done[c.key] for c in cases if c.key in done])
        if self.cluster is not None:
            return self._angle_cases_on_cluster(cases, done, t_start)
        self.angle.plan([c for c in cases if c.key not in done])
        last_write = time.perf_counter()
        ready = set()
        for i, case in enumerate(cases):
            if case.envmap.name not in ready:  # its precomputation says it is under way: a big map takes a while
                t_env = time.perf_counter()
                _progress.env_line(self.progress, case.envmap)
                self.angle.ensure_env(case.envmap)
                _progress.env_line(self.progress, case.envmap, time.perf_counter() - t_env)
                ready.add(case.envmap.name)
            record = done.get(case.key)
            if record is None:
                record = self.angle.record(case)
                append_jsonl(self.journal_path, record)
            self.data["cases"].append(record)
            self.kernels.drain()
            if time.perf_counter() - last_write > RESULTS_WRITE_INTERVAL:
                write_json(self.results_path, self.data)
                last_write = time.perf_counter()
            _progress.case_line(self.progress, i + 1, len(cases), record, time.perf_counter() - t_start)

    def _angle_cases_on_cluster(self, cases: list, done: dict, t_start: float) -> None:
        """:meth:`run_angle_cases` on the cluster's workers (:func:`validation.run.tasks.angle_records`): each
        record goes to the journal as it comes back; ``cases`` are in the suite's order at the end."""
        for env in {c.envmap.name: c.envmap for c in cases}.values():
            # the maps' resampling operators, built once here (and stored), not once per worker
            self.angle.harness.precomputed(env)
        self.data["cases"] = [done[c.key] for c in cases if c.key in done]
        by_key = self._on_cluster("angle", cases, done, self.journal_path, self.data["cases"], t_start,
                                  lambda: [self.angle.ensure_env(c.envmap) for c in cases])
        self.data["cases"] = [by_key[c.key] for c in cases]

    def _on_cluster(self, kind: str, cases: list, done: dict, journal: Path, shown: list, t_start: float,
                    meanwhile=None) -> dict:
        """The records of ``cases`` (angle cases, or ``(ImageCase, spec)`` pairs) by key: ``done`` ones as they
        are, the others computed by the workers (:mod:`.cluster`), each appended to ``journal`` and ``shown``
        (the list results.json holds meanwhile) as it comes back. ``meanwhile()`` runs here once the work is
        sent (the env maps' records: the workers need not wait for them)."""
        from .cluster import collect, submit
        keys = [c.key if kind == "angle" else c[0].key for c in cases]
        todo = [i for i, k in enumerate(keys) if k not in done]
        by_key = dict(done)
        futures = submit(self.cluster, kind, self.suite, todo, self.gt_cache, self._signature, self.out_dir)
        if meanwhile is not None:
            meanwhile()
        last_write = time.perf_counter()
        for index, record, cache, kernels in collect(self.cluster, futures):
            append_jsonl(journal, record)
            by_key[keys[index]] = record
            shown.append(record)
            if self.gt_cache is not None:
                c = self.gt_cache
                c.hits, c.misses, c.damaged = (a + b for a, b in zip((c.hits, c.misses, c.damaged), cache))
            if kernels is not None:
                self.kernels.merge(kernels)
            if kind == "image" or time.perf_counter() - last_write > RESULTS_WRITE_INTERVAL:
                write_json(self.results_path, self.data)
                last_write = time.perf_counter()
            line = _progress.case_line if kind == "angle" else _progress.image_line
            line(self.progress, len(shown), len(cases), record, time.perf_counter() - t_start)
        return by_key

    def image_cases(self) -> list:
        """The suite's image cases (decor x envmap x view), envmap-major, with each decor's spec."""
        from ..cases.image import suite_image_cases
        return suite_image_cases(self.suite)

    def run_images(self, done: dict, t_start: float) -> None:
        """Render and score every image case; each is saved (``images.jsonl``, results.json) when done."""
        from .tasks import image_record
        im = self.suite.images
        cases = self.image_cases()
        self.data["images"] = []
        journal = self.out_dir / "images.jsonl"
        done = {k: r for k, r in done.items() if all((self.out_dir / f).exists() for f in r["files"].values())}
        rewrite_jsonl(journal, [done[c.key] for c, _ in cases if c.key in done])  # as run_angle_cases does
        if self.cluster is not None:
            self.data["images"] = [done[c.key] for c, _ in cases if c.key in done]
            records = self._on_cluster("image", cases, done, journal, self.data["images"], t_start)
        else:
            records = {}
            for case, spec in cases:
                rec = done.get(case.key)
                if rec is None:
                    rec = image_record(self.angle, case, spec, self.out_dir)
                    append_jsonl(journal, rec)
                records[case.key] = rec
                self._image_done(rec, len(cases), t_start)
        self.data["images"] = [records[c.key] for c, _ in cases]
        self.data["images_noise"] = images_noise(self.data["images"], im.spp, im.noise_target)
        write_json(self.results_path, self.data)
        _progress.images_noise_warning(self.data["images_noise"])

    def _image_done(self, rec: dict, total: int, t_start: float) -> None:
        self.data["images"].append(rec)
        self.kernels.drain()
        im = self.suite.images
        self.data["images_noise"] = images_noise(self.data["images"], im.spp, im.noise_target)
        write_json(self.results_path, self.data)
        _progress.image_line(self.progress, len(self.data["images"]), total, rec, time.perf_counter() - t_start)

    def finish(self) -> None:
        """Stability checks, summaries, the GT noise check and study, the Pareto sweep, the techniques side by
        side; NaN is an error. Their kernels are counted under phases of their own (``stability``, ``gt_noise``,
        ``pareto``, ``techniques``), the rest (summaries, stage costs) under ``finish``."""
        from ..cases.study import gt_noise_study
        kernels = self.kernels
        if self.suite.stability:
            from ..cases.stability import run_checks
            kernels.phase("stability")
            self.data["stability"] = [dataclasses.asdict(c) for c in run_checks()]
            _progress.stability_warning(self.data["stability"])
        kernels.phase("finish")
        cases = self.data["cases"]
        self.data["summary"] = {**accuracy([c["error"]["rel"]["luminance"] for c in cases]),
                                **self.angle.cost(self.suite.cases()[-1])}
        self.data["stage_costs"] = self.angle.stage_costs()
        kernels.phase("gt_noise")
        self.data["gt_noise"] = {"check": gt_noise_check(cases, self.suite.spp),
                                 "study": gt_noise_study(self.suite, self.gt_cache)}
        kernels.phase("finish")
        self.data["gt_check"] = gt_check_summary(cases)
        if self.suite.pareto:
            from .sweep import pareto_on_run
            kernels.phase("pareto")
            self.data["pareto"] = pareto_on_run(self.suite, cases, self.progress, self.gt_cache)
        if self.suite.techniques and any(m.specular for m in self.suite.materials):
            from .sweep import techniques_on_run
            kernels.phase("techniques")
            self.data["techniques"] = techniques_on_run(self.suite, cases, self.progress, self.gt_cache)
        kernels.phase("finish")
        _progress.gt_noise_warning(self.data["gt_noise"]["check"])
        _progress.gt_check_warnings(self.data["gt_check"])
        self.data["finished"] = _now()
        bad = non_finite_paths(self.data)
        if bad:
            self.data["non_finite"] = bad[:100]
            raise NonFiniteResults(f"{self.results_path}: {len(bad)} NaN or infinite values in the results "
                                   f"(first: {bad[0]}); they are listed under non_finite")


def run_suite(suite: Suite, out_dir, progress=sys.stderr, gt_cache=None, resume: bool = True, cluster=None) -> dict:
    """Run every case of ``suite`` into ``out_dir`` (resuming an interrupted run there); return the results.
    ``cluster``: a :class:`validation.run.cluster.Cluster` to compute the angle and image cases on, or None."""
    return SuiteRunner(suite, out_dir, progress, gt_cache, resume, cluster).run()
