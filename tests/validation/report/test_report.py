"""The HTML report is built from results alone: no env map, no EXR, no mitsuba; sections without data
are left out."""
import ast
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from validation.cli import main
from validation.report import build_report
from validation.report.context import ReportContext
from validation.report.run_report import SECTIONS
from validation.report.stages import stages_section

ROOT = Path(__file__).resolve().parents[3]
REPORT = ROOT / "validation" / "report"
IMAGES = """
[images]
decors = ["rusted_metal"]
envmaps = ["interior"]
views = ["top_light_down"]
width = 16
spp = 8
"""
#: The headings of the sections a run with ladder, physical counterparts and images has.
HEADINGS = ("Env map <code>interior</code>", "Where the error comes from: the approximation ladder",
            "Model error: the material model against physics", "Fresnel at grazing angles",
            "Error versus view angle", "Real-time versus GT luminance", "Images: what the person at the table sees",
            "Ground-truth noise", "Environment maps", "Settings", "What each stage costs, and the error it removes")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, suite_toml):
    """A tiny run (ladder, physical, one image case) lit by a copy of a project env map."""
    d = tmp_path_factory.mktemp("report")
    env = d / "maps" / "interior.exr"
    env.parent.mkdir()
    shutil.copy(ROOT / "scenes" / "envmaps" / "interior.exr", env)
    suite = d / "suite.toml"
    suite.write_text(suite_toml(env=str(env), theta=(0, 80), extra=IMAGES))
    assert main(["run", str(suite), "--out", str(d / "out"), "--quiet", "--no-gt-cache"]) == 0
    return d


def test_report_from_results_alone_without_mitsuba(run_dir):
    out = run_dir / "out"
    shutil.move(run_dir / "maps", run_dir / "moved")  # the env map is gone ...
    for exr in (out / "images").glob("*.exr"):  # ... and so are the image EXRs: the report reads PNGs
        exr.unlink()
    html_path = run_dir / "elsewhere" / "report.html"  # not beside the results: their paths still resolve
    html_path.parent.mkdir()
    code = ("import sys\nsys.modules['mitsuba'] = None\nfrom validation.cli import main\n"
            f"rc = main(['report', {str(out / 'results.json')!r}, '--out', {str(html_path)!r}])\n"
            "assert 'mitsuba' not in sys.modules or sys.modules['mitsuba'] is None\nsys.exit(rc)\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    html = html_path.read_text()
    assert "<img alt='interior' src='data:image/png;base64," in html  # the thumbnail stored in the results
    for alt in ("gt", "rt", "error"):
        # each picture large (a small film scaled up, pixelated) and a link to its file, to open at full size
        assert f"<img alt='{alt}' width='360' style='image-rendering:pixelated' src='data:image/png;base64," in html
        assert re.search(rf"<a href='images/[^']+_{alt}\.png' target='_blank' title='{alt}: open at full film size'>"
                         rf"<img alt='{alt}'", html)
    assert "not found" not in html and "no thumbnail" not in html
    for h in HEADINGS:
        assert h in html, h
    assert "θ=80°<br>Schlick / exact" in html  # the Fresnel table's views come from the recorded rows


def test_sections_without_data_are_left_out(run_dir, tmp_path):
    data = json.loads((run_dir / "out" / "results.json").read_text())
    ctx = ReportContext.of(data, run_dir / "out")
    full = {s.__name__: s(data, ctx) for s in SECTIONS}
    absent = ("pareto_section", "stability_section", "techniques_section")  # not asked for by the suite
    assert all(v for k, v in full.items() if k not in absent), full.keys()
    assert all(full[k] is None for k in absent)
    # results of an older or smaller run: no images, no ladder, no physical counterparts, no thumbnails
    del data["images"], data["images_noise"]
    for c in data["cases"]:
        del c["ladder"], c["physical"], c["error"]["marginal"]
    for em in data["envmaps"]:
        del em["thumbnail_png"]
    ctx = ReportContext.of(data, tmp_path)
    gone = {s.__name__ for s in SECTIONS if s(data, ctx) is None}
    assert gone == {"images_section", "ladder_section", "physical_section", "pareto_section", "stability_section",
                    "techniques_section"}
    html = build_report(data, tmp_path / "report.html").read_text()
    for h in ("Images:", "approximation ladder", "Model error", "Speed–accuracy", "Stability at the extremes"):
        assert h not in html, h
    assert "(no thumbnail in these results)" in html and "Error versus view angle" in html
    # results from before the stages were recorded (schema version 4) have no stage section
    for c in data["cases"]:
        del c["stages"]
    assert stages_section(data, ctx) is None


def test_stability_section_and_missing_pictures(run_dir, tmp_path):
    data = json.loads((run_dir / "out" / "results.json").read_text())
    data["stability"] = [{"name": "furnace", "ok": True, "value": 1e-7, "bound": 1e-5, "detail": "white"},
                         {"name": "seam <b>", "ok": False, "value": 0.2, "bound": 0.1, "detail": "jump"}]
    html = build_report(data, tmp_path / "report.html").read_text()  # the PNGs are not under tmp_path
    assert "<h2>Stability at the extremes</h2>" in html and "<p>1 of 2 checks hold" in html
    assert "seam &lt;b&gt;" in html and "background:#fbb" in html
    assert "(images of rusted_metal / top_light_down not found)" in html


def test_report_imports_only_results_layers():
    """The report reads results: besides the standard library, numpy and matplotlib it imports only
    the analyses, records, io, its own modules and the shader's tone mapping."""
    allowed = ("validation.analysis", "validation.records", "validation.io", "validation.report",
               "realtime_model.tone_mapping", "numpy", "matplotlib")
    for path in REPORT.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = ["validation", "report"][:3 - node.level]
                names = [".".join(base + ([node.module] if node.module else []))]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for n in names:
                assert n in sys.stdlib_module_names or n.split(".")[0] in sys.stdlib_module_names \
                    or n.startswith(allowed), f"{path.name} imports {n}"


def test_report_of_a_schema_version_1_file(tmp_path, capsys):
    """``tests/fixtures/results_v1.json`` was written by the code before schema version 2 (no thumbnails,
    no image PNGs, no Fresnel rows): its report is built, and says what those results lack."""
    out = tmp_path / "v1.html"
    assert main(["report", str(ROOT / "tests" / "fixtures" / "results_v1.json"), "--out", str(out)]) == 0
    html = out.read_text()
    assert "no thumbnail in these results" in html and "not in these results" in html
    assert "Model error: the material model against physics" in html and "approximation ladder" in html


def test_report_of_a_schema_version_2_file(tmp_path):
    """``tests/fixtures/results_v2.json`` was written before schema version 3: the exact reference's z is read
    from its ladder, and the page says that its GT imaged a strip of the table, not the patch."""
    out = tmp_path / "v2.html"
    assert main(["report", str(ROOT / "tests" / "fixtures" / "results_v2.json"), "--out", str(out)]) == 0
    html = out.read_text()
    assert "The exact reference against GT: mean z" in html and "over 18 cases" in html
    assert "imaged a strip of the table" in html and "class='warn'" not in html


def test_the_error_scale_tells_12_from_109_percent_and_stays_readable():
    """Log magnitude (1 %, 10 %, 100 % equally spaced), a hue per sign, grey within noise, and dark text
    (#222) readable on every cell: WCAG contrast >= 4.5."""
    from validation.report.page import NOISE_GREY, cell_color, scale_position
    assert scale_position(0.01) == pytest.approx(1 / 3) and scale_position(0.1) == pytest.approx(2 / 3)
    assert scale_position(1.0) == scale_position(8.4) == 1.0 and scale_position(0.0005) == 0.0
    assert cell_color(0.12) != cell_color(1.09) and cell_color(0.12) != cell_color(-0.12)
    # grey is what the report's text calls unresolved, |z| <= Z_RESOLVED = 3 (it was 2: a case of z = 2.7 was
    # "within GT noise" in the text and coloured in its cell)
    assert cell_color(0.004, noise=0.003) == NOISE_GREY and cell_color(0.008, noise=0.003) == NOISE_GREY
    assert cell_color(0.010, noise=0.003) != NOISE_GREY

    def lum(css):
        rgb = [int(v) / 255 for v in css[4:-1].split(",")]
        lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
        return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]
    text = lum("rgb(34,34,34)")
    for v in np.concatenate([-np.logspace(-4, 1, 30), np.logspace(-4, 1, 30)]):
        assert (lum(cell_color(v)) + 0.05) / (text + 0.05) >= 4.5, v


def test_settings_are_a_table_of_suite_keys_not_python_dicts(tmp_path):
    import gzip
    root = Path(__file__).resolve().parents[3]
    data = json.loads(gzip.decompress((root / "reports/baselines/quick/results.json.gz").read_bytes()))
    html = build_report(data, tmp_path / "r.html").read_text()
    assert "<code>specular.samples</code></td><td class='l'>32</td>" in html
    assert "<code>ldr.capture</code></td><td class='l'>true</td>" in html
    assert "{'" not in html and "True<" not in html


def test_the_pareto_plot_labels_only_the_front():
    """Labels of every point of a dense sweep overlapped: the plot labels the front's points only."""
    from validation.report.sweep import point_labels
    data = {"vary": [["specular.samples", [8, 32]], ["dp.resolution", [128, 256]]],
            "points": [{"settings": {"specular.samples": s, "dp.resolution": r}, "frame_ms": f, "p95_rel_error": e}
                       for s, r, f, e in ((8, 128, 1.0, 0.3), (8, 256, 2.0, 0.2), (32, 128, 3.0, 0.25),
                                          (32, 256, 4.0, 0.1))]}
    assert point_labels(data, [3, 0, 1]) == [(0, "resolution=128"), (1, "resolution=256"), (3, "resolution=256")]
    assert point_labels({"vary": [["specular.samples", [8]]], "points": data["points"]}, [0]) == []
