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
