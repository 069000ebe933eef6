"""Property-based fuzzing of everything a user hands decorval: suite files, ``--set``/``--vary``/``--target``,
env maps, decor map folders and results files.

The property is the same everywhere: a reader either returns a value that holds its documented bounds, or
raises :class:`~validation.io.errors.InputError` with a one-line message; no other exception, no crash, no
hang. The default run draws :data:`EXAMPLES` examples per reader; the ``nightly`` campaign
(``test_fuzz_campaign``) draws :data:`NIGHTLY_EXAMPLES`. Every example is counted by reader and outcome
(``FUZZ_COUNTS``); the nightly campaign prints the counts.
"""
from __future__ import annotations

import collections
import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from validation.io.errors import InputError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENVMAPS = ROOT / "scenes" / "envmaps"
EXAMPLES = 40
NIGHTLY_EXAMPLES = 1500
FUZZ_COUNTS: collections.Counter = collections.Counter()
WORK = Path(tempfile.mkdtemp(prefix="decorval-fuzz-"))


def _settings(n):
    return settings(max_examples=n, deadline=None, database=None, derandomize=False,
                    suppress_health_check=list(HealthCheck))


def _outcome(reader: str, fn, *args):
    """Call ``fn``; count and return ``("ok", value)`` or ``("input", message)``; anything else fails."""
    try:
        v = fn(*args)
    except InputError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 4000, (reader, msg[:300])
        FUZZ_COUNTS[(reader, "refused")] += 1
        return "input", msg
    FUZZ_COUNTS[(reader, "accepted")] += 1
    return "ok", v


# --- suite files ---------------------------------------------------------------------------------

def toml_value(v) -> str:
    """``v`` as a TOML value (inline tables and arrays; strings as JSON-escaped basic strings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_doc(doc: dict) -> str:
    """A suite document as TOML: scalars first, then tables and arrays of tables."""
    lines = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for t in v:
                lines.append(f"[[{json.dumps(k)}]]")
                lines += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in t.items()]
    return "\n".join(lines) + "\n"


def base_suite() -> dict:
    return {
        "name": "fuzz", "spp": 8, "gt_pixels": 4, "pareto": ["specular.samples=8,16"],
        "envmaps": [{"name": "studio", "file": str(ENVMAPS / "studio.exr"), "rotation_deg": 10.0,
                     "lights": ["spot"]}],
        "lights": [{"name": "spot", "type": "spot", "position": [0.3, -0.2, 0.6], "target": [0.0, 0.0, 0.0],
                    "intensity": [2.0, 2.0, 2.0], "cutoff_angle": 25.0, "beam_width": 15.0},
                   {"name": "bulb", "type": "point", "position": [0.0, 0.5, 1.0], "intensity": [1.0, 1.0, 1.0]}],
        "materials": [{"name": "oak", "base_color": [0.45, 0.3, 0.18], "roughness": 0.45, "metallic": 0.0},
                      {"name": "steel", "base_color": [0.7, 0.7, 0.7], "roughness": 0.3, "metallic": 1.0,
                       "physical": {"conductor": "Cr"}}],
        "sweep": {"theta_deg": [0.0, 60.0, 85.0], "phi_deg": [0.0, 90.0]},
        "settings": {"specular": {"samples": 16, "lod_bias": 1.0}, "ldr": {"exposure_ev": 0.0}},
        "decors": [{"name": "tile", "procedural": "tile_grout", "resolution": 16, "seed": 3}],
        "images": {"decors": ["tile"], "envmaps": ["studio"], "views": ["grazing_80"], "width": 16, "spp": 8,
                   "table_size_m": [1.2, 0.7], "noise_target": 0.05},
        "gate": {"alpha": 0.01, "tolerance_pp": 0.005, "materials": {"oak": 0.01}},
    }


HOSTILE_NUMBERS = st.sampled_from([0, -1, 1, 2, 2 ** 24, 2 ** 31, 2 ** 63 - 1, -2 ** 63, 10 ** 30, 0.0, -0.0, 1e-300,
                                   1e300, 1.7976931348623157e308, float("inf"), float("-inf"), float("nan"), 89.9,
                                   89.99999, 90.0, 360.0, 1e6, 0.5, 0.1])
SCALARS = st.one_of(HOSTILE_NUMBERS, st.integers(), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                    st.text(max_size=20), st.sampled_from(["", "..", "../../x", "a/b", "Cr", "spot", "studio",
                                                           "x" * 300, "\x00", "a\nb", "<script>"]))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                        st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=8)


def _paths(obj, prefix=()):
    """Every path into ``obj`` (dict keys and list indices)."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


def _near(v):
    """Values of ``v``'s type around it: an accepted suite is drawn as often as a refused one."""
    if isinstance(v, bool):
        return st.booleans()
    if isinstance(v, int):
        return st.integers(min(0, 2 * v) - 2, 2 * abs(v) + 2)
    if isinstance(v, float):
        return st.floats(-0.5 * abs(v) - 0.1, 2.0 * abs(v) + 0.1)
    return st.just(v)


@st.composite
def suite_docs(draw):
    """The base suite with 1 to 4 edits: a value replaced, a key deleted or an unknown key added."""
    doc = base_suite()
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        action = draw(st.sampled_from(["near", "near", "replace", "replace", "delete", "add"]))
        if action == "near":  # a value of the same type near the original: legal or just beyond a bound
            parent[path[-1]] = draw(_near(parent[path[-1]]))
        elif action == "replace":
            parent[path[-1]] = draw(VALUES)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
    return doc


def _check_suite(suite) -> None:
    """What an accepted suite must hold (config/bounds.py)."""
    from validation.config import bounds as B
    assert 2 <= suite.spp <= B.MAX_SPP and 0 <= suite.gt_seed <= B.MAX_SEED
    assert all(0 <= t <= B.MAX_THETA_DEG for t in suite.theta_deg)
    assert all(abs(p) <= B.MAX_TURN_DEG for p in suite.phi_deg)
    for e in suite.envmaps:
        assert math.isfinite(e.rotation_deg)
        for light in e.lights:
            assert all(math.isfinite(x) and abs(x) <= B.MAX_COORD_M for x in light.position)
            assert light.position[2] >= B.MIN_LIGHT_Z_M
            assert all(0 <= i <= B.MAX_INTENSITY for i in light.intensity)
    for m in suite.materials:
        assert 0 <= m.roughness <= 1 and 0 <= m.metallic <= 1 and all(0 <= c <= 1 for c in m.base_color)
    for v in suite.settings.flat().values():
        assert not isinstance(v, float) or math.isfinite(v)
    assert len(suite.cases()) >= 1


def suite_property(doc: dict) -> None:
    from validation.config import load_suite
    p = WORK / "suite.toml"
    p.write_text(toml_doc(doc))
    kind, v = _outcome("suite", load_suite, p)
    if kind == "ok":
        _check_suite(v)


def suite_bytes_property(raw: bytes) -> None:
    from validation.config import load_suite
    p = WORK / "raw.toml"
    p.write_bytes(raw)
    _outcome("suite bytes", load_suite, p)


@_settings(EXAMPLES)
@given(suite_docs())
def test_fuzz_suite_documents(doc):
    suite_property(doc)


@_settings(EXAMPLES // 2)
@given(st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode),
                 suite_docs().map(lambda d: toml_doc(d).encode()).flatmap(
                     lambda b: st.integers(0, len(b)).map(lambda n: b[:n]))))
def test_fuzz_suite_bytes(raw):
    suite_bytes_property(raw)


# --- --set, --vary, --target ---------------------------------------------------------------------

KNOBS = st.sampled_from(["specular.samples", "specular.lod_bias", "dp.resolution", "dp.mip_levels", "lut.size",
                         "ldr.exposure_ev", "ldr.boost", "display.white", "sh.order", "dp.border", "lut.precision",
                         "nope", "", "specular."])
ARG_VALUES = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e400", "-0", "0", "1", "3", "256", "1e300", "true",
                                        "float16", "", " ", "0x10", "1_0", "2**31", "9" * 400]), st.text(max_size=12))


def cli_property(sets, varies, target) -> None:
    from realtime_model.settings import RealtimeSettings
    from validation.config.vary import apply_sets, check_combinations, parse_target, parse_vary
    kind, suite = _outcome("--set", apply_sets, _loaded_suite(), sets)
    if kind == "ok":
        for v in suite.settings.flat().values():
            assert not isinstance(v, float) or math.isfinite(v)
    kind, vary = _outcome("--vary", parse_vary, varies)
    if kind == "ok":
        kind, _ = _outcome("--vary combinations", check_combinations, RealtimeSettings(), vary)
    kind, t = _outcome("--target", parse_target, target)
    if kind == "ok":
        assert t and all(math.isfinite(limit) and limit >= 0 for _, limit, _ in t)


_SUITE = []


def _loaded_suite():
    """The base suite, loaded once (what ``--set`` is applied to)."""
    if not _SUITE:
        from validation.config import load_suite
        p = WORK / "base.toml"
        p.write_text(toml_doc(base_suite()))
        _SUITE.append(load_suite(p))
    return _SUITE[0]


TARGETS = st.one_of(st.builds(lambda m, v: f"{m}<={v}", st.sampled_from(["p95_rel_error", "mean_rel_error", "x"]),
                              st.one_of(ARG_VALUES, st.floats(0, 1).map(str))), st.text(max_size=30))


@_settings(EXAMPLES)
@given(st.lists(st.builds(lambda k, v: f"{k}={v}", KNOBS, ARG_VALUES), max_size=3),
       st.lists(st.builds(lambda k, vs: f"{k}={','.join(vs)}", KNOBS, st.lists(ARG_VALUES, max_size=4)), max_size=3),
       TARGETS)
def test_fuzz_set_vary_target(sets, varies, target):
    cli_property(sets, varies, target)


# --- env maps ------------------------------------------------------------------------------------

def _write_exr(path: Path, arrays: dict) -> None:
    import OpenEXR
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, arrays) as f:
        f.write(str(path))


@st.composite
def exr_files(draw):
    """EXR bytes: a map of random size, channels, pixel type and values, or such a file cut or corrupted."""
    h = draw(st.sampled_from([1, 2, 4, 5, 8]))
    w = draw(st.sampled_from([1, 2 * h, 2 * h + 1, h]))
    dtype = draw(st.sampled_from([np.float32, np.float16, np.uint32]))
    names = draw(st.sampled_from([("R", "G", "B"), ("Y",), ("R", "G", "B", "A"), ("R", "G"), ("X", "Y", "Z")]))
    special = draw(st.sampled_from([None, np.nan, np.inf, -np.inf, -1.0, 1e30, 0.0]))
    a = np.abs(np.asarray(draw(st.lists(st.floats(0, 100, width=32), min_size=h * w, max_size=h * w)),
                          np.float64)).reshape(h, w)
    arrays = {}
    for n in names:
        c = a.copy()
        if special is not None and dtype != np.uint32:
            c.flat[draw(st.integers(0, h * w - 1))] = special
        with np.errstate(over="ignore", invalid="ignore"):
            arrays[n] = c.astype(dtype)
    p = WORK / "gen.exr"
    _write_exr(p, arrays)
    raw = p.read_bytes()
    cut = draw(st.sampled_from([None, None, "cut", "flip"]))
    if cut == "cut":
        raw = raw[: draw(st.integers(0, len(raw)))]
    elif cut == "flip" and len(raw) > 8:
        i = draw(st.integers(4, len(raw) - 1))
        raw = raw[:i] + bytes([raw[i] ^ draw(st.integers(1, 255))]) + raw[i + 1:]
    return raw


def envmap_property(raw: bytes, clamp: bool) -> None:
    from validation.io.exr import read_envmap
    p = WORK / "env.exr"
    p.write_bytes(raw)
    kind, rgb = _outcome("env map", read_envmap, p, clamp)
    if kind == "ok":
        assert rgb.dtype == np.float32 and rgb.shape[1] == 2 * rgb.shape[0] and rgb.shape[2] == 3
        assert np.all(np.isfinite(rgb)) and np.all(rgb >= 0)


@_settings(EXAMPLES)
@given(exr_files(), st.booleans())
def test_fuzz_envmap_reader(raw, clamp):
    envmap_property(raw, clamp)


# --- decor map folders ---------------------------------------------------------------------------

@st.composite
def png_files(draw):
    """PNG bytes of a random mode and size, or such a file cut short, or random bytes."""
    from PIL import Image
    mode = draw(st.sampled_from(["L", "LA", "RGB", "RGBA", "P", "1", "I;16", "I", "F", "CMYK"]))
    size = (draw(st.integers(1, 6)), draw(st.integers(1, 6)))
    seed = draw(st.integers(0, 2 ** 16))
    rng = np.random.default_rng(seed)
    im = Image.new("RGB", size)
    im.putdata([tuple(int(x) for x in rng.integers(0, 256, 3)) for _ in range(size[0] * size[1])])
    try:
        im = im.convert(mode)
    except ValueError:
        pass
    buf = io.BytesIO()
    fmt = draw(st.sampled_from(["PNG", "PNG", "PNG", "JPEG", "BMP"]))
    try:
        im.save(buf, fmt)
    except (OSError, KeyError, ValueError):
        im.convert("RGB").save(buf, "PNG")
    raw = buf.getvalue()
    if draw(st.booleans()):
        raw = raw[: draw(st.integers(0, len(raw)))]
    return raw


def maps_property(files: dict) -> None:
    from validation.io.maps import load_maps
    d = Path(tempfile.mkdtemp(dir=WORK))
    for name, raw in files.items():
        (d / name).write_bytes(raw)
    kind, m = _outcome("decor maps", load_maps, d, "fuzz", (0.3, 0.3), {"roughness": 0.5, "metallic": 0.0,
                                                                         "base_color": (0.5, 0.5, 0.5)}, 0.001)
    if kind == "ok":
        for a in (m.base_color, m.roughness, m.metallic, m.normal):
            assert np.all(np.isfinite(a))
        assert np.all((m.roughness >= 0) & (m.roughness <= 1)) and np.all(m.normal[..., 2] > 0)
        assert np.allclose(np.linalg.norm(m.normal, axis=-1), 1.0, atol=1e-3)


@_settings(EXAMPLES)
@given(st.dictionaries(st.sampled_from(["base_color.png", "roughness.png", "metallic.png", "normal.png",
                                        "height.png", "roughness.exr", "normal.exr"]),
                       st.one_of(png_files(), exr_files(), st.binary(max_size=64)), min_size=1, max_size=3))
def test_fuzz_decor_map_reader(files):
    maps_property(files)


# --- results files -------------------------------------------------------------------------------

_RESULTS = []


def valid_results() -> dict:
    """The results of a small run (one material, two views, one image case), made once: a valid file to
    mutate."""
    if not _RESULTS:
        from validation.config import load_suite
        from validation.run.runner import run_suite
        doc = base_suite()
        doc.update(pareto=[], lights=[doc["lights"][1]], materials=[doc["materials"][0]],
                   sweep={"theta_deg": [30.0, 80.0]}, settings={})
        doc["envmaps"][0]["lights"] = ["bulb"]
        doc.pop("gate")
        p = WORK / "results-suite.toml"
        p.write_text(toml_doc(doc))
        run_suite(load_suite(p), WORK / "results-run", progress=None)
        _RESULTS.append(json.loads((WORK / "results-run" / "results.json").read_text()))
    return _RESULTS[0]


@st.composite
def results_docs(draw):
    """A valid run's results with 1 to 3 values changed (near the original, replaced by hostile JSON values)
    or removed."""
    import copy
    doc = copy.deepcopy(valid_results())
    json_values = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False,
                                                                                            allow_infinity=False),
                                         st.text(max_size=10)),
                               lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                               max_leaves=6)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        how = draw(st.sampled_from(["near", "near", "delete", "replace"]))
        if how == "near":
            parent[path[-1]] = draw(_near(parent[path[-1]]))
        elif how == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(json_values)
    return json.dumps(doc).encode()


def results_property(raw: bytes, gz: bool) -> None:
    import gzip
    from validation.records.results import read_results
    p = WORK / ("r.json.gz" if gz else "r.json")
    p.write_bytes(gzip.compress(raw) if gz else raw)
    kind, data = _outcome("results", read_results, p)
    if kind == "ok":
        assert isinstance(data, dict) and isinstance(data.get("cases"), list)


@_settings(EXAMPLES)
@given(st.one_of(results_docs(), st.binary(max_size=200), st.just(b"[" * 100000),
                 st.builds(lambda n: b'{"schema_version": 4, "x": ' + b"[" * n + b"]" * n + b"}",
                           st.integers(1, 200000))), st.booleans())
def test_fuzz_results_reader(raw, gz):
    results_property(raw, gz)


# --- the nightly campaign ------------------------------------------------------------------------

@pytest.mark.nightly
def test_fuzz_campaign():
    """Every reader at :data:`NIGHTLY_EXAMPLES` examples; prints the counts by reader and outcome."""
    FUZZ_COUNTS.clear()
    many = _settings(NIGHTLY_EXAMPLES)
    many(given(suite_docs())(suite_property))()
    many(given(st.binary(max_size=2000))(suite_bytes_property))()
    many(given(st.lists(st.builds(lambda k, v: f"{k}={v}", KNOBS, ARG_VALUES), max_size=3),
               st.lists(st.builds(lambda k, vs: f"{k}={','.join(vs)}", KNOBS, st.lists(ARG_VALUES, max_size=4)),
                        max_size=3), TARGETS)(cli_property))()
    many(given(exr_files(), st.booleans())(envmap_property))()
    many(given(st.dictionaries(st.sampled_from(["base_color.png", "roughness.png", "normal.png", "normal.exr"]),
                               st.one_of(png_files(), exr_files()), min_size=1, max_size=3))(maps_property))()
    many(given(results_docs(), st.booleans())(results_property))()
    print("\nfuzz examples by reader and outcome:")
    for (reader, outcome), n in sorted(FUZZ_COUNTS.items()):
        print(f"  {reader:20s} {outcome:9s} {n}")
    assert sum(FUZZ_COUNTS.values()) >= 6 * NIGHTLY_EXAMPLES

