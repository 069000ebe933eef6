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
    """quick.toml said seven minutes where the README said four: the shipped suites' own comments state the
    README's figures (a bound: "under eight minutes" the first time, set-up included; about seven on the
    AMD EPYC (Zen 2) of docs/performance.md, four on its Xeon)."""
    readme = " ".join((ROOT / "README.md").read_text().split())
    quick = " ".join(ln.lstrip("# ") for ln in (ROOT / "scenes/suites/quick.toml").read_text().splitlines()
                     if ln.startswith("#"))
    nightly = " ".join(ln.lstrip("# ") for ln in (ROOT / "scenes/suites/nightly.toml").read_text().splitlines()
                       if ln.startswith("#"))
    assert "under eight minutes on 2 cores the first time, set-up included" in readme
    assert "Under eight minutes on 2 cores the first time, set-up included" in quick and "under two minutes after that" in quick
    assert "80 min on 2 cores when its GT has to be rendered" in readme
    assert "About 80 minutes on 2 cores when its GT has to be rendered" in nightly


def _readme_commands() -> list[list[str]]:
    """Every ``decorval`` command line of the README's ``sh`` blocks, continuations joined, comments cut."""
    import shlex
    text = (ROOT / "README.md").read_text()
    out = []
    for block in re.findall(r"```sh\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            argv = shlex.split(line, comments=True)
            if argv and argv[0].endswith("bin/decorval"):
                out.append(argv[1:])
    return out


def test_the_readme_commands_name_what_their_suites_have(monkeypatch):
    """Each ``decorval`` example of the README parses, and what it names in its suite is there: an
    ``export-case`` of a material the quick suite did not have exited 2 for whoever copied it. Nothing is
    run: the same checks the commands make before they start (``case_of``, ``--only``, ``--set``,
    ``--vary`` and ``--target``)."""
    from validation.cli import build_parser
    from validation.cli.common import case_of, only_of
    from validation.cli.sweep import _conditions
    from validation.config import load_suite
    from validation.config.vary import apply_sets, check_combinations, check_sweep_knobs, parse_target, parse_vary

    monkeypatch.chdir(ROOT)
    commands = _readme_commands()
    assert len(commands) >= 12 and {"run", "export-case", "sweep", "tune", "compare"} <= {c[0] for c in commands}
    for argv in commands:
        args = build_parser().parse_args(argv)
        suite_file = getattr(args, "suite", None)
        if not (isinstance(suite_file, str) and suite_file.endswith(".toml")):
            continue
        suite = load_suite(suite_file)
        if hasattr(args, "material"):
            case_of(suite, args)
            continue
        suite = only_of(apply_sets(suite, getattr(args, "set", [])), args)
        assert suite.cases(), f"README: {' '.join(argv)} selects no case"
        if getattr(args, "vary", None):
            vary = parse_vary(args.vary)
            check_combinations(suite.settings, vary)
            check_sweep_knobs(suite, vary)
        if getattr(args, "target", None):
            assert all(s is None or s for _, _, s in _conditions(suite, parse_target(args.target))), argv
