"""Suite files (TOML): parsing and validation with one clear error line per problem.

A suite lists materials, environment maps and a sweep of view angles; its
cases are the product materials x envmaps x theta x phi. Keys::

    name = "quick"                 # required
    spp = 1024                     # GT samples per pixel (required, >= 2)
    gt_pixels = 32                 # optional: film side of a GT render
    ladder = true                  # optional: evaluate the approximation ladder of every case
    pareto = ["specular.samples=8,32,128", "dp.resolution=128,256"]
                                   # optional: a speed-accuracy sweep on the run's own GT
    [settings]                     # optional: real-time model knobs (realtime_model.settings)
    specular.samples = 32          #   dotted keys, or sub-tables such as [settings.specular]
    [[envmaps]]
    name = "interior"
    file = "../envmaps/interior.exr"  # relative to the suite file, or absolute
    rotation_deg = 0.0             # about +Z, optional
      lights = ["flashlight"]      # optional: names of [[lights]] that shine with this map
      clamp_bad_pixels = false     # optional: clamp NaN/inf/negative pixels instead of refusing the map
    [[lights]]                     # optional: virtual lights (W/sr, metres; Mitsuba's point/spot)
    name = "flashlight"
    type = "spot"                  # "spot" or "point"
    position = [0.3, -0.2, 0.8]
    target = [0.0, 0.0, 0.0]       # spot only
    intensity = [2.0, 2.0, 2.0]    # radiant intensity, W/sr
    cutoff_angle = 20.0            # spot only, degrees (Mitsuba's default)
    beam_width = 15.0              # spot only, optional (default 0.75 cutoff_angle)
    [[materials]]
    name = "oak_satin"
    base_color = [0.45, 0.30, 0.18]  # linear Rec.709, each in [0, 1]
    roughness = 0.45               # perceptual roughness in [0, 1] (alpha = roughness^2)
    metallic = 0.0                 # in [0, 1]
      physical = { conductor = "Cr" }  # optional: the physical counterpart (validation.gt.physical):
                                   #   ior (coating, default 1.5), conductor (a Mitsuba material
                                   #   name) or eta and k ([r, g, b] each; needed when metallic > 0)
    physical = true                # optional: also render GT with the physical BSDFs (model error)
    stability = false              # optional: run the stability checks (validation.cases.stability) into the report
    [[decors]]                     # optional: decor materials as maps (validation.io.maps, validation.cases.decor)
    name = "my_oak"
    maps = "../decor/my_oak"       # a folder of maps, or procedural = "wood_knot" (+ resolution, seed)
    repeat_m = [0.3, 0.3]          # physical size of one texture repeat (metres)
    height_scale_m = 0.0005        # metres per unit of height.png/exr (if the folder has one)
    roughness = 0.5                # uniform fallbacks for maps the folder lacks
    conductor = "Cr"               # optional: the metal of its metallic texels (physical counterpart)
    [images]                       # optional: image cases (decor x envmap x view)
    decors = ["my_oak", "tile_grout"]  # [[decors]] names or procedural names
    envmaps = ["interior"]
    views = ["top_light_down", "fig6_cam70_light45", "grazing_80", "grazing_85"]
    width = 96                     # film width in pixels (height from the table's aspect)
    spp = 256
    table_size_m = [1.2, 0.7]
    noise_target = 0.05            # median per-pixel GT relative standard error to aim for
    [sweep]
    theta_deg = [0, 30, 60, 75, 85]  # each in [0, 90)
    phi_deg = [0, 90, 180, 270]
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from realtime_model.pipeline import Material, RealtimeSettings

from ..io.errors import InputError
from .names import PROCEDURAL_DECORS, VIEW_NAMES


class SuiteError(InputError):
    """A bad suite file; the message is one line naming file, key and what is allowed."""


@dataclass(frozen=True)
class PhysicalSpec:
    """The physical counterpart of one material (:mod:`validation.gt.physical`).

    ``ior`` is the coating's index (dielectric part); ``conductor`` a Mitsuba material name, or
    ``eta``/``k`` RGB triples, for the metallic part (required when metallic > 0).
    """

    ior: float = 1.5
    conductor: str | None = None
    eta: tuple | None = None
    k: tuple | None = None

    @property
    def has_conductor(self) -> bool:
        return self.conductor is not None or self.eta is not None


@dataclass(frozen=True)
class EnvmapSpec:
    """An environment: the captured map and the virtual lights that shine with it."""

    name: str
    file: Path
    rotation_deg: float = 0.0
    lights: tuple = ()
    clamp_bad_pixels: bool = False  # NaN/inf/negative pixels clamped instead of refused


@dataclass(frozen=True)
class Case:
    material: Material
    envmap: EnvmapSpec
    theta_deg: float
    phi_deg: float

    @property
    def key(self) -> tuple:
        return (self.material.name, self.envmap.name, float(self.theta_deg), float(self.phi_deg))


@dataclass(frozen=True)
class DecorSpec:
    """A decor of maps: procedural (``procedural`` name, ``resolution``, ``seed``) or a ``maps`` folder."""

    name: str
    procedural: str | None = None
    resolution: int = 256
    seed: int = 1
    maps: Path | None = None
    repeat_m: tuple = (0.3, 0.3)
    height_scale_m: float | None = None
    uniform: tuple = ()  # ((key, value), ...) fallbacks for absent maps
    conductor: str | None = None  # the measured conductor of the metal parts (physical counterpart)

    @property
    def physical_conductor(self) -> str | None:
        """The conductor of the physical counterpart: the given one, or chromium for the procedural rust."""
        return self.conductor or ("Cr" if self.procedural == "rusted_metal" else None)


@dataclass(frozen=True)
class ImagesSpec:
    decors: tuple
    envmaps: tuple
    views: tuple
    width: int = 96
    spp: int = 256
    table_size_m: tuple = (1.2, 0.7)
    noise_target: float = 0.05


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    spp: int
    gt_pixels: int
    envmaps: tuple
    materials: tuple
    theta_deg: tuple
    phi_deg: tuple
    settings: RealtimeSettings = field(default_factory=RealtimeSettings)
    ladder: bool = True
    pareto: tuple = ()
    physical: bool = True
    physical_specs: tuple = ()  # ((material name, PhysicalSpec or None), ...)
    images: ImagesSpec | None = None
    stability: bool = False

    def physical_spec(self, material_name: str):
        """The physical counterpart of a material, or None (no conductor given for a metal, or physical off)."""
        if not self.physical:
            return None
        return dict(self.physical_specs).get(material_name)

    def cases(self) -> list[Case]:
        """All cases, envmap-major (so that each map's precomputation is reused)."""
        return [Case(m, e, t, p) for e in self.envmaps for m in self.materials
                for t in self.theta_deg for p in self.phi_deg]


def _num(v, file, key, lo=None, hi=None, hi_open=False, integer=False):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not math.isfinite(float(v)):
        raise SuiteError(f"{file}: {key} = {v!r}: expected {'an integer' if integer else 'a number'}")
    if lo is not None and v < lo or hi is not None and (v >= hi if hi_open else v > hi):
        rng = f"[{lo}, {hi}{')' if hi_open else ']'}" if hi is not None else f">= {lo}"
        raise SuiteError(f"{file}: {key} = {v!r}: must be in {rng}")
    return v


def _str(v, file, key):
    if not isinstance(v, str) or not v:
        raise SuiteError(f"{file}: {key} = {v!r}: expected a non-empty string")
    return v


def _unknown(table: dict, allowed: set, file, where):
    extra = sorted(set(table) - allowed)
    if extra:
        raise SuiteError(f"{file}: {where}{extra[0]}: unknown key (allowed: {', '.join(sorted(allowed))})")


def _vec3(v, file, key, lo=None):
    if not isinstance(v, list) or len(v) != 3:
        raise SuiteError(f"{file}: {key} = {v!r}: expected [x, y, z]")
    return tuple(float(_num(c, file, key, lo)) for c in v)


def _load_lights(items, file) -> dict:
    from realtime_model.lights import PointLight, SpotLight
    if not isinstance(items, list):
        raise SuiteError(f"{file}: lights: expected an array of tables [[lights]]")
    out = {}
    for i, t in enumerate(items):
        k = f"lights[{i}]."
        kind = t.get("type")
        allowed = {"name", "type", "position", "intensity"} | ({"target", "cutoff_angle", "beam_width"}
                                                               if kind == "spot" else set())
        if kind not in ("spot", "point"):
            raise SuiteError(f"{file}: {k}type = {kind!r}: allowed: spot, point")
        _unknown(t, allowed, file, k)
        for req in ("name", "position", "intensity") + (("target",) if kind == "spot" else ()):
            if req not in t:
                raise SuiteError(f"{file}: {k}{req}: required key missing")
        name = _str(t["name"], file, k + "name")
        pos = _vec3(t["position"], file, k + "position")
        if pos[2] <= 0:
            raise SuiteError(f"{file}: {k}position = {list(pos)}: the light must be above the decor (z > 0)")
        I = _vec3(t["intensity"], file, k + "intensity", lo=0.0)
        if kind == "point":
            out[name] = PointLight(pos, I)
        else:
            cutoff = float(_num(t.get("cutoff_angle", 20.0), file, k + "cutoff_angle", 0.0, 90.0, hi_open=True))
            beam = t.get("beam_width")
            beam = None if beam is None else float(_num(beam, file, k + "beam_width", 0.0, cutoff, hi_open=True))
            out[name] = SpotLight(pos, _vec3(t["target"], file, k + "target"), I, cutoff, beam)
    return out


def conductor_names() -> list[str]:
    """Names of the measured conductors that ship with Mitsuba (``data/ior/<name>.eta.spd``)."""
    import importlib.util
    spec = importlib.util.find_spec("mitsuba")
    d = Path(spec.origin).parent / "data" / "ior" if spec and spec.origin else None
    if d is None or not d.is_dir():
        return []
    return sorted(p.name[: -len(".eta.spd")] for p in d.glob("*.eta.spd") if (d / (p.name[:-8] + ".k.spd")).exists())


def _load_physical(tab, metallic: float, f, key):
    """The PhysicalSpec of a material (None when a metal has no conductor)."""
    if tab is None:
        return PhysicalSpec() if metallic == 0.0 else None
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: {key} = {tab!r}: expected a table such as {{ conductor = \"Cr\" }}")
    _unknown(tab, {"ior", "conductor", "eta", "k"}, f, key + ".")
    ior = float(_num(tab.get("ior", 1.5), f, key + ".ior", 1.0, 4.0))
    cond = tab.get("conductor")
    if cond is not None:
        cond = _str(cond, f, key + ".conductor")
        names = conductor_names()
        if cond not in names:
            raise SuiteError(f"{f}: {key}.conductor = {cond!r}: not a measured conductor of Mitsuba "
                             f"(e.g. {', '.join(n for n in ('Al', 'Ag', 'Au', 'Cr', 'Cu', 'W') if n in names)})")
    eta = k = None
    if ("eta" in tab) != ("k" in tab):
        raise SuiteError(f"{f}: {key}: eta and k go together")
    if "eta" in tab:
        if cond is not None:
            raise SuiteError(f"{f}: {key}: give either conductor or eta and k, not both")
        eta = _vec3(tab["eta"], f, key + ".eta", lo=0.0)
        k = _vec3(tab["k"], f, key + ".k", lo=0.0)
    spec = PhysicalSpec(ior, cond, eta, k)
    if metallic > 0.0 and not spec.has_conductor:
        raise SuiteError(f"{f}: {key}: metallic = {metallic:g} needs conductor (a name) or eta and k")
    return spec


def load_suite(path) -> Suite:
    """Parse and validate a suite file; raise :class:`SuiteError` (one line) on any problem."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SuiteError(f"{path}: no such suite file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: not valid TOML ({exc})") from None
    f = path
    _unknown(data, {"name", "spp", "gt_pixels", "ladder", "pareto", "physical", "settings", "envmaps", "lights",
                    "materials", "sweep", "decors", "images", "stability"}, f, "")
    for req in ("name", "spp", "envmaps", "materials", "sweep"):
        if req not in data:
            raise SuiteError(f"{f}: {req}: required key missing")
    name = _str(data["name"], f, "name")
    spp = _num(data["spp"], f, "spp", lo=2, integer=True)
    gt_pixels = _num(data.get("gt_pixels", 32), f, "gt_pixels", lo=4, hi=1024, integer=True)
    ladder = data.get("ladder", True)
    if not isinstance(ladder, bool):
        raise SuiteError(f"{f}: ladder = {ladder!r}: expected true or false")
    stability = data.get("stability", False)
    if not isinstance(stability, bool):
        raise SuiteError(f"{f}: stability = {stability!r}: expected true or false")
    physical_on = data.get("physical", True)
    if not isinstance(physical_on, bool):
        raise SuiteError(f"{f}: physical = {physical_on!r}: expected true or false")
    pareto = data.get("pareto", [])
    if not isinstance(pareto, list) or not all(isinstance(x, str) for x in pareto):
        raise SuiteError(f"{f}: pareto = {pareto!r}: expected a list of \"KEY=V1,V2,...\" strings")
    try:
        from .vary import parse_vary
        pareto_vary = tuple((k, tuple(v)) for k, v in parse_vary(pareto))
    except InputError as exc:
        raise SuiteError(f"{f}: pareto: {str(exc).removeprefix('--vary ')}") from None

    lights = _load_lights(data.get("lights", []), f)
    envs = []
    if not isinstance(data["envmaps"], list) or not data["envmaps"]:
        raise SuiteError(f"{f}: envmaps: expected a non-empty array of tables [[envmaps]]")
    for i, e in enumerate(data["envmaps"]):
        k = f"envmaps[{i}]."
        _unknown(e, {"name", "file", "rotation_deg", "lights", "clamp_bad_pixels"}, f, k)
        for req in ("name", "file"):
            if req not in e:
                raise SuiteError(f"{f}: {k}{req}: required key missing")
        file = Path(_str(e["file"], f, k + "file"))
        file = file if file.is_absolute() else (path.parent / file).resolve()
        if not file.is_file():
            raise SuiteError(f"{f}: {k}file = {e['file']!r}: no such file ({file})")
        clamp = e.get("clamp_bad_pixels", False)
        if not isinstance(clamp, bool):
            raise SuiteError(f"{f}: {k}clamp_bad_pixels = {clamp!r}: expected true or false")
        from ..io.exr import read_envmap
        try:  # read it now: a bad map must not stop a run an hour in
            read_envmap(file, clamp)
        except InputError as exc:
            raise SuiteError(f"{f}: {k}file: {exc}") from None
        names = e.get("lights", [])
        if not isinstance(names, list) or any(n not in lights for n in names):
            raise SuiteError(f"{f}: {k}lights = {names!r}: expected a list of [[lights]] names "
                             f"(defined: {', '.join(lights) or 'none'})")
        envs.append(EnvmapSpec(_str(e["name"], f, k + "name"), file,
                               float(_num(e.get("rotation_deg", 0.0), f, k + "rotation_deg")),
                               tuple(lights[n] for n in names), clamp))

    mats, specs = [], []
    if not isinstance(data["materials"], list) or not data["materials"]:
        raise SuiteError(f"{f}: materials: expected a non-empty array of tables [[materials]]")
    for i, m in enumerate(data["materials"]):
        k = f"materials[{i}]."
        _unknown(m, {"name", "base_color", "roughness", "metallic", "physical"}, f, k)
        for req in ("name", "base_color", "roughness", "metallic"):
            if req not in m:
                raise SuiteError(f"{f}: {k}{req}: required key missing")
        bc = m["base_color"]
        if not isinstance(bc, list) or len(bc) != 3:
            raise SuiteError(f"{f}: {k}base_color = {bc!r}: expected [r, g, b] in [0, 1]")
        bc = tuple(float(_num(c, f, k + "base_color", 0.0, 1.0)) for c in bc)
        mats.append(Material(_str(m["name"], f, k + "name"), bc,
                             float(_num(m["roughness"], f, k + "roughness", 0.0, 1.0)),
                             float(_num(m["metallic"], f, k + "metallic", 0.0, 1.0))))
        specs.append((mats[-1].name, _load_physical(m.get("physical"), mats[-1].metallic, f, k + "physical")))
    for kind, items in (("envmaps", envs), ("materials", mats)):
        names = [x.name for x in items]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise SuiteError(f"{f}: {kind}: duplicate name {sorted(dup)[0]!r}")

    sw = data["sweep"]
    if not isinstance(sw, dict):
        raise SuiteError(f"{f}: sweep: expected a table [sweep]")
    _unknown(sw, {"theta_deg", "phi_deg"}, f, "sweep.")
    angles = {}
    for key, hi in (("theta_deg", 90.0), ("phi_deg", None)):
        v = sw.get(key, [0.0] if key == "phi_deg" else None)
        if not isinstance(v, list) or not v:
            raise SuiteError(f"{f}: sweep.{key}: expected a non-empty list of degrees")
        angles[key] = tuple(float(_num(a, f, f"sweep.{key}", 0.0 if hi else None, hi, hi_open=True)) for a in v)

    settings_tab = data.get("settings", {})
    if not isinstance(settings_tab, dict):
        raise SuiteError(f"{f}: settings: expected a table [settings]")
    try:
        settings = RealtimeSettings.from_dict(settings_tab)
    except (TypeError, ValueError) as exc:
        raise SuiteError(f"{f}: settings.{exc}") from None
    decors = _load_decors(data.get("decors", []), path, f)
    images = _load_images(data.get("images"), decors, envs, f)
    return Suite(name, path.resolve(), int(spp), int(gt_pixels), tuple(envs), tuple(mats),
                 angles["theta_deg"], angles["phi_deg"], settings, ladder, pareto_vary, physical_on, tuple(specs),
                 images, stability)


def _load_decors(items, path: Path, f) -> dict:
    from ..io.maps import load_maps
    PROCEDURAL = PROCEDURAL_DECORS
    if not isinstance(items, list):
        raise SuiteError(f"{f}: decors: expected an array of tables [[decors]]")
    out = {}
    for i, d in enumerate(items):
        k = f"decors[{i}]."
        _unknown(d, {"name", "procedural", "resolution", "seed", "maps", "repeat_m", "height_scale_m",
                     "base_color", "roughness", "metallic", "conductor"}, f, k)
        if "name" not in d:
            raise SuiteError(f"{f}: {k}name: required key missing")
        name = _str(d["name"], f, k + "name")
        if ("procedural" in d) == ("maps" in d):
            raise SuiteError(f"{f}: {k[:-1]}: give exactly one of procedural (one of {', '.join(PROCEDURAL)}) "
                             f"or maps (a folder)")
        uniform = []
        if "base_color" in d:
            bc = d["base_color"]
            if not isinstance(bc, list) or len(bc) != 3:
                raise SuiteError(f"{f}: {k}base_color = {bc!r}: expected [r, g, b] in [0, 1]")
            uniform.append(("base_color", tuple(float(_num(c, f, k + "base_color", 0.0, 1.0)) for c in bc)))
        for key in ("roughness", "metallic"):
            if key in d:
                uniform.append((key, float(_num(d[key], f, k + key, 0.0, 1.0))))
        cond = d.get("conductor")
        if cond is not None:
            cond = _str(cond, f, k + "conductor")
            if cond not in conductor_names():
                raise SuiteError(f"{f}: {k}conductor = {cond!r}: not a measured conductor of Mitsuba")
        if "procedural" in d:
            proc = _str(d["procedural"], f, k + "procedural")
            if proc not in PROCEDURAL:
                raise SuiteError(f"{f}: {k}procedural = {proc!r}: allowed: {', '.join(PROCEDURAL)}")
            res = int(_num(d.get("resolution", 256), f, k + "resolution", 8, 4096, integer=True))
            seed = int(_num(d.get("seed", 1), f, k + "seed", 0, integer=True))
            out[name] = DecorSpec(name, proc, res, seed, conductor=cond)
            continue
        folder = Path(_str(d["maps"], f, k + "maps"))
        folder = folder if folder.is_absolute() else (path.parent / folder).resolve()
        if not folder.is_dir():
            raise SuiteError(f"{f}: {k}maps = {d['maps']!r}: no such folder ({folder})")
        rep = d.get("repeat_m", [0.3, 0.3])
        if not isinstance(rep, list) or len(rep) != 2:
            raise SuiteError(f"{f}: {k}repeat_m = {rep!r}: expected [u, v] in metres")
        rep = tuple(float(_num(x, f, k + "repeat_m", 1e-4)) for x in rep)
        hs = d.get("height_scale_m")
        hs = None if hs is None else float(_num(hs, f, k + "height_scale_m", 0.0))
        spec = DecorSpec(name, None, 256, 1, folder, rep, hs, tuple(uniform), cond)
        try:  # read the maps now: sizes, channels, missing values
            load_maps(spec.maps, spec.name, spec.repeat_m, dict(spec.uniform), spec.height_scale_m)
        except (ValueError, InputError) as exc:
            raise SuiteError(f"{f}: {k}maps: {exc}") from None
        out[name] = spec
    return out


def _load_images(tab, decors: dict, envs: list, f):
    PROCEDURAL, NAMED_VIEWS = PROCEDURAL_DECORS, VIEW_NAMES
    if tab is None:
        return None
    if not isinstance(tab, dict):
        raise SuiteError(f"{f}: images: expected a table [images]")
    _unknown(tab, {"decors", "envmaps", "views", "width", "spp", "table_size_m", "noise_target"}, f, "images.")
    env_names = [e.name for e in envs]

    def names(key, allowed, what):
        v = tab.get(key)
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
            raise SuiteError(f"{f}: images.{key}: expected a non-empty list of {what} (allowed: {', '.join(allowed)})")
        bad = [x for x in v if x not in allowed]
        if bad:
            raise SuiteError(f"{f}: images.{key}: {bad[0]!r} is not one of {', '.join(allowed)}")
        return tuple(v)
    ds = names("decors", list(dict.fromkeys([*decors, *PROCEDURAL])), "decors")
    specs = tuple(decors[d] if d in decors else DecorSpec(d, d) for d in ds)
    ev = names("envmaps", env_names, "[[envmaps]] names")
    vw = names("views", list(NAMED_VIEWS), "named views")
    width = int(_num(tab.get("width", 96), f, "images.width", 8, 4096, integer=True))
    spp = int(_num(tab.get("spp", 256), f, "images.spp", 2, integer=True))
    ts = tab.get("table_size_m", [1.2, 0.7])
    if not isinstance(ts, list) or len(ts) != 2:
        raise SuiteError(f"{f}: images.table_size_m = {ts!r}: expected [width, depth] in metres")
    ts = tuple(float(_num(x, f, "images.table_size_m", 0.01)) for x in ts)
    target = float(_num(tab.get("noise_target", 0.05), f, "images.noise_target", 1e-4, 1.0))
    return ImagesSpec(specs, tuple(e for e in envs if e.name in ev), vw, width, spp, ts, target)
