"""``--vary``, ``--set`` and ``--target`` values, and a suite's ``pareto`` list: parsed with one-line errors."""
from __future__ import annotations

import itertools
import math
import re

from realtime_model.settings import parse_value

from ..io.errors import InputError, shown
from ..records.vocabulary import CASE_METRICS, SWEEP_METRICS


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


def check_sweep_knobs(suite, vary, where: str = "--vary") -> None:
    """Refuse a varied knob that changes nothing a sweep measures, with one line.

    A sweep scores the real-time model's HDR luminance against the GT (through the map's LDR capture when
    an ``ldr.*`` knob varies). ``display.*`` changes only display-referred metrics, ``ldr.capture`` only
    whether a run's ladder has the capture step, and a stage's knobs nothing where no material of the suite
    needs the stage (``sh.*``: all metals; ``dp.*``, ``specular.*``, ``lut.*``: no specular lobe)."""
    from realtime_model.pipeline import stages_for
    stages = set(stages_for(suite.materials))
    if suite.images is not None:
        stages |= {"sh", "dual_paraboloid", "lut"}
    need = {"sh": "sh", "dp": "dual_paraboloid", "specular": "dual_paraboloid", "lut": "lut"}
    for key, _ in vary:
        group = key.partition(".")[0]
        if group == "display":
            raise InputError(f"{where} {key}: changes nothing a sweep scores (HDR luminance errors); display.* "
                             f"changes the display-referred metrics of a run: decorval run --set {key}=...")
        if key == "ldr.capture":
            raise InputError(f"{where} ldr.capture: changes nothing a sweep scores; vary ldr.exposure_ev, ldr.bits, "
                             f"ldr.itmo, ldr.boost, ldr.exponent or ldr.base to score the LDR capture")
        if group in need and need[group] not in stages:
            raise InputError(f"{where} {key}: changes nothing in this suite: none of its materials needs the "
                             f"{need[group]} stage ({'all are metals' if group == 'sh' else 'none has a specular lobe'})")


def parse_target(text: str) -> tuple:
    """``'p95_rel_error<=0.05 and display_code_diff<=1 where material=*lacquer,theta<=60'`` ->
    ``(("p95_rel_error", 0.05, scope), ("display_code_diff", 1.0, scope))``, ``scope`` the ``--only``
    conditions after ``where`` (:func:`validation.config.only.parse_only`; empty: every case). Cost metrics
    (``frame_ms``, ...) take no scope. One-line errors."""
    from .only import parse_only
    body, _, where = text.partition(" where ")
    scope = parse_only([where]) if where.strip() else ()
    out = []
    for part in re.split(r"\s+and\s+", body.strip()):
        m = re.fullmatch(r"\s*([a-z0-9_]+)\s*<=\s*([0-9.eE+-]+)\s*", part)
        if not m or m.group(1) not in SWEEP_METRICS:
            raise InputError(f"--target {shown(part)}: expected METRIC<=VALUE with METRIC one of "
                             f"{', '.join(SWEEP_METRICS)} (several joined by 'and', then 'where' and --only "
                             f"conditions, e.g. 'p95_rel_error<=0.05 and display_code_diff<=1 where theta<=60')")
        try:
            limit = float(m.group(2))
        except ValueError:
            limit = math.nan
        if not math.isfinite(limit) or limit < 0:
            raise InputError(f"--target {shown(part)}: VALUE must be a finite number >= 0")
        if scope and m.group(1) not in CASE_METRICS:
            raise InputError(f"--target {shown(text)}: {m.group(1)} is a cost of the whole suite; a 'where' scope "
                             f"applies to {', '.join(CASE_METRICS)}")
        out.append((m.group(1), limit, scope))
    return tuple(out)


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
