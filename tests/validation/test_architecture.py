"""The layout of ``validation/``: layer contracts, no import cycle, small modules and functions.

The layers and what each may import are stated once, as import-linter contracts in ``pyproject.toml``
(and in each sub-package's docstring); this test runs them, so that crossing a layer fails CI.
"""
import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Largest module (lines) and function (lines, ``def`` to its last line) in ``validation/``.
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 400, 60
#: Functions allowed to be longer, each with the reason.
LONG_FUNCTIONS: dict = {}


def _lint_imports() -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("lint-imports")
    return subprocess.run([str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True)


def test_import_contracts_are_kept():
    r = _lint_imports()
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "broken" not in r.stdout.lower().replace("0 broken", "")


def test_contracts_state_every_layer_and_ignore_nothing():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    contracts = cfg["contracts"]
    assert not any("ignore_imports" in c for c in contracts)
    layers = next(c for c in contracts if c["type"] == "layers")
    assert layers["containers"] == ["validation"] and layers.get("exhaustive") is True
    named = {p.strip() for layer in layers["layers"] for p in layer.split("|")}
    packages = {p.name for p in (ROOT / "validation").iterdir() if (p / "__init__.py").exists()}
    assert named == packages
    forbidden = {m: c["forbidden_modules"] for c in contracts if c["type"] == "forbidden" for m in c["source_modules"]}
    assert {"mitsuba", "validation"} <= set(forbidden["realtime_model"])
    assert "mitsuba" in forbidden["validation.report"] and "mitsuba" in forbidden["validation.config"]


def _strongly_connected(graph: dict) -> list:
    """Tarjan's strongly connected components of ``{node: set(successors)}`` with more than one node."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def test_strongly_connected_finds_a_cycle():
    assert _strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _strongly_connected({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_in_validation():
    """Every import counts, those inside functions too."""
    g = grimp.build_graph("validation")
    graph = {m: {d for d in g.find_modules_directly_imported_by(m) if d.startswith("validation")} for m in g.modules}
    assert _strongly_connected(graph) == []


def _sizes():
    for f in sorted((ROOT / "validation").rglob("*.py")):
        src = f.read_text()
        yield f, len(src.splitlines()), [(n.name, n.end_lineno - n.lineno + 1) for n in ast.walk(ast.parse(src))
                                         if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def test_modules_and_functions_are_small():
    long_modules = [f"{f.relative_to(ROOT)}: {n} lines" for f, n, _ in _sizes() if n > MAX_MODULE_LINES]
    long_functions = [f"{f.relative_to(ROOT)}:{name}: {n} lines" for f, _, fns in _sizes() for name, n in fns
                      if n > MAX_FUNCTION_LINES and f"{f.relative_to(ROOT)}:{name}" not in LONG_FUNCTIONS]
    assert not long_modules and not long_functions, long_modules + long_functions


def test_every_package_says_what_it_holds_and_may_import():
    for init in (ROOT / "validation").glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert "May import" in doc, f"{init.relative_to(ROOT)}: the docstring says what the package may import"


def test_the_gt_cache_keys_on_every_model_module_the_gt_imports():
    """A change to a :mod:`realtime_model` module that the GT uses must change the GT cache's keys."""
    from validation.gt.cache import GT_MODEL_MODULES
    g = grimp.build_graph("validation", "realtime_model")
    used = {d for m in g.modules if m.startswith("validation.gt") for d in g.find_modules_directly_imported_by(m)
            if d.startswith("realtime_model")}
    files = {"realtime_model/__init__.py" if m == "realtime_model" else f"{m.replace('.', '/')}.py" for m in used}
    assert files - {"realtime_model/__init__.py"} <= set(GT_MODEL_MODULES), files - set(GT_MODEL_MODULES)


@pytest.mark.parametrize("module", ["validation.report", "validation.config", "validation.analysis",
                                    "validation.records", "validation.reference"])
def test_layers_without_mitsuba_import_without_it(module):
    code = (f"import sys; sys.modules['mitsuba'] = None; import {module}, pkgutil, importlib; "
            f"[importlib.import_module(m.name) for m in pkgutil.walk_packages({module}.__path__, '{module}.')]; "
            f"assert sys.modules['mitsuba'] is None")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def test_plugins_are_registered_explicitly_not_by_importing():
    """Importing the plugin modules registers nothing; :func:`validation.gt.plugins.register` does, once."""
    code = """
import validation.gt.decor_ggx, validation.gt.decor_rt, validation.gt.scene
from validation.gt.variant import mi
try:
    mi.load_dict({"type": "decor_ggx"})
    raise SystemExit("decor_ggx was registered by an import")
except RuntimeError:
    pass
from validation.gt.plugins import load, register
register(); register()
assert load({"type": "decor_ggx"}) is not None and load({"type": "decor_rt"}) is not None
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
