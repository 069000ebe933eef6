"""What lights a case: ``[[lights]]`` (virtual point and spot lights) and ``[[envmaps]]``.

Each env map is read when the suite is parsed, so that a bad map fails before anything renders.
"""
from __future__ import annotations

from realtime_model.lights import PointLight, SpotLight

from ..io.errors import InputError
from .checks import beside, boolean, number, required, string, tables, unknown_keys, vec3
from .specs import EnvmapSpec, SuiteError


def load_lights(items, f) -> dict:
    """``[[lights]]`` (optional): ``{name: PointLight or SpotLight}``."""
    out = {}
    for k, t in tables(items, f, "lights"):
        kind = t.get("type")
        allowed = {"name", "type", "position", "intensity"} | ({"target", "cutoff_angle", "beam_width"}
                                                               if kind == "spot" else set())
        if kind not in ("spot", "point"):
            raise SuiteError(f"{f}: {k}type = {kind!r}: allowed: spot, point")
        unknown_keys(t, allowed, f, k)
        required(t, ("name", "position", "intensity") + (("target",) if kind == "spot" else ()), f, k)
        name = string(t["name"], f, k + "name")
        pos = vec3(t["position"], f, k + "position")
        if pos[2] <= 0:
            raise SuiteError(f"{f}: {k}position = {list(pos)}: the light must be above the decor (z > 0)")
        I = vec3(t["intensity"], f, k + "intensity", lo=0.0)
        out[name] = PointLight(pos, I) if kind == "point" else _spot(t, pos, I, f, k)
    return out


def _spot(t: dict, pos: tuple, I: tuple, f, k) -> SpotLight:
    """The spot-only keys of one light (``k`` its prefix); Mitsuba's defaults where absent."""
    cutoff = float(number(t.get("cutoff_angle", 20.0), f, k + "cutoff_angle", 0.0, 90.0, hi_open=True))
    beam = t.get("beam_width")
    beam = None if beam is None else float(number(beam, f, k + "beam_width", 0.0, cutoff, hi_open=True))
    return SpotLight(pos, vec3(t["target"], f, k + "target"), I, cutoff, beam)


def load_envmaps(items, lights: dict, f) -> list:
    """``[[envmaps]]`` (required, non-empty): EnvmapSpecs with their ``lights`` from ``lights``."""
    return [_envmap(e, lights, f, k) for k, e in tables(items, f, "envmaps", non_empty=True)]


def _envmap(e: dict, lights: dict, f, k) -> EnvmapSpec:
    """One ``[[envmaps]]`` table (``k`` its prefix); the map file is read here."""
    from ..io.exr import read_envmap
    unknown_keys(e, {"name", "file", "rotation_deg", "lights", "clamp_bad_pixels"}, f, k)
    required(e, ("name", "file"), f, k)
    file = beside(string(e["file"], f, k + "file"), f)
    if not file.is_file():
        raise SuiteError(f"{f}: {k}file = {e['file']!r}: no such file ({file})")
    clamp = boolean(e.get("clamp_bad_pixels", False), f, k + "clamp_bad_pixels")
    try:  # read it now: a bad map must not stop a run an hour in
        read_envmap(file, clamp)
    except InputError as exc:
        raise SuiteError(f"{f}: {k}file: {exc}") from None
    names = e.get("lights", [])
    if not isinstance(names, list) or any(n not in lights for n in names):
        raise SuiteError(f"{f}: {k}lights = {names!r}: expected a list of [[lights]] names "
                         f"(defined: {', '.join(lights) or 'none'})")
    return EnvmapSpec(string(e["name"], f, k + "name"), file,
                      float(number(e.get("rotation_deg", 0.0), f, k + "rotation_deg")),
                      tuple(lights[n] for n in names), clamp)
