"""Image cases: ``[[decors]]`` (decor materials as maps) and ``[images]`` (decor x envmap x view).

A decor's map folder is read when the suite is parsed, so that a bad map fails before anything
renders; the procedural decors are made later (:mod:`validation.cases.decor`).
"""
from __future__ import annotations

import os

from realtime_model.lights import SpotLight

from ..io.errors import InputError
from . import bounds as B
from .checks import beside, check_name, number, pair_m, required, rgb, shown, string, tables, unknown_keys, vec3
from .materials import conductor_names
from .names import PROCEDURAL_DECORS, VIEW_NAMES
from .specs import DecorSpec, ImagesSpec, SuiteError, ViewSpec


def load_decors(items, f) -> dict:
    """``[[decors]]`` (optional): ``{name: DecorSpec}``."""
    out = {}
    for k, d in tables(items, f, "decors"):
        unknown_keys(d, {"name", "procedural", "resolution", "seed", "maps", "repeat_m", "height_scale_m",
                         "base_color", "roughness", "metallic", "conductor"}, f, k)
        required(d, ("name",), f, k)
        name = check_name(d["name"], f, k + "name")
        if ("procedural" in d) == ("maps" in d):
            raise SuiteError(f"{f}: {k[:-1]}: give exactly one of procedural "
                             f"(one of {', '.join(PROCEDURAL_DECORS)}) or maps (a folder)")
        uniform = _uniform(d, f, k)
        cond = d.get("conductor")
        if cond is not None:
            cond = string(cond, f, k + "conductor")
            if cond not in conductor_names():
                raise SuiteError(f"{f}: {k}conductor = {shown(cond)}: not a measured conductor of Mitsuba")
        out[name] = (_procedural(d, name, cond, f, k) if "procedural" in d
                     else _folder(d, name, uniform, cond, f, k))
    return out


def _uniform(d: dict, f, k) -> tuple:
    """The uniform fallbacks of one decor: ``((key, value), ...)`` for the maps its folder may lack."""
    uniform = []
    if "base_color" in d:
        uniform.append(("base_color", rgb(d["base_color"], f, k + "base_color")))
    for key in ("roughness", "metallic"):
        if key in d:
            uniform.append((key, float(number(d[key], f, k + key, 0.0, 1.0))))
    return tuple(uniform)


def _procedural(d: dict, name: str, cond, f, k) -> DecorSpec:
    """A procedural decor (its maps are made when rendered)."""
    proc = string(d["procedural"], f, k + "procedural")
    if proc not in PROCEDURAL_DECORS:
        raise SuiteError(f"{f}: {k}procedural = {shown(proc)}: allowed: {', '.join(PROCEDURAL_DECORS)}")
    res = int(number(d.get("resolution", DecorSpec.resolution), f, k + "resolution", 8, 4096, integer=True))
    seed = int(number(d.get("seed", DecorSpec.seed), f, k + "seed", 0, B.MAX_SEED, integer=True))
    return DecorSpec(name, proc, res, seed, conductor=cond)


def _folder(d: dict, name: str, uniform: tuple, cond, f, k) -> DecorSpec:
    """A decor of user maps; the folder is read here."""
    from ..io.maps import load_maps
    folder = beside(string(d["maps"], f, k + "maps"), f)
    if not os.path.lexists(folder):
        raise SuiteError(f"{f}: {k}maps = {shown(d['maps'])}: no such folder ({folder})")
    rep = pair_m(d.get("repeat_m", list(DecorSpec.repeat_m)), f, k + "repeat_m", "[u, v]", *B.REPEAT_RANGE_M)
    hs = d.get("height_scale_m")
    hs = None if hs is None else float(number(hs, f, k + "height_scale_m", 0.0, B.MAX_HEIGHT_SCALE_M))
    spec = DecorSpec(name, None, DecorSpec.resolution, DecorSpec.seed, folder, rep, hs, uniform, cond)
    try:  # read the maps now: sizes, channels, missing values
        load_maps(spec.maps, spec.name, spec.repeat_m, dict(spec.uniform), spec.height_scale_m)
    except (ValueError, InputError) as exc:
        raise SuiteError(f"{f}: {k}maps: {exc}") from None
    return spec


def load_views(items, lights: dict, f) -> dict:
    """``[[views]]`` (optional): ``{name: ViewSpec}``, each an eye position (``eye = [x, y, z]``, metres above the
    table) and an optional ``light``, the name of a spot light of ``[[lights]]`` (the flashlight)."""
    out = {}
    for k, t in tables(items, f, "views"):
        unknown_keys(t, {"name", "eye", "light"}, f, k)
        required(t, ("name", "eye"), f, k)
        name = check_name(t["name"], f, k + "name")
        if name in out or name in VIEW_NAMES:
            raise SuiteError(f"{f}: {k}name = {shown(name)}: a view of that name exists (the presets: "
                             f"{', '.join(VIEW_NAMES)}); each name once")
        eye = vec3(t["eye"], f, k + "eye", -B.MAX_COORD_M, B.MAX_COORD_M)
        if eye[2] < B.MIN_EYE_Z_M:
            raise SuiteError(f"{f}: {k}eye = {list(eye)}: the eye looks at the table from above it "
                             f"(z >= {B.MIN_EYE_Z_M:g} m)")
        light = t.get("light")
        if light is not None and (not isinstance(light, str) or light not in lights):
            raise SuiteError(f"{f}: {k}light = {shown(light)}: the name of one of [[lights]] "
                             f"(defined: {shown(', '.join(lights) or 'none', 200)})")
        if light is not None and not isinstance(lights[light], SpotLight):
            raise SuiteError(f"{f}: {k}light = {shown(light)}: a view's light is a spot light (the tracked "
                             f"flashlight); a point light belongs to an env map's lights")
        out[name] = ViewSpec(name, tuple(float(x) for x in eye), lights[light] if light else None)
    return out


def load_images(tab, decors: dict, envs: list, f, views: dict | None = None):
    """``[images]`` (optional): the ImagesSpec, or None.

    Its names refer to ``decors`` (or the procedural decors), ``envs`` and the views: the named presets
    and the suite's ``[[views]]`` (``views``, from :func:`load_views`).
    """
    views = views or {}
    if tab is None:
        return None
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: images: expected a table [images]")
    unknown_keys(tab, {"decors", "envmaps", "views", "width", "spp", "table_size_m", "noise_target"}, f,
                 "images.")

    def names(key, allowed, what):
        v = tab.get(key)
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
            raise SuiteError(f"{f}: images.{key}: expected a non-empty list of {what} "
                             f"(allowed: {', '.join(allowed)})")
        bad = [x for x in v if x not in allowed]
        if bad:
            raise SuiteError(f"{f}: images.{key}: {shown(bad[0])} is not one of {', '.join(allowed)}")
        return tuple(v)
    ds = names("decors", list(dict.fromkeys([*decors, *PROCEDURAL_DECORS])), "decors")
    specs = tuple(decors[d] if d in decors else DecorSpec(d, d) for d in ds)
    ev = names("envmaps", [e.name for e in envs], "[[envmaps]] names")
    vw = names("views", list(VIEW_NAMES) + list(views), "views (presets or [[views]] names)")
    width = int(number(tab.get("width", ImagesSpec.width), f, "images.width", 8, B.MAX_FILM_SIDE, integer=True))
    spp = int(number(tab.get("spp", ImagesSpec.spp), f, "images.spp", 2, B.MAX_SPP, integer=True))
    ts = pair_m(tab.get("table_size_m", list(ImagesSpec.table_size_m)), f, "images.table_size_m", "[width, depth]",
                *B.TABLE_RANGE_M)
    if width * ts[1] / ts[0] > B.MAX_FILM_SIDE:  # the film's height follows the table's aspect
        raise SuiteError(f"{f}: images.table_size_m = {list(ts)}: with width = {width} the film would be "
                         f"{round(width * ts[1] / ts[0])} pixels high; at most {B.MAX_FILM_SIDE}")
    target = float(number(tab.get("noise_target", ImagesSpec.noise_target), f, "images.noise_target", 1e-4, 1.0))
    return ImagesSpec(specs, tuple(e for e in envs if e.name in ev), vw, width, spp, ts, target,
                      tuple(views[v] for v in vw if v in views))
