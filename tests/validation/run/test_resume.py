"""A killed run resumes without recomputing finished cases and ends as an uninterrupted run; reruns are
bit-identical (timings aside); a non-finite number in the results is an error."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from validation.io.files import non_finite_paths

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests" / "adversarial"))
from faults import values as _values  # noqa: E402  (every value but measured times and dates)


def _cmd(suite, out, *extra):
    return [sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet",
            "--no-gt-cache", *extra]


@pytest.fixture(scope="module")
def suite(tmp_path_factory, suite_toml):
    from conftest import OAK, STEEL
    p = tmp_path_factory.mktemp("resume") / "s.toml"
    p.write_text(suite_toml(name="resume", spp=32, materials=(OAK, STEEL), theta=(0, 20, 40, 60, 75, 85),
                            phi=(0, 90, 180, 270), top="ladder = false\nphysical = false"))
    return p


@pytest.fixture(scope="module")
def whole(suite, tmp_path_factory):
    """The suite's uninterrupted run, once for the module: what every interrupted run must end as."""
    out = tmp_path_factory.mktemp("whole")
    subprocess.run(_cmd(suite, out), check=True, cwd=ROOT, capture_output=True)
    return json.loads((out / "results.json").read_text())


def test_killed_run_resumes_and_ends_as_an_uninterrupted_run(suite, whole, tmp_path):
    out = tmp_path / "killed"
    p = subprocess.Popen(_cmd(suite, out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    journal = out / "cases.jsonl"
    t0 = time.time()
    while time.time() - t0 < 120:  # kill it once a few cases are done
        if journal.exists() and len(journal.read_text().splitlines()) >= 8:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    n_done = len([ln for ln in journal.read_text().splitlines() if ln.strip()])
    assert 8 <= n_done < 48
    r = subprocess.run(_cmd(suite, out), check=True, cwd=ROOT, capture_output=True, text=True)
    b = json.loads((out / "results.json").read_text())
    assert b["resumed"]["cases"] >= n_done - 1  # the line being written at the kill may be lost
    assert _values(b["cases"]) == _values(whole["cases"])
    assert len(b["cases"]) == 48 and b["finished"] is not None
    # --fresh starts over, and a rerun is bit-identical (timings aside)
    r = subprocess.run(_cmd(suite, out, "--fresh"), check=True, cwd=ROOT, capture_output=True, text=True)
    assert "resuming" not in r.stderr
    again = json.loads((out / "results.json").read_text())
    assert "resumed" not in again
    assert _values(again["cases"]) == _values(whole["cases"])
    assert _values(again["gt_noise"]) == _values(whole["gt_noise"])


def test_non_finite_values_are_found():
    data = {"cases": [{"error": {"z": 1.0, "rel": [0.1, float("nan")]}}, {"gt": {"rgb": [float("inf")]}}],
            "ok": None}
    assert non_finite_paths(data) == ["cases[0].error.rel[1]", "cases[1].gt.rgb[0]"]
    assert non_finite_paths({"a": [1.0, 2, None, "x"]}) == []


def test_a_run_that_produces_nan_fails(suite, tmp_path, monkeypatch, capsys):
    from validation.cli import main
    from validation.cases.angle import AngleCases
    real = AngleCases.record

    def poisoned(self, case):
        rec = real(self, case)
        rec["rt"]["rgb"][0] = float("nan")
        return rec
    monkeypatch.setattr(AngleCases, "record", poisoned)
    out = tmp_path / "nan"
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 1
    err = capsys.readouterr().err
    assert "NaN or infinite values in the results (first: cases[0].rt.rgb[0])" in err
    assert json.loads((out / "results.json").read_text())["non_finite"][0] == "cases[0].rt.rgb[0]"


def _partial(suite, out, n=8):
    """A run of ``suite`` into ``out`` killed (SIGKILL) once ``n`` cases are in its journal; their count."""
    p = subprocess.Popen(_cmd(suite, out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    journal = out / "cases.jsonl"
    t0 = time.time()
    while time.time() - t0 < 120:
        if journal.exists() and len(journal.read_text().splitlines()) >= n:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    return len([ln for ln in journal.read_text().splitlines() if ln.strip()])


def test_an_interrupt_while_resuming_loses_no_finished_case(suite, tmp_path, monkeypatch):
    """Ctrl-C right as a resumed run starts (before it has computed anything) leaves every finished case in
    the journal: it is rewritten at once, never emptied and filled again."""
    from validation.cases.angle import AngleCases
    from validation.cli import main
    out = tmp_path / "r"
    n_done = _partial(suite, out)
    kept = (out / "cases.jsonl").read_text().splitlines()

    def interrupted(self, env):
        raise KeyboardInterrupt
    monkeypatch.setattr(AngleCases, "ensure_env", interrupted)
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 130
    lines = (out / "cases.jsonl").read_text().splitlines()
    assert len(lines) >= n_done - 1 and set(lines) <= set(kept)


def test_damaged_journal_lines_are_named_and_their_cases_computed_again(suite, whole, tmp_path):
    out = tmp_path / "d"
    _partial(suite, out)
    journal = out / "cases.jsonl"
    lines = journal.read_text().splitlines()
    lines[2] = lines[2][: len(lines[2]) // 2]  # cut short
    lines[4] = '{"material": "oak"}'  # parses, but is no record
    journal.write_text("\n".join(lines) + "\n")
    r = subprocess.run(_cmd(suite, out), check=True, cwd=ROOT, capture_output=True, text=True)
    assert "cases.jsonl: lines 3, 5 not a finished record" in r.stderr
    b = json.loads((out / "results.json").read_text())
    assert _values(b["cases"]) == _values(whole["cases"])


def test_sigterm_writes_the_results_and_exits_143_with_one_line(suite, tmp_path):
    out = tmp_path / "t"
    p = subprocess.Popen(_cmd(suite, out), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    journal = out / "cases.jsonl"
    t0 = time.time()
    while time.time() - t0 < 120:
        if journal.exists() and len(journal.read_text().splitlines()) >= 8:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    err = p.communicate(timeout=120)[1]
    assert p.returncode == 143, err
    assert err.strip().splitlines()[-1].startswith("decorval: terminated (SIGTERM)") and "Traceback" not in err
    data = json.loads((out / "results.json").read_text())
    assert data["finished"] is None and len(data["cases"]) >= 8
    assert not list(out.glob(".tmp-*"))  # no temporary file left behind
    r = subprocess.run(_cmd(suite, out), check=True, cwd=ROOT, capture_output=True, text=True)
    assert json.loads((out / "results.json").read_text())["resumed"]["cases"] >= 8


def test_a_second_run_into_the_same_out_is_refused_while_the_first_is_alive(suite, tmp_path, capsys):
    from validation.cli import main
    out = tmp_path / "o"
    out.mkdir()
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (out / "run.lock").write_text(f"{alive.pid}\n")
        assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert f"another decorval run (pid {alive.pid}) is writing here" in err
        assert not (out / "results.json").exists()
    finally:
        alive.kill()
        alive.wait()
    # the lock of a process that is gone is taken over, and released at the end
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 0
    assert "taking it over" in capsys.readouterr().err and not (out / "run.lock").exists()


def test_a_full_disk_is_one_line_and_loses_no_finished_case(suite, tmp_path, monkeypatch, capsys):
    """ENOSPC while the journal grows: exit 74 with one line; the cases written before it resume."""
    import errno
    from validation.cli import main
    from validation.io import files
    from validation.run import runner
    real, calls = files.append_jsonl, []

    def append(path, record):
        calls.append(path)
        if len(calls) > 5:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, record)
    monkeypatch.setattr(runner, "append_jsonl", append)
    out = tmp_path / "full"
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 74
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("decorval: error")]
    assert len(err) == 1 and "No space left on device" in err[0] and "cases.jsonl" in err[0]
    assert not list(out.glob(".tmp-*"))
    monkeypatch.setattr(runner, "append_jsonl", real)
    assert main(["run", str(suite), "--out", str(out), "--quiet", "--no-gt-cache"]) == 0
    assert json.loads((out / "results.json").read_text())["resumed"]["cases"] == 5
