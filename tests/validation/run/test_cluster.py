"""Suites on a Dask cluster (:mod:`validation.run.cluster`): a 2-process local cluster gives the serial run's
results (angle and image cases) to the bit, also when one of its workers is killed mid-run, and a run whose client was killed
resumes to them; the local cluster listens on the loopback only; bad cluster options are one line."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests" / "adversarial"))
from faults import values as _values  # noqa: E402  (every value but measured times and dates)

#: 3 materials x 6 views: three tasks of 6 cases (one per material, :func:`validation.run.tasks.angle_chunks`) on two
#: workers, so that a third task still runs when the first two have come back, and a kill then lands mid-run.
#: (With two tasks, both came back at about the same time and a kill after the first often came after both.)
N_CASES = 18
LACQUER = ("lacquer", (0.30, 0.12, 0.06), 0.2, 0.0)


def _cmd(suite, out, *extra):
    return [sys.executable, "-m", "validation.cli", "run", str(suite), "--out", str(out), "--quiet", *extra]


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    from conftest import OAK, STEEL, _suite_toml
    p = tmp_path_factory.mktemp("cluster") / "s.toml"
    p.write_text(_suite_toml(name="cluster", spp=64, materials=(OAK, STEEL, LACQUER), theta=(0, 75, 85),
                             phi=(0, 90), top="ladder = true\nphysical = true",
                             extra='[images]\ndecors = ["rusted_metal"]\nenvmaps = ["studio"]\n'
                                   'views = ["top_light_down", "grazing_80"]\nwidth = 16\nspp = 16\n'))
    return p


@pytest.fixture(scope="module")
def serial(suite, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    subprocess.run(_cmd(suite, out, "--no-gt-cache"), check=True, cwd=ROOT, capture_output=True)
    return json.loads((out / "results.json").read_text())


def _same(a, b):
    for key in ("cases", "images", "images_noise", "summary", "gt_noise", "gt_check"):
        assert _values(a[key]) == _values(b[key]), key
    assert len(b["cases"]) == N_CASES and len(b["images"]) == 2 and b["finished"] is not None


def _lines(journal: Path) -> int:
    return len([ln for ln in journal.read_text().splitlines() if ln.strip()]) if journal.exists() else 0


def _wait_for_cases(journal: Path, n: int, p, limit: float = 180.0) -> None:
    t0 = time.time()
    while time.time() - t0 < limit and p.poll() is None and _lines(journal) < n:
        time.sleep(0.05)


def test_a_worker_killed_mid_run_and_the_run_still_complete_and_identical(suite, serial, tmp_path):
    """Two workers give the serial run's values to the bit, their kernels counted, though one of them is
    killed while the cases run (the scheduler gives its tasks to the other, and its nanny starts another)."""
    import psutil
    out = tmp_path / "k"
    p = subprocess.Popen(_cmd(suite, out, "--workers", "2", "--no-gt-cache"), cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    _wait_for_cases(out / "cases.jsonl", 2, p)
    workers = [c for c in psutil.Process(p.pid).children(recursive=True)
               if "spawn_main" in " ".join(c.cmdline()) and "resource_tracker" not in " ".join(c.cmdline())]
    assert len(workers) == 2 and _lines(out / "cases.jsonl") < N_CASES
    workers[0].kill()
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err[-2000:]
    assert "cases on 2 Dask workers (1 thread each) at a local cluster on 127.0.0.1" in err
    got = json.loads((out / "results.json").read_text())
    _same(serial, got)
    assert got["kernels"]["cases"]["launches"] > 0  # the workers' kernels are counted


def test_a_run_whose_client_was_killed_resumes_to_the_serial_results(suite, serial, tmp_path):
    """The client (and its local cluster) killed mid-run; the rerun resumes from the journal. It resumes
    in-process here: where a case ran does not change its values, and the journal is the cluster's."""
    out = tmp_path / "c"
    p = subprocess.Popen(_cmd(suite, out, "--workers", "2", "--no-gt-cache"), cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    _wait_for_cases(out / "cases.jsonl", 4, p)
    os.killpg(p.pid, signal.SIGKILL)  # the client and its cluster with it
    p.wait()
    n_done = _lines(out / "cases.jsonl")
    assert 4 <= n_done < N_CASES
    r = subprocess.run(_cmd(suite, out, "--no-gt-cache"), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads((out / "results.json").read_text())
    assert got["resumed"]["cases"] >= n_done - 1
    _same(serial, got)


def test_the_local_cluster_listens_on_the_loopback_only():
    import psutil
    from validation.run.cluster import LOOPBACK, Cluster
    with Cluster(workers=1) as c:
        procs = [psutil.Process()] + psutil.Process().children(recursive=True)
        listening = [(pr.pid, conn.laddr) for pr in procs for conn in pr.net_connections(kind="inet")
                     if conn.status == psutil.CONN_LISTEN]
        assert c.client.scheduler_info()["address"].startswith(f"tcp://{LOOPBACK}:")
        assert listening and all(addr.ip == LOOPBACK for _, addr in listening), listening
        assert len({pid for pid, _ in listening}) >= 2  # the scheduler and nanny here, the worker in its process


@pytest.mark.parametrize("extra, message", [
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "either --workers N"),
    (["--scheduler", "tcp://127.0.0.1:1", "--tls-ca", "x.pem"], "go together"),
    (["--workers", "2", "--tls-ca", "a", "--tls-cert", "b", "--tls-key", "c"], "are for --scheduler"),
    (["--scheduler", "tls://127.0.0.1:1", "--tls-ca", "a", "--tls-cert", "b", "--tls-key", "c"],
     "--tls-ca: a: no such file"),
    (["--workers", "0"], "--workers: '0': expected an integer in [1, 256]"),
    (["--scheduler", "tls://127.0.0.1:1"], "a tls:// scheduler needs --tls-ca, --tls-cert and --tls-key"),
    (["--scheduler", " "], "--scheduler is empty"),
    (["--scheduler", "notanaddress"], "--scheduler notanaddress: cannot connect (missing port number"),
    (["--scheduler", "tls://127.0.0.1:1", "--tls-ca", "/dev/null", "--tls-cert", "/dev/null", "--tls-key", "/dev/null"],
     "error: --tls-ca: /dev/null: not a file (a PEM certificate or key)"),
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9: cannot connect"),
])
def test_bad_cluster_options_are_one_line_and_exit_2(suite, tmp_path, extra, message, capsys, monkeypatch):
    from validation.cli import main
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "2s")
    import dask
    dask.config.refresh()
    try:
        assert main(["run", str(suite), "--out", str(tmp_path / "o"), "--quiet", *extra]) == 2
    finally:
        monkeypatch.delenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT")
        dask.config.refresh()
    err = capsys.readouterr().err
    assert message in err.strip().splitlines()[-1] and "Traceback" not in err, err[-2000:]


def test_kernel_counts_of_another_process_merge_by_hash():
    from validation.run.kernels import FIELDS, KernelCounter
    k = KernelCounter()
    k.phase("cases")
    one = {"counts": {**dict.fromkeys(FIELDS, 1), "distinct": 2}, "hashes": ["a", "b"]}
    k.merge(one)
    k.merge({"counts": {**dict.fromkeys(FIELDS, 2), "distinct": 2}, "hashes": ["b", "c"]})
    rec = k.record()
    assert rec["cases"]["launches"] == 3 and rec["cases"]["compiled"] == 3 and rec["cases"]["distinct"] == 3
    assert rec["total"]["distinct"] == 3


def _scheduler(tmp_path: Path, name: str, tls: dict | None = None):
    """A ``dask scheduler`` on the loopback (its process, its address) and one ``dask worker`` of it; with
    ``tls`` (``{"ca", "sched", "worker"}``: PEM paths, the last two without their ``.key``), over TLS only."""
    dask_cli = Path(sys.executable).parent / "dask"
    log = tmp_path / f"{name}.log"

    def certs(who):
        return [] if tls is None else ["--tls-ca-file", tls["ca"], "--tls-cert", f"{tls[who]}.pem",
                                       "--tls-key", f"{tls[who]}.key"]
    s = subprocess.Popen([str(dask_cli), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                          *(["--protocol", "tls"] if tls else []), *certs("sched")],
                         stdout=subprocess.DEVNULL, stderr=log.open("w"), start_new_session=True)
    t0 = time.time()
    address = None
    while address is None and time.time() - t0 < 60:
        for line in log.read_text().splitlines():
            if "Scheduler at:" in line:
                address = line.split("Scheduler at:")[1].strip()
        time.sleep(0.1)
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__MULTIPROCESSING_METHOD": "spawn"}
    w = subprocess.Popen([str(dask_cli), "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                          "--host", "127.0.0.1", *certs("worker")], stdout=subprocess.DEVNULL, stderr=(tmp_path / f"{name}-w.log").open("w"),
                         env=env, start_new_session=True)
    return s, w, address


@pytest.mark.nightly
def test_a_lost_scheduler_is_one_line_and_the_rerun_resumes(suite, serial, tmp_path):
    s, w, address = _scheduler(tmp_path, "first")
    out = tmp_path / "r"
    try:
        p = subprocess.Popen(_cmd(suite, out, "--scheduler", address, "--no-gt-cache"), cwd=ROOT,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _wait_for_cases(out / "cases.jsonl", 3, p)
        os.killpg(s.pid, signal.SIGKILL)
        _, err = p.communicate(timeout=300)
    finally:
        for proc in (s, w):
            os.killpg(proc.pid, signal.SIGKILL)
    assert p.returncode == 75, err[-2000:]
    assert "lost the Dask scheduler at " + address in err.strip().splitlines()[-1] and "Traceback" not in err
    n_done = _lines(out / "cases.jsonl")
    assert 3 <= n_done < N_CASES
    s, w, address = _scheduler(tmp_path, "second")
    try:
        r = subprocess.run(_cmd(suite, out, "--scheduler", address, "--no-gt-cache"), cwd=ROOT, capture_output=True,
                           text=True, timeout=600)
    finally:
        for proc in (s, w):
            os.killpg(proc.pid, signal.SIGKILL)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads((out / "results.json").read_text())
    assert got["resumed"]["cases"] >= n_done - 1
    _same(serial, got)


def test_values_do_not_depend_on_the_blas_threads_a_process_was_started_with():
    """numpy's BLAS sums a long dot product in an order that depends on its threads; decorval holds it to one
    (``validation/__init__``), so a worker started with any thread count computes what the client does."""
    code = ("import validation, numpy as np; from realtime_model.tone_mapping import log_average_luminance; "
            "r = np.random.default_rng(3); print(repr(log_average_luminance(r.random((1 << 20, 3)), r.random(1 << 20))))")
    outs = {subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
                           env={**os.environ, "OPENBLAS_NUM_THREADS": n}).stdout for n in ("1", "2", "8")}
    assert len(outs) == 1, outs


def _certificates(folder: Path) -> dict:
    """A CA and the scheduler's, a worker's and the client's certificates signed by it (openssl), for 127.0.0.1."""
    def ssl(*args):
        subprocess.run(["openssl", *args], cwd=folder, check=True, capture_output=True)
    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=decorval-test-ca")
    (folder / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    for who in ("sched", "worker", "me"):
        ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{who}.key", "-out", f"{who}.csr", "-subj", f"/CN={who}")
        ssl("x509", "-req", "-in", f"{who}.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
            f"{who}.pem", "-days", "2", "-extfile", "ext.cnf")
    return {who: str(folder / who) for who in ("sched", "worker", "me")} | {"ca": str(folder / "ca.pem")}


@pytest.mark.nightly
def test_a_tls_scheduler_runs_the_suite_and_refuses_a_client_without_certificates(suite, serial, tmp_path):
    import shutil
    if shutil.which("openssl") is None:
        subprocess.run(["apt-get", "install", "-y", "-qq", "openssl"], check=True, capture_output=True)
    tls = _certificates(tmp_path)
    s, w, address = _scheduler(tmp_path, "tls", tls)
    try:
        assert address.startswith("tls://127.0.0.1:")
        plain = subprocess.run(_cmd(suite, tmp_path / "plain", "--scheduler", address.replace("tls://", "tcp://")),
                               cwd=ROOT, capture_output=True, text=True, timeout=120,
                               env={**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "3s"})
        r = subprocess.run(_cmd(suite, tmp_path / "r", "--scheduler", address, "--no-gt-cache", "--tls-ca", tls["ca"],
                                "--tls-cert", f"{tls['me']}.pem", "--tls-key", f"{tls['me']}.key"),
                           cwd=ROOT, capture_output=True, text=True, timeout=600)
    finally:
        for proc in (s, w):
            os.killpg(proc.pid, signal.SIGKILL)
    assert plain.returncode == 2 and "cannot connect" in plain.stderr.strip().splitlines()[-1], plain.stderr[-2000:]
    assert r.returncode == 0, r.stderr[-2000:]
    _same(serial, json.loads((tmp_path / "r" / "results.json").read_text()))


def test_the_command_line_is_parsed_without_loading_dask():
    """``decorval`` installs its SIGINT/SIGTERM handling right after parsing its arguments: the parser must not
    import distributed (half a second), or a signal in that window ends the process without a word."""
    code = "import sys, validation.cli as c; c.build_parser(); print('distributed' in sys.modules, 'dask' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["False", "False"]


def test_angle_tasks_take_chunks_of_one_map_and_material(suite):
    """Each angle task is consecutive cases of one map and one material, at most CHUNK_CASES of them, and the
    chunks hold every index asked for once, in order."""
    from validation.config.suite import load_suite
    from validation.run import tasks
    s = load_suite(suite)
    cases = s.cases()
    todo = [i for i in range(len(cases)) if i != 3]  # one case resumed from the journal
    for size in (tasks.CHUNK_CASES, 4):
        old, tasks.CHUNK_CASES = tasks.CHUNK_CASES, size
        try:
            chunks = tasks.angle_chunks(s, todo)
        finally:
            tasks.CHUNK_CASES = old
        assert [i for c in chunks for i in c] == todo
        assert all(len(c) <= size and len({(cases[i].envmap.name, cases[i].material.name) for i in c}) == 1
                   for c in chunks)
        assert len(chunks) == (3 if size >= 6 else 6)  # 3 materials x 6 views
