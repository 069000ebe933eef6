"""The README's "Python API" example runs as written (a doctest of its ``pycon`` block, from the project root)."""
import doctest
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_readme_python_api_example_runs(monkeypatch):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Python API"):]
    block = re.search(r"```pycon\n(.*?)```", section, re.S)
    assert block, "README: no pycon block in the Python API section"
    monkeypatch.chdir(ROOT)  # its paths are the project's own
    test = doctest.DocTestParser().get_doctest(block.group(1), {}, "README Python API", str(ROOT / "README.md"), 0)
    assert len(test.examples) >= 10
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} README examples failed (output above)"
    assert os.getcwd() == str(ROOT)


def test_the_suites_say_the_times_the_readme_says():
    """quick.toml said seven minutes where the README said four: the shipped suites' own comments now state
    the README's figures."""
    readme = " ".join((ROOT / "README.md").read_text().split())
    quick = " ".join(ln.lstrip("# ") for ln in (ROOT / "scenes/suites/quick.toml").read_text().splitlines()
                     if ln.startswith("#"))
    nightly = " ".join(ln.lstrip("# ") for ln in (ROOT / "scenes/suites/nightly.toml").read_text().splitlines()
                       if ln.startswith("#"))
    assert "about six minutes on 2 cores the first time" in readme
    assert "About six minutes on 2 cores" in quick and "under two minutes after that" in quick
    assert "80 min on 2 cores when its GT has to be rendered" in readme
    assert "About 80 minutes on 2 cores when its GT has to be rendered" in nightly
