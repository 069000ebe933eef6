"""Files and paths that are not what they seem, wherever decorval reads or writes one.

The suite file, env maps, decor map folders, results files (``report``, ``compare``, ``run --baseline``,
``baseline accept``), the output and GT cache paths, the environment variables decorval reads, and
user names that end up in file names or HTML.

Every probe here runs through :func:`_execute` (its ``run``), which is the campaign's single command plus:

- a memory watchdog: a process whose RSS passes :data:`MEM_LIMIT` (reading ``/dev/zero``, a gzip bomb, a
  decompression bomb) is killed and counted as ``hang`` ("reads without end");
- ``before`` steps (a first run, then a file damaged) for probes of resumed runs and GT caches;
- an ``internal`` outcome gets the innermost frame of its logged traceback (``decorval-error.log`` is
  removed so that it is not also counted as ``outside``);
- a write next to the probe's folder (``../``) or into ``/tmp`` under this probe's marker is ``outside``.
"""
from __future__ import annotations

import base64
import gzip
import io
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from functools import lru_cache
from pathlib import Path

import numpy as np

import campaign
from campaign import ENVMAPS, Probe, classify, command, probe_env  # noqa: F401
from kit import MAT, exr, results_finite, suite
from validation.records.results import SCHEMA_VERSION

CLS = "files"
#: RSS above which a probe's process is taken to read without end.
MEM_LIMIT = 3 << 30
ROOT = Path(__file__).resolve().parents[2]
IS_ROOT = os.geteuid() == 0
ENV_TOML = '[[envmaps]]\nname = "env"\nfile = "env.exr"\n'


# ----------------------------------------------------------------------------------------------- running

def _rss(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _spawn(argv, folder: Path, env: dict, timeout: float):
    """Run ``decorval ARGV`` in ``folder``; ``(rc or None, stdout, stderr, why)`` with the watchdog."""
    p = subprocess.Popen(command(argv, folder), cwd=folder, env=env, stdin=subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    t0, why = time.monotonic(), None
    while True:
        try:
            out, err = p.communicate(timeout=0.5)
            break
        except subprocess.TimeoutExpired:
            if _rss(p.pid) > MEM_LIMIT:
                why = f"reads without end: RSS over {MEM_LIMIT >> 30} GB after {time.monotonic() - t0:.0f} s, killed"
            elif time.monotonic() - t0 > timeout:
                why = f"no exit in {timeout:.0f} s"
            if why:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                out, err = p.communicate()
                return None, out.decode(errors="replace"), err.decode(errors="replace"), why
    return p.returncode, out.decode(errors="replace"), err.decode(errors="replace"), None


def _frame(log: Path) -> str:
    """``file:function`` of the innermost frame of the last traceback in ``log``."""
    try:
        text = log.read_text(errors="replace")
    except OSError:
        return ""
    frames = re.findall(r'File "([^"]+)", line (\d+), in (\S+)', text)
    if not frames:
        return ""
    ours = [f for f in frames if "/work/main/" in f[0] or "validation/" in f[0] or "realtime_model/" in f[0]]
    f = (ours or frames)[-1]
    return f" @ {f[0].replace(str(ROOT) + '/', '')}:{f[1]}:{f[2]}"


#: The ids of every probe of the campaign (their folders lie side by side).
PROBE_IDS: set = set()


def _execute(probe: Probe, folder: Path, env: dict, before=None):
    base = folder.parent
    around = {p.name for p in base.iterdir()}
    marker = f"ESCAPED-{probe.id}"
    for step in before or ():
        step(folder, env)
    try:
        rc, out, err, why = _spawn(probe.argv, folder, env, probe.timeout)
    except (OSError, ValueError) as exc:  # an argv the OS cannot pass (no shell could either)
        return "wrong", f"probe could not start: {exc}"
    proc = subprocess.CompletedProcess(command(probe.argv, folder), rc, out, err)
    if why is not None:
        outcome, detail = "hang", why + (f": {err.strip().splitlines()[-1][:200]}" if err.strip() else "")
    else:
        outcome, detail = classify(probe, folder, rc, err, proc)
    if outcome == "internal":
        for log in (folder / "decorval-error.log", folder / "out" / "error.log",
                    folder / "home" / ".cache" / "decorval" / "error.log"):
            if log.is_file():
                detail += _frame(log)
        (folder / "decorval-error.log").unlink(missing_ok=True)
    if outcome == "traceback":
        m = re.findall(r'File "([^"]+)", line (\d+), in (\S+)', err)
        if m:
            detail += f" @ {m[-1][0].replace(str(ROOT) + '/', '')}:{m[-1][1]}:{m[-1][2]}"
    # (other probes' folders appear beside this one when the campaign runs them in parallel)
    new = sorted({p.name for p in base.iterdir()} - around - {folder.name} - PROBE_IDS - campaign.ALL_IDS)
    escaped = [str(p) for p in Path("/tmp").glob(f"*{marker}*")]
    if new or escaped:
        for p in escaped:
            shutil.rmtree(p, ignore_errors=True) if os.path.isdir(p) and not os.path.islink(p) else os.unlink(p)
        return "outside", f"wrote {', '.join((new + escaped)[:3])} (outside the probe's folder)"
    return outcome, detail


def P(pid, argv, files=None, expect="exit2", timeout=60.0, check=None, env=None, before=None, cls=CLS) -> Probe:
    probe = Probe(pid, cls, list(argv), dict(files or {}), dict(env or {}), expect, timeout, check)
    PROBE_IDS.add(pid)
    probe.run = lambda folder, env_: _execute(probe, folder, env_, before)
    return probe


def R(pid, text=None, files=None, args=(), expect="exit2", env_map=True, **kw) -> Probe:
    """``decorval run s.toml --out out --quiet ARGS`` on the suite ``text`` (default: the kit's tiny suite)."""
    fs = {"env.exr": exr()} if env_map else {}
    fs["s.toml"] = suite() if text is None else text
    fs.update(files or {})
    return P(pid, ["run", "s.toml", "--out", "out", "--quiet", *args], fs, expect, **kw)


# ----------------------------------------------------------------------------------------------- checks

def one_line(folder, proc):
    errs = [ln for ln in proc.stderr.splitlines() if ln.startswith("decorval: error:")]
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    if len(errs) != 1 or len(lines) > 3:
        return f"exit 2 without one error line: {lines[-3:]}"
    return None


def finite(folder, proc):
    bad = results_finite(folder, proc)
    if bad:
        return bad
    data = json.loads((folder / "out" / "results.json").read_text())
    if data.get("non_finite"):
        return f"non_finite: {data['non_finite'][:3]}"
    return None


def either(check=finite):
    """Exit 2 with one line, or a run whose ``check`` holds."""
    def c(folder, proc):
        return one_line(folder, proc) if proc.returncode == 2 else (check(folder, proc) if check else None)
    return c


def all_of(*checks):
    def c(folder, proc):
        for ch in checks:
            bad = ch(folder, proc) if ch else None
            if bad:
                return bad
        return None
    return c


def html_escaped(raw: str, pages=("out/report.html", "out/compare.html")):
    """The raw text (HTML) does not appear unescaped in the written pages."""
    def c(folder, proc):
        for rel in pages:
            p = folder / rel
            if p.is_file() and raw in p.read_text(errors="replace"):
                return f"{rel} holds {raw[:40]!r} unescaped"
        return None
    return c


def no_control_chars(folder, proc):
    if "\x1b" in proc.stderr:
        return "stderr holds a raw ESC (terminal control sequence from a name)"
    return None


def in_report(text: bytes, page="out/report.html"):
    """A check: the report exists and says ``text``."""
    def c(folder, proc):
        p = folder / page
        if not p.is_file() or text.decode() not in p.read_text(errors="replace"):
            return f"{page} does not say {text.decode()!r}"
        return None
    return c


def not_in_report(secret: bytes, page="out/report.html"):
    def c(folder, proc):
        p = folder / page
        if p.is_file() and base64.b64encode(secret).decode()[:40] in p.read_text(errors="replace"):
            return f"{page} embeds the bytes of a file outside the results' directory"
        return None
    return c


def maps_equal(good: str, bad: str, keys=("base_color", "roughness", "metallic", "normal"), tol=0.02):
    """The decor maps of folder ``bad`` read as those of ``good`` (a silent misreading otherwise)."""
    def c(folder, proc):
        if proc.returncode == 2:
            return one_line(folder, proc)
        code = ("import sys, json, numpy as np\nfrom validation.io.maps import load_maps\n"
                "u = {'base_color': (0.5, 0.5, 0.5), 'roughness': 0.5, 'metallic': 0.0}\n"
                f"a = load_maps({str(folder / good)!r}, 'a', (0.3, 0.3), u)\n"
                f"b = load_maps({str(folder / bad)!r}, 'b', (0.3, 0.3), u)\n"
                "out = {}\n"
                f"for k in {tuple(keys)!r}:\n"
                "    x, y = np.asarray(getattr(a, k), float), np.asarray(getattr(b, k), float)\n"
                "    out[k] = float(np.nanmax(np.abs(x - y))) if x.shape == y.shape and np.isfinite(y).all() else 9.0\n"
                "print(json.dumps(out))\n")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
        if r.returncode:
            return f"maps could not be compared: {r.stderr.strip().splitlines()[-1:] }"
        d = json.loads(r.stdout)
        bad_keys = {k: round(v, 3) for k, v in d.items() if v > tol}
        return f"maps read differently from the same picture in a plain mode: {bad_keys}" if bad_keys else None
    return c


# ----------------------------------------------------------------------------------------------- file makers

def fifo(p: Path):
    os.mkfifo(p)


def mkdir(p: Path):
    p.mkdir(parents=True, exist_ok=True)


def link(target: str):
    def w(p: Path):
        os.symlink(target, p)
    return w


def loop(p: Path):
    os.symlink(p.name + ".other", p)
    os.symlink(p.name, p.with_name(p.name + ".other"))


def no_read(content):
    def w(p: Path):
        content(p) if callable(content) else (p.write_bytes(content) if isinstance(content, bytes)
                                               else p.write_text(content))
        os.chmod(p, 0)
    return w


def sparse(n: int):
    def w(p: Path):
        with open(p, "wb") as f:
            f.truncate(n)
    return w


def big_text(head: str, n: int):
    def w(p: Path):
        with open(p, "w") as f:
            f.write(head)
            chunk = "#" + "x" * (1 << 20) + "\n"
            for _ in range(n // len(chunk)):
                f.write(chunk)
    return w


def rng_bytes(n: int, seed: int = 0, prefix: bytes = b"") -> bytes:
    return prefix + np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()


def exr_bytes(rgb=None, h=8, w=16, value=1.0) -> bytes:
    d = tempfile.mkdtemp()
    try:
        p = Path(d) / "x.exr"
        exr(rgb, h, w, value)(p)
        return p.read_bytes()
    finally:
        shutil.rmtree(d)


def exr_file(channels: dict, header: dict | None = None):
    """An EXR written by the OpenEXR module with these channels (name -> array) and header."""
    def w(p: Path):
        import OpenEXR
        with OpenEXR.File(dict(header or {}), {k: np.ascontiguousarray(v) for k, v in channels.items()}) as f:
            f.write(str(p))
    return w


def exr_parts(*arrays):
    def w(p: Path):
        import OpenEXR
        parts = [OpenEXR.Part({}, {"RGB": np.ascontiguousarray(a, np.float32)}, f"part{i}") for i, a in enumerate(arrays)]
        with OpenEXR.File(parts) as f:
            f.write(str(p))
    return w


def exr_tiled(rgb, mode="ONE_LEVEL"):
    def w(p: Path):
        import OpenEXR
        t = OpenEXR.TileDescription()
        t.xSize, t.ySize, t.mode = 4, 4, getattr(OpenEXR, mode)
        with OpenEXR.File({"type": OpenEXR.tiledimage, "tiles": t}, {"RGB": np.ascontiguousarray(rgb, np.float32)}) as f:
            f.write(str(p))
    return w


def _attr(name: str, typ: str, value: bytes) -> bytes:
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(value)) + value


def raw_exr(width=16, height=8, xmin=0, ymin=0, channels=(("B", 2), ("G", 2), ("R", 2)), value=1.0,
            write_data=True, box=None, extra_attrs=b"", version=2) -> bytes:
    """A scanline, uncompressed EXR made by hand: any data window (``box`` = raw xmin, ymin, xmax, ymax),
    channel types (0 UINT, 1 HALF, 2 FLOAT), optionally with no pixel data at all (a header's claims only)."""
    chl = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", t, 0, 1, 1) for n, t in channels) + b"\0"
    box = box or (xmin, ymin, xmin + width - 1, ymin + height - 1)
    head = (b"\x76\x2f\x31\x01" + struct.pack("<i", version)
            + _attr("channels", "chlist", chl) + _attr("compression", "compression", b"\0")
            + _attr("dataWindow", "box2i", struct.pack("<4i", *box))
            + _attr("displayWindow", "box2i", struct.pack("<4i", *box))
            + _attr("lineOrder", "lineOrder", b"\0") + _attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
            + _attr("screenWindowCenter", "v2f", struct.pack("<2f", 0, 0))
            + _attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + extra_attrs + b"\0")
    rows = max(0, box[3] - box[1] + 1)
    cols = max(0, box[2] - box[0] + 1)
    if not write_data:
        return head + struct.pack(f"<{min(rows, 1 << 16)}Q", *([0] * min(rows, 1 << 16)))
    size = {0: 4, 1: 2, 2: 4}
    one = {0: struct.pack("<I", int(value)), 1: np.float16(value).tobytes(), 2: struct.pack("<f", value)}
    line = b"".join(one[t] * cols for _, t in sorted(channels))
    start = len(head) + 8 * rows
    chunk = 8 + len(line)
    table = struct.pack(f"<{rows}Q", *[start + i * chunk for i in range(rows)])
    data = b"".join(struct.pack("<ii", box[1] + i, len(line)) + line for i in range(rows))
    assert all(size[t] for _, t in channels)
    return head + table + data


def png(a, mode=None, **save) -> bytes:
    from PIL import Image
    im = Image.fromarray(np.ascontiguousarray(a))
    if mode == "P":
        im = im.convert("P", palette=Image.Palette.ADAPTIVE, colors=16)
    elif mode:
        im = im.convert(mode)
    buf = io.BytesIO()
    im.save(buf, format=save.pop("format", "PNG"), **save)
    return buf.getvalue()


def png_file(a, mode=None, **save):
    def w(p: Path):
        p.write_bytes(png(a, mode, **save))
    return w


def png16_rgb(a16) -> bytes:
    """A 16-bit-per-channel RGB PNG, written by hand (Pillow cannot write one)."""
    a16 = np.asarray(a16, ">u2")
    h, w = a16.shape[:2]
    raw = b"".join(b"\0" + a16[i].tobytes() for i in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def png_bomb(w: int, h: int) -> bytes:
    """A grey 8-bit PNG of w x h zeros, compressed to almost nothing (written by hand, streaming)."""
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    z = zlib.compressobj(9)
    row = b"\0" * (w + 1)
    parts = [z.compress(row) for _ in range(h)] + [z.flush()]
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", b"".join(parts)) + chunk(b"IEND", b""))


def gzip_bomb(n: int):
    def w(p: Path):
        with gzip.open(p, "wb", compresslevel=9) as f:
            block = b" " * (1 << 24)
            for _ in range(n // len(block)):
                f.write(block)
    return w


def toml_str(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)


# ----------------------------------------------------------------------------------------------- suites

def img_suite(decor="d", maps="maps", env="env", more="", top="", envmap=None, mat=MAT):
    """A tiny suite with one image case of a decor of maps (8 px wide, 4 spp)."""
    envmap = envmap or f'[[envmaps]]\nname = {toml_str(env)}\nfile = "env.exr"\n'
    extra = (f'[[decors]]\nname = {toml_str(decor)}\nmaps = {toml_str(maps)}\nroughness = 0.5\nmetallic = 0.0\n'
             f'{more}\n[images]\ndecors = [{toml_str(decor)}]\nenvmaps = [{toml_str(env)}]\n'
             'views = ["top_light_down"]\nwidth = 8\nspp = 4\n')
    return suite(top=top, envmap=envmap, materials=mat, extra=extra)


def maps_probe(pid, maps: dict, expect="exit2", check=None, more="", timeout=90.0, **kw):
    """A decor map folder ``maps/`` of these files (name -> content) in the image suite."""
    files = {f"maps/{k}": v for k, v in maps.items()}
    if not maps:
        files["maps"] = mkdir
    return R(pid, img_suite(more=more), files, expect=expect, check=check, timeout=timeout, **kw)


GREY = np.full((8, 8, 3), 160, np.uint8)


@lru_cache(maxsize=None)
def base_run() -> Path:
    """A finished run of the image suite (one angle case, one image case), made once per campaign."""
    d = Path(tempfile.mkdtemp(prefix="decorval-adv-files-base-"))
    (d / "maps").mkdir()
    (d / "maps" / "base_color.png").write_bytes(png(GREY))
    exr()(d / "env.exr")
    (d / "s.toml").write_text(img_suite())
    (d / "home").mkdir()
    r = subprocess.run(command(["run", "s.toml", "--out", "out", "--quiet"], d), cwd=d, env=probe_env(d),
                       capture_output=True, text=True, timeout=600)
    if r.returncode not in (0, 1) or not (d / "out" / "results.json").is_file():
        raise RuntimeError(f"the base run failed: {r.stderr[-500:]}")
    return d / "out"


def base_data() -> dict:
    return json.loads((base_run() / "results.json").read_text())


def results_file(mutate=None, raw=None, images=True, gz=False):
    """A writer of ``results.json`` (the base run's, changed by ``mutate(data)`` or replaced by ``raw``
    bytes), with the base run's images beside it."""
    def w(p: Path):
        if images:
            shutil.copytree(base_run() / "images", p.parent / "images", dirs_exist_ok=True)
        if raw is not None:
            b = raw if isinstance(raw, bytes) else raw.encode()
        else:
            data = base_data()
            if mutate:
                data = mutate(data) or data
            b = json.dumps(data).encode()
        p.write_bytes(gzip.compress(b) if gz else b)
    return w


def setk(path: str, value):
    """A mutation setting ``path`` (``a.b[0].c``) of the results to ``value`` (or deleting it: ``DEL``)."""
    keys = [int(k) if k.isdigit() else k for k in re.findall(r"[^.\[\]]+", path)]

    def m(d):
        x = d
        for k in keys[:-1]:
            x = x[k]
        if value is DEL:
            del x[keys[-1]]
        else:
            x[keys[-1]] = value(x[keys[-1]]) if callable(value) else value
        return d
    return m


DEL = object()


def report(pid, writer, expect="exit2", extra=None, args=(), **kw):
    files = {"out/results.json": writer, **(extra or {})}
    return P(pid, ["report", "out/results.json", *args], files, expect, **kw)


def compare(pid, base_writer=None, cur_writer=None, args=(), expect="exit2", extra=None, **kw):
    files = {"base/results.json": base_writer or results_file(), "out/results.json": cur_writer or results_file(),
             **(extra or {})}
    return P(pid, ["compare", "base", "out", *args], files, expect, **kw)


def wrong_type(v):
    """A value of another JSON type than ``v``."""
    if isinstance(v, bool):
        return "yes"
    if isinstance(v, (int, float)):
        return "12"
    if isinstance(v, str):
        return 12
    if isinstance(v, list):
        return {"x": 1}
    if isinstance(v, dict):
        return [1, 2]
    return {"x": None}


# ----------------------------------------------------------------------------------------------- probes

PROBES: list = []
add = PROBES.append

# --- the suite file -------------------------------------------------------------------------------------
LEGAL = suite()
add(R("files-suite-latin1", suite(top="# caf\u00e9 cr\u00e8me\n").encode("latin-1")))
add(R("files-suite-latin1-in-name", LEGAL.replace('name = "adv"', 'name = "adv\u00e9"').encode("latin-1")))
add(R("files-suite-utf16-bom", LEGAL.encode("utf-16")))
add(R("files-suite-utf16le-nobom", LEGAL.encode("utf-16-le")))
add(R("files-suite-utf8-bom", b"\xef\xbb\xbf" + LEGAL.encode(), expect={0, 2}, check=either()))  # a BOM is harmless
add(R("files-suite-binary-garbage", rng_bytes(4096, 1)))
add(R("files-suite-gzip", gzip.compress(LEGAL.encode())))
add(R("files-suite-empty", b""))
add(R("files-suite-whitespace-only", "\n\n   \n\t\n"))
add(R("files-suite-directory", mkdir))
add(R("files-suite-fifo", fifo, timeout=30))
add(R("files-suite-dev-zero", link("/dev/zero"), timeout=30))
add(R("files-suite-dev-urandom", link("/dev/urandom"), timeout=30))
add(R("files-suite-dev-null", link("/dev/null"), timeout=30))
add(R("files-suite-proc-mem-eio", link("/proc/self/mem"), timeout=30))
add(R("files-suite-symlink-loop", loop))
add(R("files-suite-symlink-dangling", link("nowhere.toml")))
add(R("files-suite-chmod-000", no_read(LEGAL), expect="ok" if IS_ROOT else "exit2",
      check=finite if IS_ROOT else None))
add(R("files-suite-sparse-200mb-nul", sparse(200 << 20), timeout=60))
add(R("files-suite-200mb-comment-garbage", big_text("][ not toml\n", 200 << 20), timeout=90))
add(R("files-suite-nul-in-string", LEGAL.replace('name = "adv"', 'name = "ad\0v"')))
add(R("files-suite-nul-in-comment", LEGAL + "# a \0 comment\n"))
add(P("files-suite-trailing-slash", ["run", "s.toml/", "--out", "out", "--quiet"], {"s.toml": LEGAL, "env.exr": exr()},
      expect={0, 1, 2}, check=either()))  # pathlib drops the slash; either reading is defensible
add(P("files-suite-under-regular-file", ["run", "f.txt/s.toml", "--out", "out", "--quiet"],
      {"f.txt": "plain", "env.exr": exr()}))
add(P("files-suite-name-too-long", ["run", "x" * 300 + ".toml", "--out", "out", "--quiet"], {"env.exr": exr()}))
add(P("files-suite-path-4k-deep", ["run", "/".join(["d"] * 2100) + "/s.toml", "--out", "out", "--quiet"],
      {"env.exr": exr()}))
add(P("files-suite-symlink-to-legal-elsewhere", ["run", "link.toml", "--out", "out", "--quiet"],
      {"real/s.toml": LEGAL, "real/env.exr": exr(), "link.toml": link("real/s.toml")}, expect={0, 1, 2},
      check=either()))  # relative to the link or to its target: either, told in one line
add(P("files-sweep-suite-fifo", ["sweep", "s.toml", "--vary", "specular.samples=8,16", "--out", "out"],
      {"s.toml": fifo, "env.exr": exr()}, timeout=30))
add(P("files-decompose-suite-directory", ["decompose", "s.toml", "--material", "oak", "--envmap", "env",
                                          "--theta", "30"], {"s.toml": mkdir}))
add(P("files-decompose-suite-latin1", ["decompose", "s.toml", "--material", "oak", "--envmap", "env",
                                       "--theta", "30"], {"s.toml": suite(top="# \u00e9\n").encode("latin-1"),
                                                          "env.exr": exr()}))

# --- env maps ---------------------------------------------------------------------------------------------
def env_probe(pid, content, expect="exit2", clamp=None, name="env.exr", **kw):
    em = f'[[envmaps]]\nname = "env"\nfile = {toml_str(name)}\n' + (
        f"clamp_bad_pixels = {'true' if clamp else 'false'}\n" if clamp is not None else "")
    files = {name: content} if content is not None else {}
    return R(pid, suite(envmap=em), files, expect=expect, env_map=False, **kw)


GOOD = np.ones((8, 16), np.float32)
add(env_probe("files-envmap-fifo", fifo, timeout=30))
add(env_probe("files-envmap-directory", mkdir))
add(env_probe("files-envmap-dev-zero", link("/dev/zero"), timeout=30))
add(env_probe("files-envmap-dev-urandom", link("/dev/urandom"), timeout=30))
add(env_probe("files-envmap-proc-mem-eio", link("/proc/self/mem"), timeout=30))
add(env_probe("files-envmap-proc-status", link("/proc/self/status"), timeout=30))
add(env_probe("files-envmap-symlink-loop", loop))
add(env_probe("files-envmap-symlink-dangling", link("nowhere.exr")))
add(env_probe("files-envmap-chmod-000", no_read(exr()), expect="ok" if IS_ROOT else "exit2",
              check=finite if IS_ROOT else None))
add(env_probe("files-envmap-empty", b""))
add(env_probe("files-envmap-magic-only", b"\x76\x2f\x31\x01"))
add(env_probe("files-envmap-magic-random", rng_bytes(4096, 2, b"\x76\x2f\x31\x01")))
add(env_probe("files-envmap-truncated-half", lambda p: p.write_bytes(exr_bytes()[: len(exr_bytes()) // 2])))
add(env_probe("files-envmap-truncated-last-byte", lambda p: p.write_bytes(exr_bytes()[:-1])))
add(env_probe("files-envmap-header-only", raw_exr(write_data=False)[:-8 * 8]))
add(env_probe("files-envmap-offsets-zero", raw_exr(write_data=False)))
add(env_probe("files-envmap-sparse-200mb-magic", lambda p: (p.write_bytes(b"\x76\x2f\x31\x01"),
                                                           os.truncate(p, 200 << 20)), timeout=60))
add(env_probe("files-envmap-half", exr_file({k: GOOD.astype(np.float16) for k in "RGB"}), expect="ok", check=finite))
add(env_probe("files-envmap-uint", exr_file({k: GOOD.astype(np.uint32) for k in "RGB"}), expect={0, 1, 2},
              check=either()))
add(env_probe("files-envmap-uint-huge", exr_file({k: np.full((8, 16), 4_000_000_000, np.uint32) for k in "RGB"}),
              expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-mixed-types", exr_file({"R": GOOD.astype(np.uint32), "G": GOOD.astype(np.float16),
                                                    "B": GOOD})))
add(env_probe("files-envmap-rg-only", exr_file({"R": GOOD, "G": GOOD})))
add(env_probe("files-envmap-y-only", exr_file({"Y": GOOD})))
add(env_probe("files-envmap-ya", exr_file({"Y": GOOD, "A": GOOD})))
add(env_probe("files-envmap-rgba", exr_file({k: GOOD for k in "RGBA"}), expect="ok", check=finite))  # A = 1
add(env_probe("files-envmap-rgba-varying-alpha", exr_file({**{k: GOOD for k in "RGB"},
                                                           "A": np.linspace(0, 1, 128, dtype=np.float32).reshape(8, 16)})))
add(env_probe("files-envmap-extra-layer", exr_file({**{k: GOOD for k in "RGB"}, **{f"diffuse.{k}": GOOD for k in "RGB"}})))
add(env_probe("files-envmap-layer-only", exr_file({f"diffuse.{k}": GOOD for k in "RGB"})))
add(env_probe("files-envmap-lowercase-rgb", exr_file({k: GOOD for k in "rgb"})))
add(env_probe("files-envmap-tiled", exr_tiled(np.ones((8, 16, 3))), expect="ok", check=finite))
add(env_probe("files-envmap-tiled-mipmap", exr_tiled(np.ones((8, 16, 3)), "MIPMAP_LEVELS"), expect={0, 1, 2},
              check=either()))
add(env_probe("files-envmap-multipart", exr_parts(np.ones((8, 16, 3)), np.zeros((8, 16, 3))), expect={0, 1, 2},
              check=either()))
add(env_probe("files-envmap-deep-flag", raw_exr(version=2 | 0x800)))
add(env_probe("files-envmap-huge-window-1e9x1", raw_exr(box=(0, 0, 999_999_999, 0), write_data=False), timeout=60))
add(env_probe("files-envmap-huge-window-2to1", raw_exr(box=(0, 0, 131071, 65535), write_data=False), timeout=60))
add(env_probe("files-envmap-inverted-window", raw_exr(box=(15, 7, 0, 0), write_data=False)))
add(env_probe("files-envmap-negative-window", raw_exr(xmin=-8, ymin=-4), expect="ok", check=finite))
add(env_probe("files-envmap-raw-float-legal", raw_exr(channels=(("B", 2), ("G", 2), ("R", 2))), expect="ok",
              check=finite))
add(env_probe("files-envmap-1x1", exr(h=1, w=1)))
add(env_probe("files-envmap-8x4-smallest", exr(h=4, w=8), expect="ok", check=finite))
add(env_probe("files-envmap-not-2to1", exr(h=4, w=16)))
add(env_probe("files-envmap-tall", exr(h=16, w=8)))


def _with(v, where=(3, 5)):
    a = np.ones((8, 16, 3), np.float32)
    a[where] = v
    return exr(a)


for tag, v in (("nan", np.nan), ("inf", np.inf), ("neg-inf", -np.inf), ("negative", -1.0)):
    add(env_probe(f"files-envmap-{tag}-pixel", _with(v), clamp=False))
    add(env_probe(f"files-envmap-{tag}-pixel-clamped", _with(v), clamp=True, expect="ok", check=finite))
add(env_probe("files-envmap-all-nan-clamped", exr(value=np.nan), clamp=True, expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-all-zero", exr(value=0.0), expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-float-max", exr(value=3.0e38), expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-one-float-max-texel", _with(3.0e38), expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-denormal", exr(value=1e-42), expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-chroma-degenerate", exr_file({"RGB": np.ones((8, 16, 3), np.float32)},
                                                        {"chromaticities": (0.0,) * 8})))
add(env_probe("files-envmap-chroma-nan", exr_file({"RGB": np.ones((8, 16, 3), np.float32)},
                                                 {"chromaticities": (float("nan"),) * 8})))
add(env_probe("files-envmap-png-renamed", png(np.full((8, 16, 3), 100, np.uint8))))
add(env_probe("files-envmap-jpeg-renamed", png(np.full((8, 16, 3), 100, np.uint8), format="JPEG")))
add(env_probe("files-envmap-radiance-hdr-renamed", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 16\n"
              + b"\x80\x80\x80\x81" * 128))
add(env_probe("files-envmap-radiance-hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 16\n"
              + b"\x80\x80\x80\x81" * 128, name="env.hdr"))
add(env_probe("files-envmap-exr-named-hdr", exr(), name="env.hdr", expect={0, 1, 2}, check=either()))
add(env_probe("files-envmap-toml-renamed", LEGAL))
add(env_probe("files-envmap-path-nul", None, name="env\0.exr"))
add(env_probe("files-envmap-name-too-long", None, name="e" * 300 + ".exr"))
add(env_probe("files-envmap-path-too-long", None, name="/".join(["d"] * 2100) + "/env.exr"))
add(env_probe("files-envmap-trailing-slash", exr(), name="env.exr/", expect={0, 1, 2}, check=either()))
add(P("files-sh-fifo", ["sh", "env.exr"], {"env.exr": fifo}, timeout=30))
add(P("files-sh-symlink-loop", ["sh", "env.exr"], {"env.exr": loop}))
add(P("files-sh-truncated", ["sh", "env.exr"], {"env.exr": lambda p: p.write_bytes(exr_bytes()[:200])}))
add(P("files-sh-huge-window", ["sh", "env.exr"], {"env.exr": raw_exr(box=(0, 0, 999_999_999, 0), write_data=False)},
      timeout=60))
add(P("files-sh-chroma-degenerate", ["sh", "env.exr"],
      {"env.exr": exr_file({"RGB": np.ones((8, 16, 3), np.float32)}, {"chromaticities": (0.0,) * 8})}))

# --- decor map folders -------------------------------------------------------------------------------------
add(maps_probe("files-maps-control-rgb-png", {"base_color.png": png(GREY)}, expect="ok", check=finite))
for stem in ("base_color.png", "normal.png", "roughness.png"):
    s = stem.split(".")[0]
    add(maps_probe(f"files-maps-{s}-directory", {stem: mkdir, "metallic.png": png(GREY[..., 0])}))
    add(maps_probe(f"files-maps-{s}-fifo", {stem: fifo, "metallic.png": png(GREY[..., 0])}, timeout=30))
    add(maps_probe(f"files-maps-{s}-symlink-loop", {stem: loop, "metallic.png": png(GREY[..., 0])}))
add(maps_probe("files-maps-base_color-dev-zero", {"base_color.png": link("/dev/zero")}, timeout=30))
add(maps_probe("files-maps-base_color-proc-mem-eio", {"base_color.png": link("/proc/self/mem")}, timeout=30))
add(maps_probe("files-maps-extra-file-eio", {"base_color.png": png(GREY), "notes.bin": link("/proc/self/mem")},
               expect="ok", check=finite, timeout=60))
add(maps_probe("files-maps-extra-file-fifo", {"base_color.png": png(GREY), "notes.fifo": fifo}, expect="ok",
               check=finite, timeout=30))
add(maps_probe("files-maps-empty-folder", {}))
add(R("files-maps-folder-is-file", img_suite(), {"maps": "not a folder"}))
add(R("files-maps-folder-fifo", img_suite(), {"maps": fifo}, timeout=30))
add(R("files-maps-folder-symlink-loop", img_suite(), {"maps": loop}))
add(R("files-maps-folder-name-too-long", img_suite(maps="m" * 300)))
add(maps_probe("files-maps-png-16bit-gray", {"base_color.png": png(np.full((8, 8), 40000, np.uint16)),
                                             "good/base_color.png": png(np.full((8, 8), 156, np.uint8))},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps"))))
add(maps_probe("files-maps-png-16bit-rgb", {"base_color.png": png16_rgb(np.full((8, 8, 3), 40000)),
                                            "good/base_color.png": png(np.full((8, 8, 3), 156, np.uint8))},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps"))))
add(maps_probe("files-maps-png-palette", {"base_color.png": png(np.full((8, 8, 3), (200, 100, 50), np.uint8), "P"),
                                          "good/base_color.png": png(np.full((8, 8, 3), (200, 100, 50), np.uint8))},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps")), cls="silent"))
add(maps_probe("files-maps-png-gray-alpha-LA", {"base_color.png": png(np.full((8, 8, 3), 150, np.uint8), "LA"),
                                                "good/base_color.png": png(np.full((8, 8, 3), 150, np.uint8), "L")},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps"))))
add(maps_probe("files-maps-png-I16-roughness", {"base_color.png": png(GREY),
                                                "roughness.png": png(np.full((8, 8), 32768, np.uint16)),
                                                "good/base_color.png": png(GREY),
                                                "good/roughness.png": png(np.full((8, 8), 128, np.uint8))},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps"))))
add(maps_probe("files-maps-png-1bit-roughness", {"base_color.png": png(GREY),
                                                 "roughness.png": png(np.full((8, 8), 255, np.uint8), "1"),
                                                 "good/base_color.png": png(GREY),
                                                 "good/roughness.png": png(np.full((8, 8), 255, np.uint8))},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps")), cls="silent"))
add(maps_probe("files-maps-png-rgba", {"base_color.png": png(np.full((8, 8, 4), 160, np.uint8)),
                                       "good/base_color.png": png(GREY)},
               expect={0, 1, 2}, check=all_of(finite, maps_equal("maps/good", "maps"))))
add(maps_probe("files-maps-cmyk-jpeg-renamed", {"base_color.png": png(np.full((8, 8, 3), (200, 100, 50), np.uint8),
                                                                    "CMYK", format="JPEG", quality=100),
                                                "good/base_color.png": png(np.full((8, 8, 3), (200, 100, 50), np.uint8))},
               expect={0, 1, 2}, check=either(all_of(finite, maps_equal("maps/good", "maps", tol=0.05))), cls="silent"))
add(maps_probe("files-maps-exr-renamed-png", {"base_color.png": exr(np.full((8, 8, 3), 0.5, np.float32))}))
add(maps_probe("files-maps-truncated-png", {"base_color.png": png(GREY)[:60]}))
add(maps_probe("files-maps-garbage-png", {"base_color.png": rng_bytes(2048, 3, b"\x89PNG\r\n\x1a\n")}))
add(maps_probe("files-maps-empty-png", {"base_color.png": b""}))
add(maps_probe("files-maps-text-png", {"base_color.png": "not a picture\n"}))
add(maps_probe("files-maps-png-bomb-30000", {"base_color.png": png_bomb(30000, 30000)}, timeout=90))
add(maps_probe("files-maps-png-bomb-9000", {"base_color.png": png_bomb(9000, 9000)}, timeout=120,
               expect={0, 1, 2}, check=either()))
add(maps_probe("files-maps-different-sizes", {"base_color.png": png(GREY), "roughness.png": png(GREY[:4, :4, 0])}))
add(maps_probe("files-maps-1x1", {"base_color.png": png(GREY[:1, :1]), "normal.png": png(
    np.full((1, 1, 3), (128, 128, 255), np.uint8))}, expect="ok", check=finite))
add(maps_probe("files-maps-1x1-height", {"height.png": png(GREY[:1, :1, 0])},
               more="height_scale_m = 0.001\nbase_color = [0.5, 0.5, 0.5]\n",
               expect="ok", check=finite))
add(maps_probe("files-maps-height-no-scale", {"height.png": png(GREY[..., 0])}))
for tag, c in (("zeros", (0, 0, 0)), ("pointing-down", (128, 128, 0)), ("grey-128", (128, 128, 128))):
    add(maps_probe(f"files-maps-normal-{tag}", {"base_color.png": png(GREY),
                                                "normal.png": png(np.full((8, 8, 3), c, np.uint8))}))
add(maps_probe("files-maps-normal-non-normalized", {"base_color.png": png(GREY),  # (1, 1, 1): renormalised
                                                   "normal.png": png(np.full((8, 8, 3), 255, np.uint8))},
               expect={0, 1, 2}, check=either()))
add(maps_probe("files-maps-normal-exr-zero-vector", {"base_color.png": png(GREY),
                                                     "normal.exr": exr(np.full((8, 8, 3), 0.5, np.float32))}))
add(maps_probe("files-maps-normal-exr-nan", {"base_color.png": png(GREY),
                                             "normal.exr": exr(np.full((8, 8, 3), np.nan, np.float32))}))
add(maps_probe("files-maps-normal-grayscale", {"base_color.png": png(GREY), "normal.png": png(GREY[..., 0])}))
add(maps_probe("files-maps-normal-LA", {"base_color.png": png(GREY), "normal.png": png(GREY, "LA")}))
add(maps_probe("files-maps-roughness-exr-nan", {"base_color.png": png(GREY),
                                                "roughness.exr": exr_file({"Y": np.full((8, 8), np.nan, np.float32)})}))
add(maps_probe("files-maps-base_color-exr-inf", {"base_color.exr": exr(np.full((8, 8, 3), np.inf, np.float32))},
               expect={0, 1, 2}, check=either()))
add(maps_probe("files-maps-base_color-exr-rg-layer", {"base_color.exr": exr_file({"n.R": np.ones((8, 8), np.float32),
                                                                                  "n.G": np.ones((8, 8), np.float32)})}))
add(maps_probe("files-maps-base_color-exr-two-grouped", {"base_color.exr": exr_file(
    {"Y": np.ones((8, 8), np.float32), "A": np.ones((8, 8), np.float32)})}))
add(maps_probe("files-maps-base_color-exr-truncated", {"base_color.exr": lambda p: p.write_bytes(
    exr_bytes(np.ones((8, 8, 3)), 8, 8)[:120])}))
add(maps_probe("files-maps-base_color-exr-huge-window", {"base_color.exr": raw_exr(box=(0, 0, 999_999_999, 0),
                                                                                   write_data=False)}, timeout=60))
add(maps_probe("files-maps-uppercase-names", {"BASE_COLOR.PNG": png(GREY)}, expect={0, 1, 2}, check=either()))

# --- results readers -----------------------------------------------------------------------------------------
add(report("files-results-control", results_file(), expect="ok"))
add(report("files-results-not-json", results_file(raw="this is not json")))
add(report("files-results-empty", results_file(raw=b"")))
add(report("files-results-binary", results_file(raw=rng_bytes(4096, 4))))
add(report("files-results-utf16", lambda p: p.write_bytes(json.dumps(base_data()).encode("utf-16")), expect={0, 2},
           check=either(None)))
add(report("files-results-latin1-name", lambda p: p.write_bytes(
    json.dumps(setk("suite.name", "adv\u00e9")(base_data()), ensure_ascii=False).encode("latin-1"))))
add(report("files-results-nan-literal", lambda p: p.write_text(
    json.dumps(base_data()).replace('"spp": 4', '"spp": NaN', 1))))
add(report("files-results-infinity-literal", lambda p: p.write_text(
    json.dumps(setk("cases[0].theta_deg", 12345.5)(base_data())).replace("12345.5", "Infinity"))))
add(report("files-results-1e400", lambda p: p.write_text(
    json.dumps(setk("cases[0].theta_deg", 12345.5)(base_data())).replace("12345.5", "1e400"))))
add(report("files-results-1e400-in-error", lambda p: p.write_text(
    json.dumps(setk("cases[0].error.rel.luminance", 12345.5)(base_data())).replace("12345.5", "-1e400"))))
add(report("files-results-huge-int-spp", lambda p: p.write_text(
    json.dumps(base_data()).replace('"spp": 4', '"spp": 1' + "0" * 400, 1)), expect={0, 2}, check=either(None)))
add(report("files-results-int-over-4300-digits", lambda p: p.write_text(
    json.dumps(base_data()).replace('"spp": 4', '"spp": 1' + "0" * 5000, 1))))
add(report("files-results-deep-nesting", results_file(raw="[" * 200000 + "]" * 200000)))
add(report("files-results-deep-nesting-in-object", lambda p: p.write_text(
    json.dumps(base_data())[:-1] + ', "resumed": ' + "[" * 100000 + "]" * 100000 + "}")))
add(report("files-results-array", results_file(raw="[]")))
add(report("files-results-null", results_file(raw="null")))
# "next": the version after this decorval's (a results file from a newer one); it was the literal 5 until 5 came
for tag, v in (("0", 0), ("next", SCHEMA_VERSION + 1), ("string", "4"), ("true", True), ("null", None), ("float", 4.5),
               ("huge", 10 ** 30)):
    add(report(f"files-results-schema-version-{tag}", results_file(setk("schema_version", v))))
add(report("files-results-schema-version-missing", results_file(setk("schema_version", DEL))))
add(report("files-results-empty-object", results_file(raw="{}")))
add(P("files-results-gz-not-gzip-real", ["report", "out/results.json.gz"],
      {"out/results.json.gz": results_file(raw=b"not gzip at all")}))
add(P("files-results-gz-truncated", ["report", "out/results.json.gz"],
      {"out/results.json.gz": lambda p: (results_file(gz=True)(p), p.write_bytes(p.read_bytes()[:100]))}))
add(P("files-results-gz-bomb", ["report", "out/results.json.gz"], {"out/results.json.gz": gzip_bomb(8 << 30)},
      timeout=90))
add(P("files-results-gz-legal", ["report", "out/results.json.gz"], {"out/results.json.gz": results_file(gz=True)},
      expect="ok"))
add(report("files-results-fifo", fifo, timeout=30))
add(report("files-results-directory", mkdir))
add(report("files-results-dev-zero", link("/dev/zero"), timeout=30))
add(report("files-results-proc-mem-eio", link("/proc/self/mem"), timeout=30))
add(report("files-results-symlink-loop", loop))
add(report("files-results-sweep-kind", results_file(setk("kind", "sweep"))))
for key in ("suite", "versions", "settings", "gt_settings", "envmaps", "cases", "images", "summary", "gt_noise",
            "gt_check", "started"):
    add(report(f"files-results-missing-{key}", results_file(setk(key, DEL)), expect={0, 2}, check=either(None)))
for key in ("suite", "versions", "settings", "gt_settings", "envmaps", "started", "finished", "cases", "images",
            "images_noise", "summary", "gt_noise", "gt_check"):
    add(report(f"files-results-type-{key}", results_file(setk(key, wrong_type))))
for key in ("name", "file", "sha256", "spp", "gt_pixels", "gt_seed", "ladder", "physical"):
    add(report(f"files-results-type-suite-{key}", results_file(setk(f"suite.{key}", wrong_type))))
for key in ("material", "envmap", "theta_deg", "gt", "rt", "reference", "error", "gt_suspect", "material_params"):
    add(report(f"files-results-type-case-{key}", results_file(setk(f"cases[0].{key}", wrong_type))))
for key in ("decor", "view", "width", "height", "metrics", "noise_floor", "files", "eye"):
    add(report(f"files-results-type-image-{key}", results_file(setk(f"images[0].{key}", wrong_type))))
for key in ("name", "width", "thumbnail_png", "precompute_seconds"):
    add(report(f"files-results-type-envmap-{key}", results_file(setk(f"envmaps[0].{key}", wrong_type))))
add(report("files-results-negative-width", results_file(setk("images[0].width", -5))))
add(report("files-results-huge-width", results_file(setk("images[0].width", 10 ** 12))))
add(report("files-results-thumbnail-not-base64", results_file(setk("envmaps[0].thumbnail_png", "%%%not base64%%%")),
           expect={0, 2}, check=either(None)))
INJ = "x' onerror='alert(1)' y='"
add(report("files-results-thumbnail-injection", results_file(setk("envmaps[0].thumbnail_png", INJ)),
           expect={0, 2}, check=either(html_escaped("onerror='alert(1)'"))))
# a picture that cannot be embedded is a missing picture (as when the files moved away): said, never read
add(report("files-results-image-png-dev-zero", results_file(setk("images[0].files.gt_png", "/dev/zero")), timeout=30,
           expect={0, 2}, check=either(in_report(b"not found"))))
add(report("files-results-image-png-fifo", results_file(setk("images[0].files.gt_png", "images/f.png")),
           extra={"out/images/f.png": fifo}, timeout=30, expect={0, 2}, check=either(in_report(b"not found"))))
SECRET = b"\x89PNG secret bytes outside the run's directory " * 3
add(report("files-results-image-png-outside", results_file(setk("images[0].files.gt_png", "../secret.png")),
           extra={"secret.png": SECRET}, expect={0, 2}, check=either(not_in_report(SECRET)), cls="silent"))
add(P("files-results-image-png-absolute", ["report", "out/results.json"],
      {"secret.png": SECRET, "out/results.json": lambda p: results_file(
          setk("images[0].files.gt_png", str(p.parent.parent / "secret.png")))(p)},
      expect={0, 2}, check=either(not_in_report(SECRET)), cls="silent"))
add(report("files-results-compare-json-fifo", results_file(), extra={"out/compare.json": fifo}, expect="ok",
           timeout=30))
add(report("files-results-compare-json-no-counts", results_file(), expect="ok", extra={
    "out/compare.json": lambda p: p.write_text(json.dumps({"kind": "compare", "current": {
        "finished": base_data()["finished"]}, "baseline": {"path": "b"}, "passed": True}))}))
add(report("files-results-compare-json-current-string", results_file(), expect="ok", extra={
    "out/compare.json": lambda p: p.write_text(json.dumps({"kind": "compare", "current": "x"}))}))
add(report("files-results-compare-json-directory", results_file(), expect="ok", extra={"out/compare.json": mkdir}))
add(report("files-results-out-is-directory", results_file(), args=["--out", "out/r"], extra={"out/r": mkdir}))
add(report("files-results-out-under-file", results_file(), args=["--out", "out/f.txt/report.html"],
           extra={"out/f.txt": "x"}))
add(report("files-results-out-proc", results_file(), args=["--out", "/proc/decorval-probe/report.html"]))
add(report("files-results-report-html-is-dir", results_file(), extra={"out/report.html": mkdir}))

# compare and run --baseline
add(compare("files-compare-control", expect={0, 1}))
add(compare("files-compare-base-fifo", base_writer=fifo, timeout=30))
add(compare("files-compare-base-not-json", base_writer=results_file(raw="nope")))
add(compare("files-compare-base-deep-nesting", base_writer=results_file(raw="[" * 200000)))
add(P("files-compare-base-empty-dir", ["compare", "base", "out"], {"base": mkdir, "out/results.json": results_file()}))
add(P("files-compare-base-gz-bomb", ["compare", "base", "out"],
      {"base/results.json.gz": gzip_bomb(8 << 30), "out/results.json": results_file()}, timeout=90))
add(P("files-compare-base-results-json-is-dir", ["compare", "base", "out"],
      {"base/results.json": mkdir, "base/results.json.gz": results_file(gz=True), "out/results.json": results_file()}))
add(compare("files-compare-other-suite", base_writer=results_file(setk("suite.name", "other"))))
add(compare("files-compare-unfinished", cur_writer=results_file(setk("finished", None))))
add(compare("files-compare-json-is-dir", args=["--json", "out/j"], extra={"out/j": mkdir}))
add(compare("files-compare-json-under-file", args=["--json", "out/f.txt/c.json"], extra={"out/f.txt": "x"}))
add(compare("files-compare-junit-is-dir", args=["--junit", "out/j"], extra={"out/j": mkdir}))
add(compare("files-compare-junit-under-file", args=["--junit", "out/f.txt/j.xml"], extra={"out/f.txt": "x"}))
add(compare("files-compare-junit-proc", args=["--junit", "/proc/decorval-probe/j.xml"]))
add(compare("files-compare-html-is-dir", args=["--html", "out/h"], extra={"out/h": mkdir}))
add(compare("files-compare-json-is-input", args=["--json", "out/results.json"]))
add(compare("files-compare-image-exr-fifo", cur_writer=results_file(setk("images[0].files.gt", "images/f.exr")),
            extra={"out/images/f.exr": fifo}, expect={1, 2}, timeout=30))
add(compare("files-compare-image-exr-dev-zero", cur_writer=results_file(setk("images[0].files.gt", "/dev/zero")),
            timeout=30))
add(compare("files-compare-image-exr-symlink-loop", cur_writer=results_file(setk("images[0].files.gt", "images/l.exr")),
            extra={"out/images/l.exr": loop}, expect={1, 2}))
add(compare("files-compare-image-exr-outside", cur_writer=results_file(setk("images[0].files.gt", "../../etc/x.exr"))))
add(compare("files-compare-image-exr-nul", cur_writer=results_file(setk("images[0].files.gt", "images/a\0b.exr")),
            expect={1, 2}))
add(compare("files-compare-image-exr-huge-window", cur_writer=results_file(setk("images[0].files.gt", "images/h.exr")),
            extra={"out/images/h.exr": raw_exr(box=(0, 0, 999_999_999, 0), write_data=False)}, expect={1, 2},
            timeout=60))
add(R("files-baseline-not-json", args=["--baseline", "b"], files={"b/results.json": "nope"}))
add(R("files-baseline-fifo", args=["--baseline", "b"], files={"b/results.json": fifo}, timeout=30))
add(R("files-baseline-missing", args=["--baseline", "nowhere"]))
add(R("files-baseline-deep-nesting", args=["--baseline", "b"], files={"b/results.json": "[" * 200000}))
add(P("files-accept-image-symlink-loop", ["baseline", "accept", "out", "--root", "out/bl"],
      {"out/results.json": results_file(setk("images[0].files.gt", "images/l.exr")), "out/images/l.exr": loop}))
add(P("files-accept-root-under-file", ["baseline", "accept", "out", "--root", "out/f.txt/bl"],
      {"out/results.json": results_file(), "out/f.txt": "x"}))
add(P("files-accept-results-fifo", ["baseline", "accept", "out", "--root", "out/bl"], {"out/results.json": fifo},
      timeout=30))


# --- output and cache paths ------------------------------------------------------------------------------
def run_args(pid, out, files=None, expect="exit2", extra_args=(), **kw):
    fs = {"env.exr": exr(), "s.toml": LEGAL, **(files or {})}
    return P(pid, ["run", "s.toml", "--out", out, "--quiet", *extra_args], fs, expect, **kw)


add(run_args("files-out-is-regular-file", "out", {"out": "a file"}))
add(run_args("files-out-under-regular-file", "out/f.txt/run", {"out/f.txt": "a file"}))
add(run_args("files-out-fifo", "out", {"out": fifo}, timeout=30))
add(run_args("files-out-dangling-symlink", "out", {"out": link("gone")}))
add(run_args("files-out-symlink-loop", "out", {"out": loop}))
add(run_args("files-out-proc", "/proc/decorval-probe/out"))
add(run_args("files-out-sys", "/sys/decorval-probe-out"))
add(run_args("files-out-empty-string", ""))
add(run_args("files-out-name-too-long", "out/" + "o" * 300))
add(run_args("files-out-runlock-dir", "out", {"out/run.lock": mkdir}))
add(run_args("files-out-runlock-fifo", "out", {"out/run.lock": fifo}, timeout=30))
add(run_args("files-out-runlock-garbage", "out", {"out/run.lock": rng_bytes(64, 5)}, expect="ok", check=finite))
add(run_args("files-out-results-is-dir", "out", {"out/results.json": mkdir}))
add(run_args("files-out-report-is-dir", "out", {"out/report.html": mkdir}))
add(run_args("files-out-cases-jsonl-is-dir", "out", {"out/cases.jsonl": mkdir}))
add(run_args("files-out-runjson-is-dir", "out", {"out/run.json": mkdir, "out/cases.jsonl": "{}\n"}))
add(run_args("files-out-runjson-fifo", "out", {"out/run.json": fifo, "out/cases.jsonl": "{}\n"}, timeout=30))
add(run_args("files-out-runjson-list", "out", {"out/run.json": "[]", "out/cases.jsonl": "{}\n"}, expect="ok",
             check=finite))
add(run_args("files-out-runjson-null", "out", {"out/run.json": "null", "out/cases.jsonl": "{}\n"}, expect="ok",
             check=finite))
add(run_args("files-out-runjson-binary", "out", {"out/run.json": rng_bytes(256, 6), "out/cases.jsonl": "{}\n"},
             expect="ok", check=finite))
add(run_args("files-out-images-is-file", "out", {"out/images": "a file", "maps/base_color.png": png(GREY),
                                                 "s.toml": img_suite()}))


def first_run(folder: Path, env: dict, argv=("run", "s.toml", "--out", "out", "--quiet")):
    subprocess.run(command(list(argv), folder), cwd=folder, env=env, capture_output=True, timeout=300)


def then(*mutations):
    """``before`` steps: a first run, then ``mutation(folder)`` each."""
    def step(folder, env):
        first_run(folder, env)
        for m in mutations:
            m(folder)
    return [step]


def journal_lines(fn):
    def m(folder):
        p = folder / "out" / "cases.jsonl"
        recs = [json.loads(ln) for ln in p.read_text().splitlines() if ln.strip()]
        p.write_text("".join(json.dumps(fn(r)) + "\n" for r in recs))
    return m


def each_cache(fn, suffix=".json"):
    def m(folder):
        for p in sorted((folder / "cache").rglob(f"*{suffix}")):
            if p.name.endswith(suffix) and (suffix != ".json" or not p.name.endswith(".npz.json")):
                fn(p)
    return m


def _replace_dir(p):
    p.unlink()
    p.mkdir()


def _replace_fifo(p):
    p.unlink()
    os.mkfifo(p)


def _payload_garbage(p):
    import hashlib
    doc = json.loads(p.read_text())
    doc["result"] = {"garbage": [1, 2, 3]}
    doc["sha256"] = hashlib.sha256(json.dumps(doc["result"], sort_keys=True).encode()).hexdigest()
    p.write_text(json.dumps(doc))


def _payload_nan(p):
    import hashlib
    doc = json.loads(p.read_text())

    def nanify(x):
        if isinstance(x, float):
            return float("nan")
        if isinstance(x, dict):
            return {k: nanify(v) for k, v in x.items()}
        if isinstance(x, list):
            return [nanify(v) for v in x]
        return x
    doc["result"] = nanify(doc["result"])
    doc["sha256"] = hashlib.sha256(json.dumps(doc["result"], sort_keys=True).encode()).hexdigest()
    p.write_text(json.dumps(doc))


def _shard_to_file(folder):
    for d in sorted((folder / "cache").iterdir()):
        if d.is_dir():
            shutil.rmtree(d)
            d.write_text("not a shard")


add(run_args("files-resume-journal-garbage-record", "out", expect="ok", check=finite,
             before=then(journal_lines(lambda r: {**r, "gt": "garbage", "error": 5}))))
add(run_args("files-resume-journal-nan-record", "out", expect="ok", check=finite,
             before=then(journal_lines(lambda r: {**r, "error": {"rel": {"luminance": float("nan")}}}))))
add(run_args("files-resume-journal-binary", "out", expect="ok", check=finite,
             before=then(lambda f: (f / "out" / "cases.jsonl").write_bytes(rng_bytes(512, 7)))))
add(run_args("files-resume-journal-fifo", "out", expect={0, 1, 2}, check=either(), timeout=40,
             before=then(lambda f: _replace_fifo(f / "out" / "cases.jsonl"))))
add(run_args("files-resume-journal-dir", "out", expect={0, 1, 2}, check=either(),
             before=then(lambda f: _replace_dir(f / "out" / "cases.jsonl"))))
add(run_args("files-cache-entry-garbage-payload", "out", expect="ok", check=finite,
             before=then(each_cache(_payload_garbage))))
add(run_args("files-cache-entry-nan-payload", "out", expect="ok", check=finite,
             before=then(each_cache(_payload_nan))))
add(run_args("files-cache-entry-list", "out", expect="ok", check=finite,
             before=then(each_cache(lambda p: p.write_text("[]")))))
add(run_args("files-cache-entry-binary", "out", expect="ok", check=finite,
             before=then(each_cache(lambda p: p.write_bytes(rng_bytes(300, 8))))))
add(run_args("files-cache-entry-dir", "out", expect="ok", check=finite, before=then(each_cache(_replace_dir))))
add(run_args("files-cache-entry-fifo", "out", expect="ok", check=finite, timeout=40,
             before=then(each_cache(_replace_fifo))))
add(run_args("files-cache-shard-is-file", "out", expect="ok", check=finite, before=then(_shard_to_file)))
add(run_args("files-cache-npz-fifo", "out", {"s.toml": img_suite(), "maps/base_color.png": png(GREY)}, expect="ok",
             check=finite, timeout=40, before=then(each_cache(_replace_fifo, ".npz"))))
add(run_args("files-cache-npz-garbage", "out", {"s.toml": img_suite(), "maps/base_color.png": png(GREY)},
             expect="ok", check=finite, before=then(each_cache(lambda p: p.write_bytes(rng_bytes(300, 9)), ".npz"))))
add(run_args("files-gt-cache-is-file", "out", {"c.txt": "x"}, extra_args=["--gt-cache", "c.txt"]))
add(run_args("files-gt-cache-under-file", "out", {"c.txt": "x"}, extra_args=["--gt-cache", "c.txt/gt"]))
add(run_args("files-gt-cache-fifo", "out", {"cache/fifo": fifo}, extra_args=["--gt-cache", "cache/fifo"], timeout=30))
add(run_args("files-gt-cache-proc", "out", extra_args=["--gt-cache", "/proc/decorval-probe/gt"]))
add(run_args("files-gt-cache-empty-string", "out", extra_args=["--gt-cache", ""]))
add(run_args("files-env-gt-cache-is-file", "out", {"cache": "a file"}))
add(run_args("files-env-gt-cache-dev-null", "out", env={"DECORVAL_GT_CACHE": "/dev/null"}))
add(run_args("files-env-gt-cache-proc", "out", env={"DECORVAL_GT_CACHE": "/proc/decorval-probe/gt"}))
add(run_args("files-env-home-is-file", "out", {"homefile": "x"}, env={"DECORVAL_GT_CACHE": "", "HOME": "{dir}/homefile"},
             timeout=90))

# environment variables that name files
for tag, target in (("text-file", "{dir}/notlib.so"), ("dev-null", "/dev/null"), ("directory", "{dir}"),
                    ("empty-file", "{dir}/empty.so"), ("elf-not-llvm", "/bin/ls"), ("fifo", "{dir}/lib.fifo"),
                    ("named-like-llvm", "{dir}/libLLVM-19.so"), ("libc", "/lib/x86_64-linux-gnu/libc.so.6")):
    add(run_args(f"files-env-libllvm-{tag}", "out",
                 {"notlib.so": "not a library\n", "empty.so": b"", "lib.fifo": fifo, "libLLVM-19.so": "text\n"},
                 env={"DRJIT_LIBLLVM_PATH": target}, timeout=60))
add(P("files-env-libllvm-text-sh", ["sh", "env.exr"], {"env.exr": exr(), "notlib.so": "x\n"},
      env={"DRJIT_LIBLLVM_PATH": "{dir}/notlib.so"}, timeout=60))
add(run_args("files-env-backend-bogus", "out", env={"DECORVAL_BACKEND": "../../etc"}))
add(run_args("files-env-llvm-target-bogus", "out", env={"DECORVAL_LLVM_TARGET": "znver9\n"}))
add(run_args("files-env-backend-cuda-run", "out", env={"DECORVAL_BACKEND": "cuda"}, expect={0, 1, 2},
             check=either(), timeout=120))


# --- names that escape -------------------------------------------------------------------------------------------
NAMES = {
    "dotdot": "../../ESCAPED-{pid}",
    "dotdot-deep": "../../../ESCAPED-{pid}",
    "absolute": "/tmp/ESCAPED-{pid}",
    "slash": "a/b",
    "just-dotdot": "..",
    "just-dot": ".",
    "con": "con",
    "long-10000": "n" * 10000,
    "nul": "a\0b",
    "newline": "a\nb",
    "unicode": "eiche_\u6728\u76ee_\u00e9\u00df",
    "emoji": "\U0001f333oak",
    "html": "<img src=x onerror=alert(1)>",
    "script": "<script>alert(1)</script>",
    "backslash": "a\\b",
    "ansi": "\x1b[31mred",
    "leading-dash": "-rf",
    "spaces": "  ",
}
MUST_WORK = {"con", "unicode", "emoji", "html", "backslash", "leading-dash"}


def name_check(raw):
    checks = [finite, no_control_chars] + ([html_escaped(raw)] if "<" in raw else [])
    return all_of(*checks)


for tag, raw in NAMES.items():
    for where in ("decor", "envmap", "material", "suite"):
        pid = f"files-name-{where}-{tag}"
        name = raw.replace("{pid}", pid)
        if where == "decor":
            text = img_suite(decor=name)
        elif where == "envmap":
            text = img_suite(env=name)
        elif where == "material":
            text = img_suite(mat=MAT.replace('name = "oak"', f"name = {toml_str(name)}"))
        else:
            text = img_suite().replace('name = "adv"', f"name = {toml_str(name)}", 1)
        must = tag in MUST_WORK or (where in ("material", "suite") and tag in ("script", "spaces"))
        quiet = [] if tag == "ansi" else ["--quiet"]  # the progress lines name the cases
        add(P(pid, ["run", "s.toml", "--out", "out", *quiet],
              {"env.exr": exr(), "s.toml": text, "maps/base_color.png": png(GREY)}, expect="ok" if must else {0, 1, 2},
              check=name_check(name) if must else either(name_check(name)), timeout=90))
# an HTML-bearing name of the suite file and of the env map file (paths shown in the report)
add(P("files-name-suite-file-html", ["run", "<img src=x onerror=alert(1)>.toml", "--out", "out", "--quiet"],
      {"<img src=x onerror=alert(1)>.toml": LEGAL, "env.exr": exr()}, expect="ok",
      check=all_of(finite, html_escaped("<img src=x onerror=alert(1)>"))))
add(R("files-name-envmap-file-html", suite(envmap='[[envmaps]]\nname = "env"\nfile = "<b onmouseover=alert(1)>.exr"\n'),
      {"<b onmouseover=alert(1)>.exr": exr()}, env_map=False, expect="ok",
      check=all_of(finite, html_escaped("<b onmouseover=alert(1)>"))))
add(P("files-name-baseline-suite-dotdot", ["baseline", "accept", "out", "--root", "out/bl"],
      {"out/results.json": results_file(setk("suite.name", "../../ESCAPED-files-name-baseline-suite-dotdot"))}))
add(compare("files-name-compare-html-in-names",
            base_writer=results_file(setk("cases[0].material", "<script>alert(1)</script>")),
            cur_writer=results_file(setk("cases[0].material", "<script>alert(1)</script>")),
            expect={0, 1}, check=html_escaped("<script>alert(1)</script>")))
add(report("files-name-report-html-in-decor", results_file(setk("images[0].decor", "<script>alert(2)</script>")),
           expect="ok", check=html_escaped("<script>alert(2)</script>")))
