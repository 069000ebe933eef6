"""``--vary``, ``--set`` and ``--target`` values, and a suite's ``pareto`` list: parsed with one-line errors."""
from __future__ import annotations

import re

from realtime_model.settings import parse_value

from ..io.errors import InputError
from ..records.vocabulary import SWEEP_METRICS


def parse_vary(items) -> list:
    """``["specular.samples=4,8", ...]`` -> ``[("specular.samples", [4, 8]), ...]`` (one-line errors)."""
    out = []
    for item in items:
        key, eq, vals = item.partition("=")
        key = key.strip()
        if not eq or not vals.strip():
            raise InputError(f"--vary {item!r}: expected KEY=V1,V2,..., e.g. specular.samples=8,16,32")
        try:
            out.append((key, [parse_value(key, v.strip()) for v in vals.split(",")]))
        except ValueError as exc:
            raise InputError(f"--vary {exc}") from None
    keys = [k for k, _ in out]
    if len(set(keys)) != len(keys):
        raise InputError("--vary: each key may be varied once")
    return out


def parse_target(text: str):
    """``'p95_rel_error<=0.02'`` -> ``("p95_rel_error", 0.02)``."""
    m = re.fullmatch(r"\s*([a-z0-9_]+)\s*<=\s*([0-9.eE+-]+)\s*", text)
    if not m or m.group(1) not in SWEEP_METRICS:
        raise InputError(f"--target {text!r}: expected METRIC<=VALUE with METRIC one of {', '.join(SWEEP_METRICS)}")
    return m.group(1), float(m.group(2))


def apply_sets(suite, sets):
    """The suite with ``--set KEY=VALUE`` overrides of its real-time settings (one-line errors)."""
    if not sets:
        return suite
    import dataclasses
    flat = {}
    for item in sets:
        key, eq, text = item.partition("=")
        if not eq:
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. specular.samples=64")
        try:
            flat[key.strip()] = parse_value(key.strip(), text.strip())
        except ValueError as exc:
            raise InputError(f"--set {exc}") from None
    try:
        return dataclasses.replace(suite, settings=suite.settings.with_overrides(flat))
    except ValueError as exc:
        raise InputError(f"--set {exc}") from None
