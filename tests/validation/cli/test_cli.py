"""The decorval command end to end: run, report, sh; bad input exits 2 with one line."""
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from validation.cli import main
from validation.records.results import SCHEMA_VERSION

ROOT = Path(__file__).resolve().parents[3]
STEEL_056 = ("steel", (0.56, 0.57, 0.58), 0.35, 1.0)


@pytest.fixture
def tiny_suite(tmp_path, suite_toml):
    from conftest import OAK
    p = tmp_path / "tiny.toml"
    p.write_text(suite_toml("studio", name="tiny", spp=16, gt_pixels=8, materials=(OAK, STEEL_056), theta=(0, 60),
                            phi=(0, 180)))
    return p


def test_run_writes_results_and_report(tiny_suite, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(tiny_suite), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "[8/8]" in err and "left" in err
    # a map's preparation (long for a 4096 x 2048 map) is announced before the first of its cases, and timed
    assert err.index("its precomputation (SH, dual paraboloid, LUT)") < err.index("ready in") < err.index("[1/8]")
    data = json.loads((out / "results.json").read_text())
    # the last line is the one a CI log greps: cases, median and p95 error, resolved fraction, time, status
    import numpy as np
    last = err.strip().splitlines()[-1]
    m = re.fullmatch(r"decorval: summary: 8 cases, \|rel error\| median ([0-9.]+)% p95 ([0-9.]+)%, resolved by the "
                     r"GT (\d)/8 \((\d+)%\), \dm\d\ds, exit 0", last)
    assert m, last
    rel = np.abs([c["error"]["rel"]["luminance"] for c in data["cases"]])
    assert float(m.group(1)) == pytest.approx(100 * np.median(rel), abs=0.006)
    assert int(m.group(3)) == sum(abs(c["error"]["z"]) > 3 for c in data["cases"])
    assert data["schema_version"] == SCHEMA_VERSION and data["suite"]["name"] == "tiny"
    assert {"mitsuba", "drjit", "decorval"} <= set(data["versions"])
    assert data["finished"] is not None
    assert len(data["cases"]) == 8
    g = data["gt_noise"]
    assert g["check"]["cases"] == 8 and len(g["study"]) == 2
    for st in g["study"]:  # Monte Carlo: sigma ~ spp^-1/2 (loosely, at these tiny sample counts)
        assert st["spp"] == [2, 4, 16] and -0.9 < st["exponent"] < -0.2
    assert "Ground-truth noise" in (out / "report.html").read_text()
    journal = [json.loads(line) for line in (out / "cases.jsonl").read_text().splitlines()]
    assert journal == data["cases"]
    c = data["cases"][0]
    assert {"material", "envmap", "theta_deg", "phi_deg", "gt", "rt", "error"} <= set(c)
    assert {"rgb", "stderr", "spp", "seconds"} <= set(c["gt"]) and c["gt"]["spp"] == 16
    assert {"rgb", "seconds", "settings"} <= set(c["rt"])
    assert c["rt"]["settings"]["specular"]["samples"] == 32
    assert {"rel", "abs"} <= set(c["error"]) and len(c["error"]["rel"]["rgb"]) == 3
    y_gt, y_rt = c["gt"]["luminance"], sum(w * v for w, v in zip((0.2126, 0.7152, 0.0722), c["rt"]["rgb"]))
    assert c["error"]["rel"]["luminance"] == pytest.approx((y_rt - y_gt) / y_gt, rel=1e-9)
    assert all(x["gt"]["stderr"][1] > 0 for x in data["cases"])
    html = (out / "report.html").read_text()
    assert "θ=60°" in html and "oak" in html and "steel" in html and "data:image/png;base64," in html
    # the report is rebuilt from results alone
    (out / "report.html").unlink()
    assert main(["report", str(out / "results.json")]) == 0
    assert (out / "report.html").exists()
    # ... also from an interrupted run, with cases missing
    data["cases"] = data["cases"][:3]
    data["finished"] = None
    (out / "partial.json").write_text(json.dumps(data))
    assert main(["report", str(out / "partial.json"), "--out", str(out / "partial.html")]) == 0
    assert "did not finish" in (out / "partial.html").read_text()


def test_version_names_decorval_and_its_renderers(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert re.fullmatch(r"decorval \S+ \(mitsuba 3\.9\.\S+, drjit 1\.5\.\S+, Python 3\.\S+\)\n", out), out


@pytest.mark.parametrize("command", [None, "run", "compare", "baseline", "report", "sh", "export", "export-case",
                                     "sweep", "tune", "bench", "decompose"])
def test_every_help_ends_with_its_exit_statuses(command, capsys):
    with pytest.raises(SystemExit):
        main(([command] if command else []) + ["--help"])
    out = capsys.readouterr().out
    tail = out[out.index("exit status:"):]
    assert "  0    done" in tail and "  2    bad input" in tail and "  130  Ctrl-C" in tail
    assert ("  1    " in tail) == (command in ("run", "compare", "tune", None))


def test_sh_json(capsys):
    assert main(["sh", str(ROOT / "scenes/envmaps/studio.exr"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["order"] == 3 and len(data["coefficients"]) == 9
    assert all(len(row) == 3 for row in data["coefficients"])
    assert data["coefficients"][0][0] > 0


def test_sh_json_constant_map(write_exr, capsys):
    import numpy as np
    p = write_exr(np.full((128, 256, 3), 2.0, np.float32))
    assert main(["sh", str(p), "--json"]) == 0
    c = json.loads(capsys.readouterr().out)["coefficients"]
    assert c[0][1] == pytest.approx(2 * math.sqrt(math.pi) * 2.0, rel=1e-6)


@pytest.mark.parametrize("args", [["run", "missing.toml", "--out", "x"], ["sh", "missing.exr"],
                                  ["report", "missing.json"]])
def test_bad_input_exits_2_with_one_line(args, capsys, tmp_path):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("decorval: error:") and "\n" not in err


def test_not_an_exr(tmp_path, capsys):
    p = tmp_path / "x.exr"
    p.write_text("hello")
    assert main(["sh", str(p)]) == 2
    assert "not an OpenEXR file" in capsys.readouterr().err


def _sh_in_fresh_process(**env) -> tuple:
    """``decorval sh`` on a shipped map in a new interpreter with ``env`` added: (exit status, stderr lines)."""
    r = subprocess.run([sys.executable, "-m", "validation.cli", "sh", str(ROOT / "scenes/envmaps/studio.exr")],
                       env=dict(os.environ, **env), capture_output=True, text=True, cwd=ROOT)
    return r.returncode, r.stderr.strip().splitlines()


@pytest.mark.skipif(not os.path.exists("/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1"), reason="needs libLLVM 15")
def test_bad_libllvm_is_explained_not_aborted(tmp_path):
    """With libLLVM 15, drjit would abort natively; decorval stops first with one line and exit 2."""
    rc, lines = _sh_in_fresh_process(DRJIT_LIBLLVM_PATH="/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1")
    assert rc == 2
    assert len(lines) == 1 and "libLLVM 15" in lines[0] and "libllvm19" in lines[0]


def test_unknown_backend_is_one_line(tmp_path):
    """DECORVAL_BACKEND picks the real-time model's drjit backend; anything but llvm/cuda stops at once."""
    rc, lines = _sh_in_fresh_process(DECORVAL_BACKEND="metal")
    assert rc == 2
    assert len(lines) == 1 and "DECORVAL_BACKEND='metal'" in lines[0] and "llvm, cuda" in lines[0]


def test_unknown_llvm_target_is_one_line(tmp_path):
    """DECORVAL_LLVM_TARGET picks drjit's CPU target; a name it does not know stops at once."""
    rc, lines = _sh_in_fresh_process(DECORVAL_LLVM_TARGET="avx9")
    assert rc == 2
    assert len(lines) == 1 and "DECORVAL_LLVM_TARGET='avx9'" in lines[0] and "native, native-32, x86-64-v3" in lines[0]


def test_the_llvm_target_pin_reaches_drjit_and_mitsuba():
    """With ``x86-64-v3`` the kernels drjit compiles, the GT's included, are 8-lane AVX2 code on any CPU."""
    from realtime_model._dr import host_runs_llvm_target
    if not host_runs_llvm_target("x86-64-v3"):
        pytest.skip("this CPU cannot run x86-64-v3 code")
    code = ("from realtime_model._dr import llvm_target\n"
            "import mitsuba as mi\n"
            "mi.set_variant('llvm_ad_rgb')\n"
            "print(*llvm_target())\n")
    r = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, DECORVAL_LLVM_TARGET="x86-64-v3"),
                       capture_output=True, text=True, cwd=ROOT, check=True)
    assert r.stdout.split() == ["haswell", "8"]


def _gt_patch_in_fresh_process(target: str) -> tuple:
    """``(CPU, lanes, mean RGB, the run records' llvm_target)`` of a small GT render (a decor_ggx patch under a
    captured map) in a fresh process compiling for ``target``."""
    code = ("import json\n"
            "from realtime_model._dr import llvm_target\n"
            "from validation.records.provenance import versions\n"
            "from validation.gt import plugins, scene as S\n"
            "plugins.register()\n"
            "r = S.render_case(S.envmap_dict('scenes/envmaps/interior.exr'), S.decor_bsdf_dict((0.5, 0.4, 0.3), 0.3, 0.0),"
            " 70.0, 20.0, 64, pixels=16, seed=3)\n"
            "print(json.dumps([*llvm_target(), list(r.rgb), versions()['llvm_target']]))\n")
    r = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, DECORVAL_LLVM_TARGET=target),
                       capture_output=True, text=True, cwd=ROOT, check=True)
    return tuple(json.loads(r.stdout.strip().splitlines()[-1]))


def test_native_32_compiles_32_lanes_and_renders_the_gt_of_native():
    """``native-32`` is this CPU's instructions at 32 lanes, and Mitsuba's kernels render the same GT at that width
    as at the native one, to float32 rounding (the film's sums group the lanes by the width); a run's
    ``versions`` record which."""
    cpu, lanes, rgb, recorded = _gt_patch_in_fresh_process("native")
    cpu32, lanes32, rgb32, recorded32 = _gt_patch_in_fresh_process("native-32")
    assert cpu32 == cpu and lanes32 == 32 != lanes
    assert (recorded, recorded32) == (f"native: {cpu}, {lanes} lanes", f"native-32: {cpu}, 32 lanes")
    assert rgb32 == pytest.approx(rgb, rel=1e-5) and min(rgb) > 0.1


def test_interrupted_run_keeps_finished_cases(tiny_suite, tmp_path, monkeypatch):
    from validation.run import runner
    from validation.config import load_suite
    from validation.cases.angle import AngleCases
    real = AngleCases.record
    calls = []

    def flaky(self, case):
        calls.append(case)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(self, case)
    monkeypatch.setattr(AngleCases, "record", flaky)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        runner.run_suite(load_suite(tiny_suite), out, progress=None)
    data = json.loads((out / "results.json").read_text())
    assert len(data["cases"]) == 2 and data["finished"] is None
    assert len((out / "cases.jsonl").read_text().splitlines()) == 2


def test_set_overrides_settings_and_is_recorded(tiny_suite, tmp_path):
    out = tmp_path / "o"
    assert main(["run", str(tiny_suite), "--out", str(out), "--quiet", "--set", "specular.samples=8",
                 "--set", "lut.precision=unorm8"]) == 0
    data = json.loads((out / "results.json").read_text())
    assert data["settings"]["specular"]["samples"] == 8
    assert all(c["rt"]["settings"]["lut"]["precision"] == "unorm8" for c in data["cases"])


@pytest.mark.parametrize("item,msg", [("specular.samples", "expected KEY=VALUE"),
                                      ("specular.samples=many", "an integer"),
                                      ("nope.x=1", "unknown setting"),
                                      ("dp.resolution=300", "power of two")])
def test_bad_set_exits_2(tiny_suite, tmp_path, capsys, item, msg):
    assert main(["run", str(tiny_suite), "--out", str(tmp_path / "o"), "--set", item]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and "\n" not in err


def test_pareto_sweep_in_the_run_report(tiny_suite, tmp_path):
    text = tiny_suite.read_text().replace("gt_pixels = 8", 'gt_pixels = 8\npareto = ["specular.samples=8,32", "dp.resolution=64,256"]')
    tiny_suite.write_text(text)
    out = tmp_path / "p"
    assert main(["run", str(tiny_suite), "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "results.json").read_text())
    pts = data["pareto"]["points"]
    assert len(pts) == 4 and all(p["frame_ms"] > 0 for p in pts)
    # the sweep point of the run's own settings reproduces the run's errors (same GT, same model)
    (same,) = [p for p in pts if p["settings"] == {"specular.samples": 32, "dp.resolution": 256}]  # the defaults
    for k in ("mean_rel_error", "p95_rel_error", "max_rel_error"):
        assert same[k] == pytest.approx(data["summary"][k], rel=1e-4, abs=1e-7)
    assert "Speed–accuracy trade (Pareto)" in (out / "report.html").read_text()
    # the sweep's kernels are counted apart from the cases' and the summaries', and the phases add up to the total
    k = data["kernels"]
    assert k["pareto"]["launches"] > 0 and k["cases"]["launches"] > 0 and "techniques" not in k
    assert sum(v["launches"] for p, v in k.items() if p != "total") == k["total"]["launches"]


def test_bad_pareto_key(tiny_suite, tmp_path, capsys):
    tiny_suite.write_text(tiny_suite.read_text().replace("gt_pixels = 8", 'gt_pixels = 8\npareto = ["nope.x=1,2"]'))
    assert main(["run", str(tiny_suite), "--out", str(tmp_path / "x")]) == 2
    assert "pareto: nope.x: unknown setting" in capsys.readouterr().err


def test_a_bug_is_one_line_exit_70_and_its_traceback_in_the_log(tiny_suite, tmp_path, monkeypatch, capsys):
    """An unexpected exception is not bad input (2) and not shown as a traceback: one line names it and the
    log that holds the traceback."""
    from validation.cases.angle import AngleCases

    def broken(self, case):
        raise ZeroDivisionError("float division by zero")
    monkeypatch.setattr(AngleCases, "record", broken)
    out = tmp_path / "out"
    assert main(["run", str(tiny_suite), "--out", str(out), "--quiet"]) == 70
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == f"decorval: internal error: ZeroDivisionError: float division by zero (details in {out / 'error.log'})"
    log = (out / "error.log").read_text()
    assert "Traceback" in log and "def broken" not in log and "broken" in log


def test_sigterm_inside_a_render_is_still_a_termination(tiny_suite, tmp_path, monkeypatch, capsys):
    """drjit turns an exception raised inside a render into a RuntimeError of its own, without the cause:
    the signal that arrived still decides (143, not an internal error)."""
    import os
    import signal
    import time
    from validation.cases.angle import AngleCases

    def rendering(self, case):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except KeyboardInterrupt:
            pass
        raise RuntimeError("drjit.custom(<_RenderOp>): error while performing a custom differentiable operation")
    monkeypatch.setattr(AngleCases, "record", rendering)
    out = tmp_path / "out"
    before = signal.getsignal(signal.SIGTERM)
    assert main(["run", str(tiny_suite), "--out", str(out), "--quiet"]) == 143
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("decorval: terminated (SIGTERM)")
    assert (out / "results.json").exists() and not (out / "error.log").exists()
    assert signal.getsignal(signal.SIGTERM) is before  # main puts the handler it found back


def test_an_interrupt_raised_past_the_handler_still_exits_130_and_ignores_what_is_pending():
    """A render's C++ can see Ctrl-C first and raise KeyboardInterrupt itself, with the signal still pending
    for Python: the command exits 130 with its one line, and SIGINT and SIGTERM are ignored on the way
    out, so that the pending signal cannot turn the exit status into -2."""
    code = ("import signal, sys\nfrom validation.cli import bench, main\n"
            "def interrupted(args):\n    raise KeyboardInterrupt()\n"
            "bench.main = interrupted\nsys.argv = ['decorval', 'bench', '--out', 'x']\nrc = main()\n"
            "assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN, signal.getsignal(signal.SIGINT)\n"
            "assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN\nsys.exit(rc)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 130, p.stderr
    assert p.stderr.strip().splitlines()[-1] == "decorval: interrupted; finished cases are in results.json"


def test_a_closed_pipe_ends_quietly():
    """`decorval sh ... | head` ended in a BrokenPipeError traceback: a reader that goes away gets exit 141 and
    no word on stderr, as Unix tools do."""
    p = subprocess.Popen([sys.executable, "-m", "validation.cli", "sh", str(ROOT / "scenes/envmaps/studio.exr")],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # the reader is gone before the first line
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141 and "Traceback" not in err and err == "", err
