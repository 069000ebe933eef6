"""Checkers of single suite values: each returns the value or raises a one-line :class:`SuiteError`.

Every message starts with the suite file and the key (``file`` and ``key`` arguments, the key
with its table prefix, e.g. ``materials[0].roughness``), so that the user can find the line.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from ..io.errors import shown
from .specs import SuiteError


def number(v, file, key, lo=None, hi=None, hi_open=False, integer=False):
    """``v`` if it is a finite number (an integer if ``integer``) in ``[lo, hi]`` (``[lo, hi)`` if ``hi_open``)."""
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not _finite(v):
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected {'an integer' if integer else 'a finite number'}")
    if lo is not None and v < lo or hi is not None and (v >= hi if hi_open else v > hi):
        lo_t, hi_t = (f"{x:g}" if isinstance(x, float) else str(x) for x in (lo, hi))
        rng = f"[{lo_t}, {hi_t}{')' if hi_open else ']'}" if hi is not None else f">= {lo_t}"
        raise SuiteError(f"{file}: {key} = {shown(v)}: must be in {rng}")
    return v


def key_text(key: str) -> str:
    """A user's key as written in a message: as is when it is a plain TOML bare key, else quoted and cut."""
    return key if key.replace("_", "a").replace("-", "a").isalnum() and len(key) <= 60 and key.isascii() else shown(key)


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond float
        return False


#: The longest name (of a material, map, light, decor, suite) and the longest other string.
MAX_NAME, MAX_STRING = 128, 4096


def string(v, file, key, limit: int = MAX_STRING):
    """``v`` if it is a non-empty string of at most ``limit`` characters, none of them a control character."""
    if not isinstance(v, str) or not v:
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected a non-empty string")
    if len(v) > limit:
        raise SuiteError(f"{file}: {key} = {shown(v)}: {len(v)} characters; at most {limit}")
    if any(ord(c) < 32 or 0x7F <= ord(c) < 0xA0 for c in v):
        raise SuiteError(f"{file}: {key} = {shown(v)}: control characters (newline, NUL, ...) are not allowed")
    return v


def check_name(v, file, key):
    """A name: a :func:`string` of at most :data:`MAX_NAME` characters."""
    return string(v, file, key, MAX_NAME)


def boolean(v, file, key):
    """``v`` if it is true or false (TOML's, not 0 or 1)."""
    if not isinstance(v, bool):
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected true or false")
    return v


def tables(items, file, name: str, non_empty: bool = False) -> list:
    """The entries of an array of tables ``[[name]]`` as ``(key prefix, table)`` pairs, e.g. ``("lights[0].", {...})``.

    Refuses, in one line, anything but a list (an empty one too when ``non_empty``) and an entry that
    is not a table.
    """
    if not isinstance(items, list) or (non_empty and not items):
        raise SuiteError(f"{file}: {name}: expected {'a non-empty' if non_empty else 'an'} array of tables [[{name}]]")
    for i, t in enumerate(items):
        if not isinstance(t, dict):
            raise SuiteError(f"{file}: {name}[{i}] = {shown(t)}: expected a table (write it as [[{name}]] with keys)")
    return [(f"{name}[{i}].", t) for i, t in enumerate(items)]


def unknown_keys(table: dict, allowed: set, file, where):
    """Refuse the first (alphabetically) key of ``table`` not in ``allowed``; ``where`` prefixes it."""
    extra = sorted(set(table) - allowed)
    if extra:
        raise SuiteError(f"{file}: {where}{key_text(extra[0])}: unknown key (allowed: {', '.join(sorted(allowed))})")


def required(table: dict, keys, file, where):
    """Refuse the first of ``keys`` missing from ``table``; ``where`` prefixes it."""
    for req in keys:
        if req not in table:
            raise SuiteError(f"{file}: {where}{req}: required key missing")


def vec3(v, file, key, lo=None, hi=None):
    """``[x, y, z]`` of numbers (each in ``[lo, hi]``) as a tuple of floats."""
    if not isinstance(v, list) or len(v) != 3:
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected [x, y, z]")
    return tuple(float(number(c, file, key, lo, hi)) for c in v)


def rgb(v, file, key):
    """``[r, g, b]``, each in [0, 1], as a tuple of floats."""
    if not isinstance(v, list) or len(v) != 3:
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected [r, g, b] in [0, 1]")
    return tuple(float(number(c, file, key, 0.0, 1.0)) for c in v)


def pair_m(v, file, key, what, lo, hi):
    """Two lengths in metres (each in ``[lo, hi]``) as a tuple of floats; ``what`` names them, e.g. ``[u, v]``."""
    if not isinstance(v, list) or len(v) != 2:
        raise SuiteError(f"{file}: {key} = {shown(v)}: expected {what} in metres")
    return tuple(float(number(x, file, key, lo, hi)) for x in v)


def unique_names(kind: str, items, file):
    """Refuse the first (alphabetically) name that two of ``items`` share (one pass: a suite may hold many)."""
    seen, dup = set(), set()
    for x in items:
        (dup if x.name in seen else seen).add(x.name)
    if dup:
        raise SuiteError(f"{file}: {kind}: duplicate name {sorted(dup)[0]!r}")


def beside(text: str, suite: Path) -> Path:
    """A path as written in the suite: absolute, or relative to the suite file's folder."""
    p = Path(text)  # made absolute without following links: a link loop is reported when the file is opened
    return p if p.is_absolute() else Path(os.path.normpath(suite.parent.absolute() / p))
