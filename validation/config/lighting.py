"""What lights a case: ``[[lights]]`` (virtual point and spot lights) and ``[[envmaps]]``.

Each env map is read when the suite is parsed, so that a bad map fails before anything renders.
"""
from __future__ import annotations

import math
import os

import numpy as np

from realtime_model.lights import PointLight, SpotLight

from ..io.errors import InputError
from . import bounds as B
from .checks import beside, boolean, check_name, number, required, shown, string, tables, unknown_keys, vec3
from .specs import EnvmapSpec, SuiteError


def load_lights(items, f) -> dict:
    """``[[lights]]`` (optional): ``{name: PointLight or SpotLight}``."""
    out = {}
    for k, t in tables(items, f, "lights"):
        kind = t.get("type")
        allowed = {"name", "type", "position", "intensity"} | ({"target", "cutoff_angle", "beam_width"}
                                                               if kind == "spot" else set())
        if kind not in ("spot", "point"):
            raise SuiteError(f"{f}: {k}type = {shown(kind)}: allowed: spot, point")
        unknown_keys(t, allowed, f, k)
        required(t, ("name", "position", "intensity") + (("target",) if kind == "spot" else ()), f, k)
        name = check_name(t["name"], f, k + "name")
        if name in out:
            raise SuiteError(f"{f}: {k}name = {shown(name)}: a light of that name is defined before; each name once")
        pos = vec3(t["position"], f, k + "position", -B.MAX_COORD_M, B.MAX_COORD_M)
        if pos[2] < B.MIN_LIGHT_Z_M:
            raise SuiteError(f"{f}: {k}position = {list(pos)}: the light must be above the decor "
                             f"(z >= {B.MIN_LIGHT_Z_M:g} m)")
        I = vec3(t["intensity"], f, k + "intensity", 0.0, B.MAX_INTENSITY)
        out[name] = PointLight(pos, I) if kind == "point" else _spot(t, pos, I, f, k)
    return out


def _spot(t: dict, pos: tuple, I: tuple, f, k) -> SpotLight:
    """The spot-only keys of one light (``k`` its prefix); Mitsuba's defaults where absent."""
    cutoff = float(number(t.get("cutoff_angle", SpotLight.cutoff_angle), f, k + "cutoff_angle", B.MIN_CUTOFF_DEG, 90.0,
                          hi_open=True))
    beam = t.get("beam_width")
    beam = None if beam is None else float(number(beam, f, k + "beam_width", 0.0, round(cutoff - B.MIN_RAMP_DEG, 9)))
    target = vec3(t["target"], f, k + "target", -B.MAX_COORD_M, B.MAX_COORD_M)
    if sum((a - b) ** 2 for a, b in zip(target, pos)) < B.MIN_SPOT_AXIS_M ** 2:
        raise SuiteError(f"{f}: {k}target = {list(target)}: must be at least {B.MIN_SPOT_AXIS_M:g} m from the "
                         f"position (the spot's axis)")
    return SpotLight(pos, target, I, cutoff, beam)


def load_envmaps(items, lights: dict, f, clamp_default: bool = False) -> list:
    """``[[envmaps]]`` (required, non-empty): EnvmapSpecs with their ``lights`` from ``lights``;
    ``clamp_default``: the suite's top-level ``clamp_bad_pixels`` (a table's own key wins)."""
    return [_envmap(e, lights, f, k, clamp_default) for k, e in tables(items, f, "envmaps", non_empty=True)]


def _envmap(e: dict, lights: dict, f, k, clamp_default: bool = False) -> EnvmapSpec:
    """One ``[[envmaps]]`` table (``k`` its prefix); the map file is read here."""
    from ..io.exr import read_envmap
    unknown_keys(e, {"name", "file", "rotation_deg", "lights", "clamp_bad_pixels", "sh", "dp", "kind", "ldr"}, f, k)
    required(e, ("name", "file"), f, k)
    file = beside(string(e["file"], f, k + "file"), f)
    if not os.path.lexists(file):
        raise SuiteError(f"{f}: {k}file = {shown(e['file'])}: no such file ({file})")
    clamp = boolean(e.get("clamp_bad_pixels", clamp_default), f, k + "clamp_bad_pixels")
    ldr = _ldr_frame(e, file, f, k)
    notices = []
    try:  # read it now: a bad map must not stop a run an hour in
        rgb = read_envmap(file, clamp, notices, ldr=ldr)
    except InputError as exc:
        raise SuiteError(f"{f}: {k}file: {exc}") from None
    names = e.get("lights", [])
    if not isinstance(names, list) or any(not isinstance(n, str) or n not in lights for n in names):
        raise SuiteError(f"{f}: {k}lights = {shown(names)}: expected a list of [[lights]] names "
                         f"(defined: {shown(', '.join(lights) or 'none', 200)})")
    if len(set(names)) != len(names) or len(names) > B.MAX_LIGHTS:
        raise SuiteError(f"{f}: {k}lights: {len(names)} names; each light once and at most {B.MAX_LIGHTS}")
    shining = tuple(lights[n] for n in names)
    # rows 1 .. the horizon: row 0 lies on the pole, where Mitsuba's sampling weight (sin theta) is 0
    if not np.any(rgb[1: (rgb.shape[0] + 1) // 2 + 1] >= B.MIN_PEAK_RADIANCE) and not any(map(lights_patch, shining)):
        raise SuiteError(f"{f}: {k}file: the map is black above the horizon (no texel >= {B.MIN_PEAK_RADIANCE:g} "
                         f"below the pole row) and no light of the env map reaches the patch, so the GT would be 0 "
                         f"and relative errors undefined (add a light to it)")
    from .engine import load_envmap_engine
    return EnvmapSpec(check_name(e["name"], f, k + "name"), file,
                      float(number(e.get("rotation_deg", 0.0), f, k + "rotation_deg", -B.MAX_TURN_DEG, B.MAX_TURN_DEG)),
                      shining, clamp, load_envmap_engine(e, f, k),
                      tuple(notices[0][x] for x in ("count", "most_negative", "threshold")) if notices else None, ldr)


def _ldr_frame(e: dict, file, f, k) -> tuple | None:
    """``kind = "ldr"`` (an 8-bit PNG or JPEG camera frame) and its optional ``ldr`` table (``itmo``, ``boost``,
    ``exponent``, ``base``: the model's inverse tone mapping, its defaults as in ``[settings] ldr``); None for
    ``kind = "hdr"`` (the default, an EXR)."""
    from realtime_model.settings import LDRSettings

    from ..io.exr import LDR_SUFFIXES
    kind = e.get("kind", "hdr")
    if kind not in ("hdr", "ldr"):
        raise SuiteError(f"{f}: {k}kind = {shown(kind)}: allowed: hdr (an OpenEXR radiance map), ldr (an 8-bit "
                         f"PNG or JPEG camera frame)")
    if kind == "hdr":
        if "ldr" in e:
            raise SuiteError(f"{f}: {k}ldr: only for kind = \"ldr\" (an 8-bit camera frame)")
        return None
    if not str(file).lower().endswith(LDR_SUFFIXES):
        raise SuiteError(f"{f}: {k}file: kind = \"ldr\" takes an 8-bit {', '.join(LDR_SUFFIXES)} camera frame")
    t = e.get("ldr", {})
    if not isinstance(t, dict):
        raise SuiteError(f"{f}: {k}ldr: expected a table (itmo, boost, exponent, base)")
    unknown_keys(t, {"itmo", "boost", "exponent", "base"}, f, k + "ldr.")
    try:
        s = LDRSettings(**t)
    except (TypeError, ValueError) as exc:
        raise SuiteError(f"{f}: {k}{exc}") from None
    return (s.itmo, float(s.boost), float(s.exponent), float(s.base))


def lights_patch(light) -> bool:
    """Whether ``light`` reaches the patch centre (the origin) with some intensity: a point light above the
    decor always does, a spot light when the origin lies inside its cutoff cone."""
    if max(light.intensity) <= 0:
        return False
    if not isinstance(light, SpotLight):
        return True
    axis = [t - p for t, p in zip(light.target, light.position)]
    to_patch = [-p for p in light.position]
    cos = sum(a * b for a, b in zip(axis, to_patch)) / math.sqrt(sum(a * a for a in axis)
                                                                 * sum(b * b for b in to_patch))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos)))) < light.cutoff_angle
