"""Input files opened by what they are, strict JSON, atomic writes, append-only journals and content digests.

- :func:`input_file`, :func:`input_folder` and :func:`read_input` open what a user names only when it is
  a regular file (or folder), and read at most a bound: a pipe, a device, a link loop or a folder where a
  file belongs is one line of bad input, never a block or an endless read;
- :func:`safe_stem` maps a user's name to a file name that stays in its folder;

- :func:`write_json` writes strict JSON (NaN and infinity become ``null``) atomically: a temporary
  file in the same folder, renamed into place, so a reader never sees half a file;
- :func:`append_jsonl` appends one record as a line (a killed run loses at most the line being
  written, which :func:`read_jsonl` skips);
- :func:`file_digest` and :func:`source_digest` are the SHA-256 of a file's bytes and of a set of
  source files: what the GT cache and the resume signature key on.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import tempfile
from pathlib import Path

from .errors import InputError, shown


#: What each kind of file that is not a regular file or folder is called in a message.
_KINDS = ((stat.S_ISFIFO, "named pipe (FIFO)"), (stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"),
          (stat.S_ISSOCK, "socket"))


def input_file(path, what: str) -> Path:
    """``path`` if it is a regular file (links followed), else a one-line :class:`InputError` saying what it is.

    ``what`` names the file's role ("suite file", "env map"). A named pipe or a device is refused before
    it is opened, so that nothing blocks on it or reads it forever."""
    p, st = _stat(path, what)
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: a folder; the {what} must be a regular file")
    if not stat.S_ISREG(st.st_mode):
        kind = next((k for test, k in _KINDS if test(st.st_mode)), "special file")
        raise InputError(f"{path}: a {kind}; the {what} must be a regular file")
    return p


def _stat(path, what: str):
    """``(Path, os.stat of it)``, links followed; a path that cannot be looked at is one line of InputError."""
    p = Path(path)
    try:
        return p, os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}" + (" (a link to nothing)" if p.is_symlink() else "")) from None
    except (OSError, ValueError) as exc:  # ELOOP, ENAMETOOLONG, EACCES, ENOTDIR, an embedded NUL
        raise InputError(f"{shown(str(path), 200)}: cannot open the {what} ({_reason(exc)})") from None


def input_folder(path, what: str) -> Path:
    """``path`` if it is a folder (links followed), else a one-line :class:`InputError`."""
    p, st = _stat(path, what)
    if not stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: not a folder; the {what} must be one")
    return p


def read_input(path, what: str, limit: int) -> bytes:
    """The bytes of the regular file ``path`` (:func:`input_file`), at most ``limit`` of them (else InputError).

    Opened without blocking and checked again once open, so that a file swapped for a pipe in between does
    not block either."""
    p = input_file(path, what)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise InputError(f"{path}: cannot open the {what} ({_reason(exc)})") from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{path}: not a regular file; the {what} must be one")
        if st.st_size > limit:
            raise InputError(f"{path}: {st.st_size} bytes; a {what} is at most {limit} bytes")
        try:
            data = fh.read(limit + 1)
        except OSError as exc:
            raise InputError(f"{path}: cannot read the {what} ({_reason(exc)})") from None
    if len(data) > limit:
        raise InputError(f"{path}: more than {limit} bytes; a {what} is at most {limit} bytes")
    return data


def inside(root, rel) -> Path | None:
    """The file ``rel`` (a path a results file records) under the folder ``root``, links resolved, or None when
    it is no such path: not a string, a NUL in it, absolute or ``..`` leading out, or ``root`` itself.
    (``os.path.realpath``: a link loop is a path like any other here, not an exception.)"""
    if not isinstance(rel, str) or "\0" in rel:
        return None
    base = os.path.realpath(root)
    p = os.path.realpath(os.path.join(base, rel))
    return Path(p) if p != base and os.path.commonpath([base, p]) == base else None


def output_folder(path, what: str) -> Path:
    """``path`` made (with its parents) and shown to be a folder a file can be written in, else one line of
    :class:`InputError` (a regular file or a pipe in the way, a path under a file, a read-only place)."""
    if not str(path).strip():
        raise InputError(f"the {what} is an empty path; name a folder (\".\" for this one)")
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except FileExistsError:
        raise InputError(f"{path}: exists and is not a folder; the {what} must be one") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{shown(str(path), 200)}: cannot write the {what} there ({_reason(exc)})") from None
    return p


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or " ".join(str(exc).split()) or type(exc).__name__


def clean(obj):
    """``obj`` with every NaN or infinite float replaced by None, so that its JSON is strict."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    return obj


def non_finite_paths(obj, prefix: str = "") -> list:
    """Paths (``cases[3].error.z``) of every NaN or infinite float in ``obj``; None (undefined) is not one."""
    out = []
    if isinstance(obj, float):
        if not math.isfinite(obj):
            out.append(prefix)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            out += non_finite_paths(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            out += non_finite_paths(v, f"{prefix}[{i}]")
    return out


def atomic_write(path, data: bytes, mode: int = 0o644) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=".tmp-")
    try:
        os.chmod(tmp, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def json_text(obj, **kw) -> str:
    """``obj`` as strict JSON (NaN and infinity as ``null``): what every JSON decorval writes or prints is.

    Most objects hold no NaN: they are encoded as they are, and only one that does is copied by
    :func:`clean` first."""
    try:
        return json.dumps(obj, allow_nan=False, **kw)
    except ValueError:
        return json.dumps(clean(obj), allow_nan=False, **kw)


def write_json(path, data) -> None:
    """Atomically write ``data`` as strict JSON to ``path``: one line, by the json module's C encoder
    (indenting takes its pure-Python path, 3-4x slower on a suite's results)."""
    atomic_write(path, (json_text(data) + "\n").encode())


def append_jsonl(path, record) -> None:
    """Append one record as a line of strict JSON to the journal ``path``."""
    with open(path, "a") as fh:
        fh.write(json_text(record) + "\n")


def read_jsonl(path) -> list:
    """The records of a journal; a line that does not parse (the one being written when a run was killed)
    is skipped."""
    return [rec for _, rec in read_jsonl_lines(path) if rec is not None]


def read_jsonl_lines(path) -> list:
    """``(line number, record or None)`` of every line of a journal: None where the line is not a JSON object
    (cut short when a run was killed, or damaged)."""
    out = []
    raw = read_input(path, "journal", MAX_JOURNAL_BYTES)
    for n, line in enumerate(raw.decode(errors="replace").splitlines(), 1):
        try:
            rec = json.loads(line, parse_constant=_not_a_number)
        except (ValueError, RecursionError):
            rec = None
        out.append((n, rec if isinstance(rec, dict) else None))
    return out


#: The largest journal read back (a nightly run's is about 20 MB).
MAX_JOURNAL_BYTES = 2 ** 31


def _not_a_number(name: str):
    raise ValueError(f"{name} is not a JSON number")


def rewrite_jsonl(path, records) -> None:
    """Replace the journal ``path`` by ``records`` at once (a temporary file and a rename): a kill leaves
    either the old journal or the new one, never a journal without the records it had."""
    atomic_write(path, "".join(json_text(r) + "\n" for r in records).encode())


#: The characters a file name decorval makes from user names may hold (POSIX's portable file name set).
SAFE_NAME_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-")


def safe_stem(text: str, limit: int = 100) -> str:
    """A file name stem for ``text`` (a decor, map or view name) that cannot leave its folder.

    Kept as is when it is made of :data:`SAFE_NAME_CHARS` only, does not start with a dot and is at most
    ``limit`` long; otherwise each run of other characters becomes ``_``, leading dots go, it is cut to
    ``limit`` and the first 10 hex digits of the SHA-256 of ``text`` are appended, so that two names never
    share a stem. ``..``, ``a/b`` and ``/tmp/x`` all map to plain names inside the folder."""
    if text and len(text) <= limit and set(text) <= SAFE_NAME_CHARS and not text.startswith("."):
        return text
    out, run = [], False
    for ch in text:
        if ch in SAFE_NAME_CHARS:
            out.append(ch)
            run = False
        elif not run:
            out.append("_")
            run = True
    stem = "".join(out).lstrip(".")[:limit] or "name"
    return f"{stem}-{hashlib.sha256(text.encode('utf-8', 'surrogatepass')).hexdigest()[:10]}"


_FILE_DIGESTS: dict = {}


def file_digest(path) -> str:
    """SHA-256 of a file's bytes (memoised by path, size and mtime)."""
    p = Path(path)
    st = p.stat()
    k = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    if k not in _FILE_DIGESTS:
        h = hashlib.sha256()
        with open(p, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        _FILE_DIGESTS[k] = h.hexdigest()
    return _FILE_DIGESTS[k]


#: The folder that holds the ``validation`` and ``realtime_model`` packages.
SOURCE_ROOT = Path(__file__).resolve().parents[2]


def source_files(*targets: str) -> list:
    """The ``.py`` files of ``targets`` (paths relative to :data:`SOURCE_ROOT`: a package folder, searched
    recursively, or one module file), sorted."""
    out = set()
    for t in targets:
        p = SOURCE_ROOT / t
        out.update(p.rglob("*.py") if p.is_dir() else [p])
    return sorted(out)


def source_digest(*targets: str) -> str:
    """SHA-256 over the relative names and bytes of the source files of ``targets`` (:func:`source_files`)."""
    h = hashlib.sha256()
    for f in source_files(*targets):
        h.update(str(f.relative_to(SOURCE_ROOT)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()
