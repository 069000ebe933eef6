"""``--vary``, ``--set`` and ``--target`` values, and a suite's ``pareto`` list: parsed with one-line errors."""
from __future__ import annotations

import itertools
import math
import re

from realtime_model.settings import parse_value

from ..io.errors import InputError, shown
from ..records.vocabulary import SWEEP_METRICS


def parse_vary(items) -> list:
    """``["specular.samples=4,8", ...]`` -> ``[("specular.samples", [4, 8]), ...]`` (one-line errors)."""
    out = []
    for item in items:
        key, eq, vals = item.partition("=")
        key = key.strip()
        if not eq or not vals.strip():
            raise InputError(f"--vary {shown(item)}: expected KEY=V1,V2,..., e.g. specular.samples=8,16,32")
        try:
            out.append((key, [parse_value(key, v.strip()) for v in vals.split(",")]))
        except ValueError as exc:
            raise InputError(f"--vary {exc}") from None
    keys = [k for k, _ in out]
    if len(set(keys)) != len(keys):
        raise InputError("--vary: each key may be varied once")
    return out


#: The most combinations a ``--vary`` sweep or a suite's ``pareto`` may ask for.
MAX_COMBINATIONS = 4096


def check_combinations(settings, vary, where: str = "--vary") -> None:
    """Refuse, before anything renders, a sweep whose combinations are too many or not all legal settings.

    ``settings``: the base :class:`~realtime_model.settings.RealtimeSettings`; ``vary``: ``[(key, values)]``
    as :func:`parse_vary` gives; ``where`` starts the message (``--vary`` or ``FILE: pareto``). Each
    combination is built, because a knob's bounds can depend on another's (``dp.mip_levels`` on
    ``dp.resolution``)."""
    n = math.prod(len(v) for _, v in vary)
    if n > MAX_COMBINATIONS:
        raise InputError(f"{where}: {n} combinations; at most {MAX_COMBINATIONS}")
    keys = [k for k, _ in vary]
    for values in itertools.product(*[v for _, v in vary]):
        try:
            settings.with_overrides(dict(zip(keys, values)))
        except ValueError as exc:
            raise InputError(f"{where} {exc}") from None


def parse_target(text: str):
    """``'p95_rel_error<=0.02'`` -> ``("p95_rel_error", 0.02)``."""
    m = re.fullmatch(r"\s*([a-z0-9_]+)\s*<=\s*([0-9.eE+-]+)\s*", text)
    if not m or m.group(1) not in SWEEP_METRICS:
        raise InputError(f"--target {shown(text)}: expected METRIC<=VALUE with METRIC one of "
                         f"{', '.join(SWEEP_METRICS)}")
    try:
        limit = float(m.group(2))
    except ValueError:
        limit = math.nan
    if not math.isfinite(limit) or limit < 0:
        raise InputError(f"--target {shown(text)}: VALUE must be a finite number >= 0")
    return m.group(1), limit


def apply_sets(suite, sets):
    """The suite with ``--set KEY=VALUE`` overrides of its real-time settings (one-line errors)."""
    if not sets:
        return suite
    import dataclasses
    settings = settings_with_sets(suite.settings, sets)
    check_combinations(settings, suite.pareto, f"{suite.path}: pareto (with --set)")
    return dataclasses.replace(suite, settings=settings)


def settings_with_sets(settings, sets):
    """Real-time ``settings`` with ``--set KEY=VALUE`` overrides (one-line errors)."""
    flat = {}
    for item in sets:
        key, eq, text = item.partition("=")
        if not eq:
            raise InputError(f"--set {shown(item)}: expected KEY=VALUE, e.g. specular.samples=64")
        try:
            flat[key.strip()] = parse_value(key.strip(), text.strip())
        except ValueError as exc:
            raise InputError(f"--set {exc}") from None
    try:
        return settings.with_overrides(flat)
    except ValueError as exc:
        raise InputError(f"--set {exc}") from None
