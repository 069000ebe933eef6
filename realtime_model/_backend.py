"""Choose a libLLVM that drjit's LLVM backend can use, before drjit is imported.

drjit 1.5 JIT-compiles through the system's libLLVM. With libLLVM 14 or 15 the
first kernel that uses ``fminimum``/``fmaximum`` makes LLVM abort the whole
process ("LLVM ERROR: Cannot select ... fminimum"); Python cannot catch that.
libLLVM 16 and newer work (Debian 12 ships ``libllvm19``).

:func:`ensure_llvm` therefore runs before the first ``import drjit``: it points
``DRJIT_LIBLLVM_PATH`` at the newest usable libLLVM it can find, or raises
:class:`BackendError` with a one-line explanation, which the ``decorval``
command prints before exiting with status 2.
"""
from __future__ import annotations

import glob
import os
import re
import subprocess
import sys

#: Oldest libLLVM major version that drjit 1.5's LLVM backend runs with.
MIN_LLVM_MAJOR = 16

_SEARCH_GLOBS = (
    "/usr/lib/x86_64-linux-gnu/libLLVM*.so*",
    "/usr/lib/aarch64-linux-gnu/libLLVM*.so*",
    "/usr/lib/llvm-*/lib/libLLVM*.so*",
    "/usr/lib64/libLLVM*.so*",
    "/usr/local/lib/libLLVM*.so*",
)

_FIX = ("install libLLVM 19 ('apt-get install libllvm19', as root) or point DRJIT_LIBLLVM_PATH "
        "at a libLLVM >= %d" % MIN_LLVM_MAJOR)


class BackendError(RuntimeError):
    """No libLLVM usable by drjit's LLVM backend; the message is one line."""


def llvm_major(path: str) -> int | None:
    """Major version encoded in a libLLVM file name, or ``None``.

    Recognises ``libLLVM-19.so``, ``libLLVM.so.19.1``, ``libLLVM-14.0.6.so.1``
    and ``/usr/lib/llvm-19/lib/libLLVM.so``.
    """
    name = os.path.basename(path)
    m = re.match(r"libLLVM-(\d+)", name) or re.match(r"libLLVM\.so\.(\d+)", name)
    if m:
        return int(m.group(1))
    m = re.search(r"/llvm-(\d+)/", path)
    return int(m.group(1)) if m else None


def find_libllvm() -> list[tuple[int, str]]:
    """All libLLVM shared libraries found on this machine as (major, path), newest first."""
    paths: set[str] = set()
    for pattern in _SEARCH_GLOBS:
        paths.update(glob.glob(pattern))
    try:
        out = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, timeout=10).stdout
        paths.update(re.findall(r"=>\s*(\S*libLLVM\S*)", out))
    except (OSError, subprocess.SubprocessError):
        pass
    found = []
    for p in paths:
        major = llvm_major(p)
        if major is not None and os.path.exists(p):
            found.append((major, os.path.realpath(p)))
    return sorted(set(found), key=lambda t: (-t[0], t[1]))


_PROBE = ("import ctypes, sys\n"
          "lib = ctypes.CDLL(sys.argv[1])\n"
          "v = [ctypes.c_uint() for _ in range(3)]\n"
          "getattr(lib, 'LLVMGetVersion')(*[ctypes.byref(x) for x in v])\n"
          "print(v[0].value)\n")


def probe_libllvm(path: str) -> int | None:
    """The major version of the libLLVM at ``path``, asked of the library itself (``LLVMGetVersion``) in a
    separate process; :class:`BackendError` when it is not a regular file, not a shared library or not libLLVM.

    drjit dies with a signal (SIGFPE) on a library that is not libLLVM; this refuses it in one line first."""
    import stat
    try:
        magic = b""
        if stat.S_ISREG(os.stat(path).st_mode):  # (a pipe is never opened: that would block)
            with open(path, "rb") as fh:
                magic = fh.read(4)
    except OSError as exc:
        raise BackendError(f"DRJIT_LIBLLVM_PATH={path}: cannot be read ({exc.strerror}); {_FIX}") from None
    if magic != b"\x7fELF":
        raise BackendError(f"DRJIT_LIBLLVM_PATH={path} is not a shared library (an ELF file); {_FIX}")
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE, path], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None  # cannot ask: leave it to drjit
    if r.returncode != 0 or not r.stdout.strip().isdigit():
        raise BackendError(f"DRJIT_LIBLLVM_PATH={path} is not a libLLVM (it does not load, or has no "
                           f"LLVMGetVersion); {_FIX}")
    return int(r.stdout.strip())


def choose_libllvm(env_path: str | None, candidates: list[tuple[int, str]]) -> str:
    """Pick the libLLVM for drjit, or raise :class:`BackendError`.

    Parameters
    ----------
    env_path
        The user's ``DRJIT_LIBLLVM_PATH`` (``None`` if unset); it is respected
        when it exists and is not a known-bad version.
    candidates
        ``(major, path)`` pairs, as from :func:`find_libllvm`.
    """
    if env_path:
        if not os.path.exists(env_path):
            raise BackendError(f"DRJIT_LIBLLVM_PATH={env_path} does not exist; {_FIX}")
        major = llvm_major(os.path.realpath(env_path)) or llvm_major(env_path)
        if major is None or major >= MIN_LLVM_MAJOR:  # (LLVMGetVersion is new in 16)
            major = probe_libllvm(env_path) or major
        if major is not None and major < MIN_LLVM_MAJOR:
            raise BackendError(
                f"DRJIT_LIBLLVM_PATH={env_path} is libLLVM {major}, which aborts drjit's JIT "
                f"('Cannot select ... fminimum'); {_FIX}")
        return env_path
    good = [p for major, p in candidates if major >= MIN_LLVM_MAJOR]
    if good:
        return good[0]
    seen = ", ".join(sorted({str(m) for m, _ in candidates})) or "none"
    raise BackendError(
        f"drjit's LLVM backend needs libLLVM >= {MIN_LLVM_MAJOR} (found: {seen}; 14 and 15 abort "
        f"with 'Cannot select ... fminimum'); {_FIX}")


def ensure_llvm() -> str | None:
    """Set ``DRJIT_LIBLLVM_PATH`` to a usable libLLVM; return it.

    Does nothing (returns the current value) once drjit is imported, and on
    platforms other than Linux, where drjit's own search is left alone.
    """
    if "drjit" in sys.modules or not sys.platform.startswith("linux"):
        return os.environ.get("DRJIT_LIBLLVM_PATH")
    path = choose_libllvm(os.environ.get("DRJIT_LIBLLVM_PATH"), find_libllvm())
    os.environ["DRJIT_LIBLLVM_PATH"] = path
    return path
