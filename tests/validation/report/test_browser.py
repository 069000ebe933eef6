"""The quick report in a real browser: headless Chromium at 1280 and 1920 px finds nothing wider than the window.

The set-up (``bootstrap.sh``) installs Debian's ``chromium`` where it can (root and apt-get); this test skips,
saying why, only where there is none."""
import gzip
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
#: Writes into the page what a person would have to scroll sideways for: the document's scroll width, the
#: window's width and the elements whose right edge lies beyond it.
PROBE = ("<script>window.addEventListener('load',()=>{const w=window.innerWidth;const wide=[];"
         "document.querySelectorAll('body *').forEach(e=>{const r=e.getBoundingClientRect();"
         "if(r.right>w+1)wide.push(e.tagName+':'+Math.round(r.right))});document.body.setAttribute('data-probe',"
         "document.documentElement.scrollWidth+' '+w+' '+wide.slice(0,5).join(';'))});</script>")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    import json

    from validation.report import build_report
    data = json.loads(gzip.decompress((ROOT / "reports/baselines/quick/results.json.gz").read_bytes()))
    return build_report(data, tmp_path_factory.mktemp("browser") / "report.html",
                        results_dir=ROOT / "reports/baselines/quick")


@pytest.mark.skipif(BROWSER is None, reason="no Chromium: bootstrap.sh installs Debian's chromium only as root "
                                            "with apt-get")
@pytest.mark.parametrize("width", [1280, 1400, 1920])  # 1400: where the third chart was cut off
def test_the_quick_report_fits_the_window(page, tmp_path, width):
    probe = tmp_path / "probe.html"
    probe.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    r = subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", f"--window-size={width},1000",
                        "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                       capture_output=True, text=True, timeout=120)
    m = re.search(r'data-probe="(\d+) (\d+) ?([^"]*)"', r.stdout)
    assert m, r.stderr[-2000:]
    scroll, window, wide = int(m.group(1)), int(m.group(2)), m.group(3)
    assert window == width or abs(window - width) < 40  # the window, less a scroll bar
    assert scroll <= window and not wide, f"wider than {window} px: {scroll} px ({wide})"
